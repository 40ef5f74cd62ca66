"""The `place_implant` step: propose or take a placement, build the implant, do the bone work.

The implant family (a plugin of the implants hook) proposes its default placement from the
construct's landmarks; the plan's ``placement`` table overrides any part of it
(`vsurgery.surgery.state.implant.Placement.overridden`). The bone work is two manifold3d
differences per bone: the reamers cut the plate's seat from the bones they are meant for,
then every screw's own solid is drilled out of each bone it crosses, so that screw and
hole share their surface.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np
import trimesh

from vsurgery.errors import InputError
from vsurgery.geometry.boolean import staged_difference
from vsurgery.geometry.collision import Collider, intersects, signed_distance
from vsurgery.geometry.rays import bone_paths
from vsurgery.plugins.registry import Registry
from vsurgery.plugins.types import ImplantFamily
from vsurgery.surgery.state.construct import Construct
from vsurgery.surgery.state.implant import Implant, Placement


def place_implant(
    construct: Construct,
    implant: str | None = None,
    parameters: Mapping[str, Any] | None = None,
    placement: Mapping[str, Any] | None = None,
    ream: bool = True,
    drill: bool = True,
    *,
    registry: Registry,
) -> Construct:
    """Return the construct with the implant family `implant` placed and its bone work done.

    `parameters` are the family's (checked against its declarations); `placement`
    overrides its default placement (see `Placement.overridden`); `ream` and `drill` switch
    the bone work off (to study an implant laid on intact bone); `registry` provides the
    family.
    """
    if implant is None:
        raise InputError(f"place_implant: say which implant ({_installed(registry)})")
    family: ImplantFamily = registry.implant(implant)
    values = family.resolve(parameters)
    chosen = _placement(construct, family, values, dict(placement or {}))
    built: Implant = replace(family.build(construct, chosen, **values), parameters=values)
    bones, work = bone_work(construct, built, ream, drill)
    cartilage = reamed_cartilage(construct, built) if ream else construct.cartilage
    paths = bone_paths(
        construct.bones,
        np.array([s.head for s in built.screws]),
        np.array([s.axis for s in built.screws]),
    )
    screws = [
        {
            **screw.to_dict(),
            "crossings": [
                {"bone": c.bone, "enter_mm": round(c.enter, 2), "exit_mm": round(c.exit, 2)}
                for c in path
                if c.enter < screw.length
            ],
        }
        for screw, path in zip(built.screws, paths, strict=True)
    ]
    lengths = ", ".join(f"{s.length:.0f}" for s in built.screws)
    empty = built.placement.empty_holes
    return construct.after(
        "place_implant",
        {"implant": implant, "parameters": values, "placement": dict(placement or {})}
        | {"ream": ream, "drill": drill},
        f"placed the {implant} plate with {len(built.screws)} screws ({lengths} mm) on the "
        f"{', '.join(built.seat_bones)}"
        + (f"; hole(s) {', '.join(empty)} left empty" if empty else ""),
        {"placement": built.placement.to_dict(), "screws": screws, "bone_work": work},
        bones=construct.with_bones(bones),
        cartilage=cartilage,
        implants=(*construct.implants, built),
    )


def check_place_implant(
    implant: str | None = None,
    parameters: Mapping[str, Any] | None = None,
    *,
    registry: Registry,
    **others: Any,
) -> None:
    """Raise an error unless `implant` names an installed family and `parameters` pass its
    declarations (an `InputError` whose key leads to the parameter)."""
    if implant is None:
        raise InputError(f"place_implant: say which implant ({_installed(registry)})")
    try:
        registry.implant(implant).resolve(parameters)
    except InputError as exc:
        raise InputError(str(exc), key=("parameters", *exc.key)) from None


def _installed(registry: Registry) -> str:
    names = registry.names(ImplantFamily)
    return f"installed: {', '.join(names)}" if names else "no implant family is installed"


def _placement(
    construct: Construct, family: ImplantFamily, values: dict, overrides: dict
) -> Placement:
    if family.place is not None:
        default: Placement = family.place(construct, **values)
        return default.overridden(overrides, tuple(default.screws))
    missing = [k for k in ("origin", "normal", "long_axis") if k not in overrides]
    if missing:
        raise InputError(
            f"implant {family.name!r} proposes no placement of its own: the plan's placement "
            f"must give {', '.join(missing)}"
        )
    blank = Placement(origin=np.zeros(3), frame=np.eye(3))
    return blank.overridden(overrides, tuple(dict(overrides.get("screws", {}))))


def bone_work(
    construct: Construct, implant: Implant, ream: bool = True, drill: bool = True
) -> tuple[dict[str, trimesh.Trimesh], dict[str, dict[str, float]]]:
    """Return the bones changed by `implant`'s reaming and drilling, and per bone the
    volumes reamed and drilled (mm^3): each bone is cut once, reamers first."""
    solids = [screw.solid() for screw in implant.screws] if drill else []
    colliders = [Collider.of(s) for s in solids]
    changed: dict[str, trimesh.Trimesh] = {}
    work: dict[str, dict[str, float]] = {}
    for bone, mesh in construct.bones.items():
        reamers = [
            r.tool for r in implant.reamers if ream and bone in r.bones and _overlaps(mesh, r.tool)
        ]
        near = [i for i, solid in enumerate(solids) if _overlaps(mesh, solid)]
        if near:
            # a screw crosses the bone's surface, or lies wholly inside it: a plate seated
            # in a reamed bed puts a short screw's head below the bone's surface before
            # the reaming (the shipped wrist's dorsal triquetrum-1 was left undrilled)
            target = Collider.of(mesh)
            near = [
                i
                for i in near
                if intersects(colliders[i], target) or mesh.contains(solids[i].vertices[:1])[0]
            ]
        if not reamers and not near:
            continue
        result, (reamed, drilled) = staged_difference(
            mesh, [reamers, [solids[i] for i in near]], name=bone
        )
        if reamed + drilled > 1e-6:
            changed[bone] = result
            work[bone] = {"reamed_mm3": round(reamed, 3), "drilled_mm3": round(drilled, 3)}
    return changed, work


def reamed_cartilage(construct: Construct, implant: Implant) -> tuple:
    """Return the cartilage layers with the reamers' cuts: a reamer takes the cartilage
    of the bones it reams along with the bone, along the line where it meets the layer
    (`CartilageLayer.cut_away`; a layer cut away entirely goes)."""
    layers = []
    for layer in construct.cartilage:
        tools = [
            r.tool
            for r in implant.reamers
            if layer.bone in r.bones and _overlaps(layer.mesh, r.tool)
        ]
        if not tools or not intersects(Collider.of(layer.mesh), Collider.of(tools[0])):
            layers.append(layer)
            continue
        cut = layer.cut_away(lambda points, tools=tools: _depth_in(tools, points))
        if cut is not None and cut.volume > 1e-3:
            layers.append(cut)
    return tuple(layers)


def _depth_in(tools: list[trimesh.Trimesh], points: np.ndarray, band: float = 2.0) -> np.ndarray:
    """Return the signed distance of `points` (n, 3) mm to the nearest of `tools`, positive
    inside one; a point more than `band` mm outside every tool's box gets -`band` (its
    distance is not needed, only that it is outside)."""
    depth = np.full(len(points), -band)
    for tool in tools:
        lo, hi = tool.bounds[0] - band, tool.bounds[1] + band
        near = np.flatnonzero(np.all((points >= lo) & (points <= hi), axis=1))
        if len(near):
            depth[near] = np.maximum(depth[near], signed_distance(tool, points[near]))
    return depth


def _overlaps(a: trimesh.Trimesh, b: trimesh.Trimesh) -> bool:
    return bool(np.all(a.bounds[0] <= b.bounds[1]) and np.all(b.bounds[0] <= a.bounds[1]))
