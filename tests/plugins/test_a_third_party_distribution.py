"""One third-party distribution that adds an implant, a ligament model, a load case, a
material and a reporter, as docs/plugin-guide.md describes, and a study run on it that
shows all five take effect, with the wrist plugin blocked.

Its anatomy is two 20 x 12 x 10 mm blocks 1 mm apart along x (its importer, region
"blocks"); its ligament set ties them with one ligament of its own law. The study pulls
block-b away from block-a, which is held at its far end, with the distribution's load
case; the bridging plate, of the distribution's material, and the ligament carry the pull.
"""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path

import numpy as np
import pytest

from vsurgery.errors import ModelError
from vsurgery.plugins.manager import get_plugin_manager
from vsurgery.plugins.registry import Registry
from vsurgery.solvers.calculix import find_ccx

#: One distribution's module: the blocks and their plate (tests/data/plugins/blocks.py),
#: and a ligament model, a ligament set, a load case, a material and a reporter.
ACME = (
    (Path(__file__).parents[1] / "data" / "plugins" / "blocks.py").read_text()
    + '''
from vsurgery.plugins.types import LigamentModel, LigamentSet, LoadCase, MaterialModel, Reporter


def stiffening(stretch_mm, stiffness, doubling):
    """f = k d (1 + d / d2): stiffer as it stretches, twice as stiff at d = d2."""
    d = np.maximum(np.asarray(stretch_mm, dtype=float), 0.0)
    return stiffness * d * (1.0 + d / doubling)


def ligaments(anatomy):
    from vsurgery.surgery.state.ligaments import Insertion, Ligament

    # on the blocks' facing ends, low under the plate
    a = Insertion("block-a", [[-0.5, y, -4.0] for y in (-1.0, 0.0, 1.0)])
    b = Insertion("block-b", [[0.5, y, -4.0] for y in (-1.0, 0.0, 1.0)])
    return [Ligament(name="block ligament", abbreviation="BL", group="blocks",
                     insertions=(a, b), stiffness=60.0, model="acme-stiffening",
                     slack_length=1.0)]


def pull(builder, force):
    held = builder.body("block-a").nodes
    x = builder.nodes[held, 0]
    builder.fix(builder.node_set("block-a-far-end", held[x <= x.min() + 1.0]))
    far_face = builder.patch("block-b", np.array([1.0, 0.0, 0.0]), name="far-face")
    builder.force("block-b-pull", far_face, np.array([force, 0.0, 0.0]))


def check_titanium(E, nu):
    if not 50000.0 <= E <= 130000.0:
        raise ValueError(f"acme-titanium: E = {E} MPa is no titanium's")


def peaks_csv(results, out_dir):
    path = out_dir / "peaks.csv"
    lines = ["run,implant_peak_MPa"]
    for run in results["runs"]:
        peak = run["metrics"]["implant"]["peak_von_mises_MPa"]["raw"]
        lines.append(f"{run['id']},{peak}")
    path.write_text("\\n".join(lines) + "\\n")
    return [path]


@hookimpl
def vsurgery_ligament_models():
    yield LigamentModel(
        name="acme-stiffening", description="stiffening with stretch, tension only",
        parameters=(Parameter(name="stiffness", default=100.0, unit="N/mm", minimum=0.0),
                    Parameter(name="doubling", default=2.0, unit="mm", minimum=0.1)),
        force=stiffening)


@hookimpl
def vsurgery_ligament_sets():
    yield LigamentSet(name="acme-blocks", description="the blocks' ligament", region="blocks",
                      ligaments=ligaments)


@hookimpl
def vsurgery_load_cases():
    yield LoadCase(
        name="acme-pull", description="block-b pulled away from block-a",
        parameters=(Parameter(name="force", default=20.0, unit="N", minimum=0.0),),
        apply=pull)


@hookimpl
def vsurgery_materials():
    yield MaterialModel(
        name="acme-titanium", description="titanium, linear elastic",
        parameters=(Parameter(name="E", unit="MPa", required=True),
                    Parameter(name="nu", required=True)),
        check=check_titanium, deck_keyword="*ELASTIC")


@hookimpl
def vsurgery_reporters():
    yield Reporter(name="acme-csv", description="each run's implant peak", write=peaks_csv)
'''
)

STUDY = """
name = "acme-blocks"
anatomy = "blocks"
constructs = ["bridge.toml"]
load_cases = [{ name = "acme-pull", force = 20.0 }]
solver = "calculix"
reporters = ["results-json", "acme-csv"]

[mesh]                   # coarse: ccx's frictional plate-bone contact is what takes time
mesh_size = 5.0
implant_mesh_size = 2.0
envelope = 0.4

[materials.plate]
model = "acme-titanium"
E = 105000.0
nu = 0.33
"""

