"""Shared fixtures: a fresh plugin manager per test, and throw-away plugin distributions."""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile
import textwrap
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from vsurgery.plugins.manager import PluginManager, get_plugin_manager
from vsurgery.plugins.registry import Registry

# A cache of this session only: the tests compute what they check, and leave no files (it
# is removed when the session ends). VSURGERY_TEST_CACHE_DIR keeps one between sessions
# while developing (meshes take minutes).
if os.environ.get("VSURGERY_TEST_CACHE_DIR"):
    os.environ["VSURGERY_CACHE_DIR"] = os.environ["VSURGERY_TEST_CACHE_DIR"]
else:
    os.environ["VSURGERY_CACHE_DIR"] = tempfile.mkdtemp(prefix="vsurgery-test-cache-")
    atexit.register(shutil.rmtree, os.environ["VSURGERY_CACHE_DIR"], ignore_errors=True)


@pytest.fixture
def plugin_manager() -> PluginManager:
    """A new manager with the built-in plugins only (no installed distributions)."""
    return get_plugin_manager(autoload=False)


@pytest.fixture
def registry(plugin_manager: PluginManager) -> Registry:
    """A registry over `plugin_manager`: built-in plugins only."""
    return Registry(plugin_manager)


@pytest.fixture
def installed_registry() -> Registry:
    """A registry over the built-in plugins and every installed distribution."""
    return Registry(get_plugin_manager(autoload=True))


