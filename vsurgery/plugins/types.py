"""Descriptors that plugins yield from the registration hooks.

Each registration hook (`vsurgery.plugins.hookspec`) yields frozen dataclasses of one type
from this module. A descriptor names a capability and carries the callable that provides it;
the registry (`vsurgery.plugins.registry`) collects them, checks that names are unique, and
hands them to the pipeline by name.

Names are lower-case words joined by hyphens (``dorsal-spider``, ``max-grip``), unique within
one hook.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from vsurgery.errors import InputError

_NAME = re.compile(r"^[a-z][a-z0-9]*(?:[-_.][a-z0-9]+)*$")


@dataclass(frozen=True, kw_only=True)
class Parameter:
    """A named, typed, bounded parameter of a plugin (an implant, load case or material).

    `unit` is written as in the docs (``mm``, ``N``, ``MPa``, ``deg``, ``1/MPa``, ``-`` for
    dimensionless); `minimum` and `maximum` are inclusive bounds, None where unbounded.
    """

    name: str
    default: float | int | str | bool | None
    unit: str = "-"
    description: str = ""
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[str, ...] = ()

    def check(self, value: Any, owner: str) -> Any:
        """Return `value` if it is valid for this parameter, else raise `InputError`.

        `owner` names the plugin the parameter belongs to, for the message.
        """
        where = f"{owner}: parameter {self.name!r}"
        if self.choices:
            if value not in self.choices:
                raise InputError(f"{where} is {value!r}; expected one of {list(self.choices)}")
            return value
        if isinstance(self.default, bool):
            if not isinstance(value, bool):
                raise InputError(f"{where} is {value!r}; expected true or false")
            return value
        if isinstance(self.default, int | float) or self.minimum is not None:
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise InputError(f"{where} is {value!r}; expected a number in {self.unit}")
            if not math.isfinite(value):
                raise InputError(f"{where} is {value!r}; expected a finite number")
            if self.minimum is not None and value < self.minimum:
                raise InputError(f"{where} = {value} {self.unit} is below {self.minimum}")
            if self.maximum is not None and value > self.maximum:
                raise InputError(f"{where} = {value} {self.unit} is above {self.maximum}")
        return value


@dataclass(frozen=True, kw_only=True)
class Descriptor:
    """Fields common to every descriptor: a unique `name` and a one-line `description`."""

    name: str
    description: str

    def __post_init__(self) -> None:
        if not _NAME.match(self.name):
            raise ValueError(
                f"plugin name {self.name!r} must be lower-case words joined by '-', '_' or '.'"
            )


@dataclass(frozen=True, kw_only=True)
class Parametrised(Descriptor):
    """A descriptor whose behaviour is tuned by declared `parameters`."""

    parameters: tuple[Parameter, ...] = ()

    def resolve(self, values: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """Return every parameter's value: `values` checked against the declarations,
        defaults for the rest. An unknown key is an `InputError` naming the known ones."""
        values = dict(values or {})
        known = {p.name: p for p in self.parameters}
        unknown = sorted(set(values) - set(known))
        if unknown:
            raise InputError(
                f"{self.name}: unknown parameter(s) {unknown}; known: {sorted(known)}"
            )
        return {
            p.name: p.check(values[p.name], self.name) if p.name in values else p.default
            for p in self.parameters
        }


@dataclass(frozen=True, kw_only=True)
class Importer(Descriptor):
    """Reads segmented bones into an `Anatomy`.

    `load(source, **options)` returns the anatomy. `accepts(source)` says whether this
    importer reads `source` (a path or a shipped name), so that ``vsurgery anatomy import
    SOURCE`` can pick the importer without being told.
    """

    load: Callable[..., Any] = field(repr=False)
    accepts: Callable[[str], bool] = field(repr=False, default=lambda source: False)


@dataclass(frozen=True, kw_only=True)
class ImplantFamily(Parametrised):
    """A parametric implant: its plate, its screws and a default placement on an anatomy.

    `place(construct, **parameters)` proposes the default `vsurgery.surgery.implant.Placement`
    from the construct's landmarks and surfaces: plate origin and orientation, and each
    screw's angulation within its hole's cone. The user may override any of it. A family
    without `place` (None) must be given its whole placement (origin, normal, long axis).

    `build(construct, placement, **parameters)` returns the `vsurgery.surgery.implant.Implant`
    at that placement: the plate as a closed solid, the screws (head point, axis, diameter,
    length, head geometry, the bones each must hold, the hole's cone), and the bone work
    the implant needs (reamers; the drill holes follow from the screws). A screw whose
    length the placement does not fix gets one that ends a set margin short of the far
    cortex.
    """

    build: Callable[..., Any] = field(repr=False)
    place: Callable[..., Any] | None = field(repr=False, default=None)


@dataclass(frozen=True, kw_only=True)
class LigamentModel(Parametrised):
    """A ligament's constitutive law: `force(stretch_mm, **parameters)` in N.

    `stretch_mm` is the elongation beyond the slack length, (n,) float, mm; the returned
    force is (n,) float, N, positive in tension.
    """

    force: Callable[..., Any] = field(repr=False)


@dataclass(frozen=True, kw_only=True)
class LigamentSet(Descriptor):
    """The ligaments of one anatomical region: `ligaments(anatomy)` returns them with their
    insertion areas on both bones, stiffness and model name."""

    region: str = ""
    ligaments: Callable[..., Any] = field(repr=False)


@dataclass(frozen=True, kw_only=True)
class LoadCase(Parametrised):
    """A task the construct must bear: `apply(model, anatomy, **parameters)` adds its loads,
    boundary conditions and pose to an FE model and returns the new model."""

    apply: Callable[..., Any] = field(repr=False)


@dataclass(frozen=True, kw_only=True)
class MaterialModel(Parametrised):
    """A constitutive model of a solid (linear elastic, neo-Hookean).

    `check(**parameters)` raises `InputError` when the constants are not physically
    admissible (for example nu >= 0.5 for a compressible solid).
    """

    check: Callable[..., None] = field(repr=False, default=lambda **parameters: None)


@dataclass(frozen=True, kw_only=True)
class SurgicalStep(Parametrised):
    """A surgical step: `apply(construct, **parameters)` returns the construct after it.

    A step that looks up other plugins (``place_implant`` finds its implant family) sets
    `uses_registry`; the plan then also passes ``registry=`` (a `Registry`).
    """

    apply: Callable[..., Any] = field(repr=False)
    uses_registry: bool = False


@dataclass(frozen=True, kw_only=True)
class Solver(Descriptor):
    """A solver back end: `solve(model, **options)` returns a `Solution`.

    `available()` returns None when the back end can run here, else a sentence saying what
    is missing and how to install it.
    """

    solve: Callable[..., Any] = field(repr=False)
    available: Callable[[], str | None] = field(repr=False, default=lambda: None)
    version: Callable[[], str] = field(repr=False, default=lambda: "unknown")


@dataclass(frozen=True, kw_only=True)
class Reporter(Descriptor):
    """An output of a run or a study: `write(result, out_dir)` writes files and returns
    their paths."""

    write: Callable[..., Any] = field(repr=False)


#: The registration hooks and the descriptor type each yields, in the order `vsurgery
#: plugins` lists them.
HOOK_TYPES: dict[str, tuple[type[Descriptor], ...]] = {
    "vsurgery_importers": (Importer,),
    "vsurgery_implants": (ImplantFamily,),
    "vsurgery_ligament_models": (LigamentModel, LigamentSet),
    "vsurgery_load_cases": (LoadCase,),
    "vsurgery_materials": (MaterialModel,),
    "vsurgery_steps": (SurgicalStep,),
    "vsurgery_solvers": (Solver,),
    "vsurgery_reporters": (Reporter,),
}