PLAN = """
anatomy = "blocks"
[[steps]]
step = "place_implant"
implant = "bridge-plate"
"""


@pytest.mark.calculix
@pytest.mark.skipif(find_ccx() is None, reason="ccx is not installed")
def test_an_implant_ligament_model_load_case_material_and_reporter_all_take_effect(
    make_distribution, tmp_path, monkeypatch
):
    from vsurgery.cli import main
    from vsurgery.model.build import ModelSettings, build_model
    from vsurgery.surgery.plan import SurgicalPlan

    monkeypatch.setenv("VSURGERY_CACHE_DIR", str(tmp_path / "cache"))
    make_distribution("acme-surgery", "1.0", {"acme": "acme_surgery"}, {"acme_surgery": ACME})
    registry = Registry(get_plugin_manager(blocked=("wrist",), autoload=True))
    (tmp_path / "study").mkdir()
    (tmp_path / "study" / "acme.toml").write_text(STUDY)
    (tmp_path / "study" / "bridge.toml").write_text(PLAN)
    # As a user runs it: `vsurgery --block wrist run acme.toml --out out`.
    status = main(
        [
            "--block",
            "wrist",
            "run",
            str(tmp_path / "study" / "acme.toml"),
            "--out",
            str(tmp_path / "out"),
        ]
    )
    assert status == 0
    results = json.loads((tmp_path / "out" / "results.json").read_text())
    [run] = results["runs"]
    assert run["status"] == "solved", run.get("error")
    assert run["solver"]["name"] == "calculix"
    folder = tmp_path / "out" / "runs" / run["id"]
    model_json = json.loads((folder / "model.json").read_text())

    # The implant: the bridge plate and a screw in each block, in the model.
    kinds = {name: part["kind"] for name, part in model_json["parts"].items()}
    assert kinds == {
        "block-a": "bone",
        "block-b": "bone",
        "bridge-plate": "plate",
        "bridge-plate-block-a": "screw",
        "bridge-plate-block-b": "screw",
    }
    metrics = run["metrics"]
    assert metrics["implant"]["peak_von_mises_MPa"]["raw"] > 0.0

    # The material: the plate's, as the study gave it, which ccx read from the model's
    # deck (its keyword, *ELASTIC) and solved.
    assert model_json["materials"]["plate"] == {
        "name": "titanium-grade-4",
        "model": "acme-titanium",
        "E": 105000.0,
        "nu": 0.33,
    }

    # The load case: its pull is the model's load, and ccx's reactions balance it.
    assert model_json["applied_resultant_N"] == pytest.approx([20.0, 0.0, 0.0], abs=1e-9)
    assert metrics["equilibrium_error"] < 1e-6

    # The ligament model: the ligament's springs follow the distribution's law, their
    # forces summing to f = k d (1 + d / 2 mm) at the ligament's stretch (k = 60 N/mm).
    construct = SurgicalPlan.from_toml(tmp_path / "study" / "bridge.toml").run(registry)
    [ligament] = construct.ligaments
    assert ligament.model == "acme-stiffening"
    settings = ModelSettings(mesh_size=5.0, implant_mesh_size=2.0, envelope=0.4)  # the study's
    built = build_model(construct, registry, "acme-pull", {"force": 20.0}, settings)
    [spring] = [s for s in built.model.springs if s.name == "BL"]  # straight: one segment
    # each of the n springs takes 1/n of the force at the ligament's stretch
    stretch = spring.elongation[1:]
    expected = 60.0 * stretch * (1.0 + stretch / 2.0) / len(spring.nodes)
    np.testing.assert_allclose(spring.force[1:], expected, rtol=1e-12)
    # ... and in the solved model it never pushes block-b away: it pulls it back toward
    # block-a (about 0.6 N) or, slack, carries nothing. Its two springs end on the nearest
    # surface nodes of fTetWild's 5 mm mesh, which differs from run to run: in one of four
    # runs from a cold cache the ends fell where the plate's bending shortens them (0 N)
    ligament_force = metrics["joint_forces"]["block-a-block-b"]["parts_N"]["BL"]
    assert ligament_force[0] <= 0.0

    # A screw left undrilled lies in solid bone with no face near the bone's surface: the
    # model refuses it by name rather than let it float, untied.
    (tmp_path / "study" / "undrilled.toml").write_text(PLAN + "drill = false\n")
    undrilled = SurgicalPlan.from_toml(tmp_path / "study" / "undrilled.toml").run(registry)
    with pytest.raises(ModelError, match=r"screw bridge-plate-block-\w holds the block-\w"):
        build_model(undrilled, registry, "acme-pull", {"force": 20.0}, settings)

    # The reporter: its file, with the run's peak as results.json has it.
    rows = list(csv.DictReader((tmp_path / "out" / "peaks.csv").read_text().splitlines()))
    assert rows == [
        {
            "run": run["id"],
            "implant_peak_MPa": str(metrics["implant"]["peak_von_mises_MPa"]["raw"]),
        }
    ]