@pytest.fixture
def make_distribution(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Callable[..., Path]:
    """Return a function that installs a plugin distribution into a site folder on sys.path.

    ``make_distribution("acme-plates", "2.0", {"acme": "acme_plates"}, {"acme_plates":
    source})`` writes ``acme_plates.py`` and ``acme_plates-2.0.dist-info`` (METADATA and
    entry_points.txt, the files pip writes), so that `importlib.metadata` discovers it
    exactly as it discovers a pip-installed one.
    """
    site = tmp_path / "site-packages"
    site.mkdir()
    monkeypatch.syspath_prepend(str(site))

    def make(
        name: str, version: str, entry_points: dict[str, str], modules: dict[str, str]
    ) -> Path:
        for module, source in modules.items():
            monkeypatch.delitem(__import__("sys").modules, module, raising=False)
            (site / f"{module}.py").write_text(textwrap.dedent(source))
        info = site / f"{name.replace('-', '_')}-{version}.dist-info"
        info.mkdir()
        (info / "METADATA").write_text(
            f"Metadata-Version: 2.1\nName: {name}\nVersion: {version}\n"
        )
        lines = "".join(f"{ep} = {target}\n" for ep, target in entry_points.items())
        (info / "entry_points.txt").write_text(f"[vsurgery]\n{lines}")
        __import__("importlib").invalidate_caches()
        return info

    return make


@pytest.fixture(scope="session")
def shipped_wrist():
    """The shipped right wrist, loaded once per test session (it is immutable)."""
    from vsurgery.anatomy import load_anatomy

    return load_anatomy("wrist", Registry(get_plugin_manager(autoload=True)))


PLANS = Path(__file__).parents[1] / "docs" / "plans"


@pytest.fixture(scope="session")
def fca_constructs(shipped_wrist):
    """The reference study's two constructs on the shipped wrist, from the example plans in
    docs/plans (run once per session, checks included: the runs raise on a hard failure)."""
    from dataclasses import replace

    from vsurgery.surgery.plan import SurgicalPlan

    registry = Registry(get_plugin_manager(autoload=True))
    return {
        name: replace(
            SurgicalPlan.from_toml(PLANS / f"fca-{name}.toml"), anatomy=shipped_wrist
        ).run(registry)
        for name in ("dorsal", "radial")
    }


#: FE model settings coarse enough for the suite: bones at 5 mm, implants at 1.2 mm, the
#: surfaces followed to 0.4 mm (a model of about 27 000 elements; the study's is 1.8 mm).
COARSE_MODEL = {"mesh_size": 5.0, "implant_mesh_size": 1.2, "envelope": 0.4}


@pytest.fixture(scope="session")
def coarse_settings():
    """`COARSE_MODEL` as `vsurgery.model.build.ModelSettings`."""
    from vsurgery.model.build import ModelSettings

    return ModelSettings(**COARSE_MODEL)


@pytest.fixture(scope="session")
def coarse_model():
    """Return a function (construct, load case, **parameters) -> `BuiltModel` at
    `COARSE_MODEL` settings, each built once per session (meshes are cached)."""
    from vsurgery.model.build import ModelSettings, build_model

    registry = Registry(get_plugin_manager(autoload=True))
    built: dict = {}

    def build(construct, load_case: str, **parameters):
        key = (id(construct), load_case, tuple(sorted(parameters.items())))
        if key not in built:
            built[key] = build_model(
                construct, registry, load_case, parameters, ModelSettings(**COARSE_MODEL)
            )
        return built[key]

    return build


@pytest.fixture(scope="session")
def healthy_construct(shipped_wrist):
    """The shipped wrist before surgery, with its cartilage and ligaments."""
    from vsurgery.surgery.plan import SurgicalPlan

    registry = Registry(get_plugin_manager(autoload=True))
    return SurgicalPlan(anatomy=shipped_wrist, steps=(), name="healthy").run(registry)


def _shafts_in_bone(construct, implant) -> list[tuple[float, float]]:
    """Each screw's shaft below the plate in bone (mm) and its share of that shaft,
    measured apart from the checks: exact ray crossings of the pre-operative bones where
    they are now, from the plate's underside to the tip."""
    from vsurgery.geometry.rays import bone_paths
    from vsurgery.surgery.screws.trajectory import shaft_in_bone

    bones = {b: construct.original(b) for b in construct.bones}
    paths = bone_paths(
        bones,
        np.array([s.head for s in implant.screws]),
        np.array([s.axis for s in implant.screws]),
    )
    out = []
    for screw, path in zip(implant.screws, paths, strict=True):
        inside = sum(shaft_in_bone(path, screw.length, screw.head_height))
        out.append((inside, inside / (screw.length - screw.head_height)))
    return out


def _accepted(construct) -> None:
    """Assert what a surgeon accepts (issue 16): every screw has 6 mm of its shaft below
    the plate in bone and 60 % of it, and its hole drilled; the implants clear the radius
    to 40 deg of extension, no two cartilage layers meet, every ligament's line of action
    stays out of bone, and the check table has nothing to accept: no warning, no failure."""
    from vsurgery.geometry.collision import Collider, intersects
    from vsurgery.surgery.state.cartilage import overlap_fractions

    table = construct.checks
    assert not table.failures and not table.warnings, [r.subject for r in table.warnings]
    [implant] = construct.implants
    for inside, share in _shafts_in_bone(construct, implant):
        assert inside >= 6.0 and share >= 0.6
    for screw in implant.screws:  # its hole drilled in every bone: its axis in none
        axis = screw.head + np.arange(0.25, screw.length, 0.5)[:, None] * screw.axis
        for bone, mesh in construct.bones.items():
            assert not mesh.contains(axis).any(), f"{screw.name} is not drilled in the {bone}"
    sweep = [r for r in table.rows if r.check == "impingement in extension"]
    assert [r.value for r in sweep] == ["none", "none"]
    layers = construct.cartilage
    assert max(overlap_fractions(layers, construct.bones)) == 0.0
    across = {(layer.joint, layer.bone): layer for layer in layers}
    for layer in layers:
        other = across.get((layer.joint, layer.facing))
        if other is not None:
            assert not intersects(Collider.of(layer.mesh), Collider.of(other.mesh)), layer.joint
    for lig in construct.ligaments:
        assert lig.crossings(construct.bones)[1] == {}, lig.abbreviation


@pytest.fixture
def shafts_in_bone():
    """`_shafts_in_bone`: each screw's shaft below the plate in bone and its share."""
    return _shafts_in_bone


@pytest.fixture
def surgeon_accepts():
    """`_accepted`: assert that a construct holds what issue 16 asks of it."""
    return _accepted