@pytest.mark.calculix
@pytest.mark.skipif(find_ccx() is None, reason="ccx is not installed")
def test_a_study_on_a_local_dask_cluster_gives_the_numbers_of_one_run_in_process(
    make_distribution, tmp_path, monkeypatch, capfd
):
    """The acme study with a sensitivity (two runs), once in this process and once sent to
    a real local Dask cluster of two worker processes (`--workers 2`); the workers find
    the distribution as this process does, and say which run their progress is of. Both
    use the same meshes (fTetWild's differ run to run), each its own cache of runs, so
    that both compute every run."""
    from vsurgery.cli import main

    make_distribution("acme-surgery", "1.0", {"acme": "acme_surgery"}, {"acme_surgery": ACME})
    study = tmp_path / "study"
    study.mkdir()
    (study / "acme.toml").write_text(
        STUDY + '\n[[variations]]\nname = "plate-E-x0.5"\ntissue = "plate"\nconstant = "E"\n'
        "factor = 0.5\n"
    )
    (study / "bridge.toml").write_text(PLAN)
    here, there = tmp_path / "cache-here", tmp_path / "cache-there"
    run = ["--block", "wrist", "run", str(study / "acme.toml"), "--out"]
    monkeypatch.setenv("VSURGERY_CACHE_DIR", str(here))
    assert main([*run, str(tmp_path / "in-process")]) == 0
    there.mkdir()
    for mesh in here.glob("tetmesh-*"):
        (there / mesh.name).symlink_to(mesh)
    monkeypatch.setenv("VSURGERY_CACHE_DIR", str(there))
    capfd.readouterr()
    assert main([*run, str(tmp_path / "on-dask"), "--workers", "2"]) == 0
    said = capfd.readouterr().err
    assert "to the Dask scheduler at tcp://127.0.0.1:" in said
    for k, variation in ((1, "baseline"), (2, "plate-E-x0.5")):
        assert re.search(rf"\[{k}/2\] [\w-]+--[\w-]+--{variation}: solving \d+ nodes", said)
    local, remote = (
        json.loads((tmp_path / name / "results.json").read_text())["runs"]
        for name in ("in-process", "on-dask")
    )
    assert [r["id"] for r in remote] == [r["id"] for r in local]
    assert len(local) == 2 and all(r["status"] == "solved" and not r["cached"] for r in remote)
    for a, b in zip(local, remote, strict=True):
        assert b["inputs"] == a["inputs"]
        peak = a["metrics"]["implant"]["peak_von_mises_MPa"]["raw"]
        assert b["metrics"]["implant"]["peak_von_mises_MPa"]["raw"] == pytest.approx(peak)
        assert b["metrics"]["equilibrium_error"] < 1e-6
        forces = a["metrics"]["joint_forces"]["block-a-block-b"]["force_N"]
        assert b["metrics"]["joint_forces"]["block-a-block-b"]["force_N"] == pytest.approx(
            forces, abs=1e-9
        )
        assert (tmp_path / "on-dask" / b["files"]["solution.vtu"]).is_file()
    # The halved plate modulus changed the answer (each run is its own).
    assert local[0]["metrics"]["implant"] != local[1]["metrics"]["implant"]


@pytest.mark.parametrize(
    ("option", "message"),
    [
        (["--workers", "0"], "--workers 0: expected 1 to 256"),
        (["--scheduler", "localhost:8786"], "expected a scheduler's address, tcp://HOST:PORT"),
        (["--workers", "2", "--scheduler", "tcp://h:1"], "not allowed with argument"),
    ],
)
def test_a_wrong_cluster_is_refused_before_any_run(tmp_path, capsys, option, message):
    from vsurgery.cli import main

    study = tmp_path / "study.toml"
    study.write_text(STUDY.replace("bridge.toml", "missing.toml"))
    try:
        status = main(["run", str(study), "--out", str(tmp_path / "out"), *option])
    except SystemExit as exc:  # argparse's own refusal
        status = exc.code
    assert status == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
