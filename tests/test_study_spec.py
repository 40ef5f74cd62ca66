"""Study files: the shipped fca study, its expansion into runs, and broken files refused
with the file and line."""

from __future__ import annotations

import re
import textwrap
from pathlib import Path

import numpy as np
import pytest

from vsurgery.cli import main
from vsurgery.errors import InputError, UnknownNameError
from vsurgery.study.runner import Constructs, expand, run_key
from vsurgery.study.spec import Study, study_of

#: A study of one run: the healthy wrist under the push-up.
LEAST_STUDY = 'name = "s"\nanatomy = "wrist"\nconstructs = ["healthy"]\nload_cases = ["push-up"]\n'


def write(tmp_path, text: str):
    path = tmp_path / "study.toml"
    path.write_text(textwrap.dedent(text))
    return path


def test_the_shipped_fca_study(installed_registry):
    study = study_of("fca", installed_registry)
    study.check(installed_registry)
    assert study.anatomy == "wrist"
    assert [lc.name for lc in study.load_cases] == ["max-grip", "push-up"]
    runs = expand(study)
    # 3 constructs x 2 load cases, then the +-10% cancellous E on both plates under grip
    assert len(runs) == 6 + 2 * 2
    assert {(r.construct, r.load_case.name) for r in runs if r.variation} == {
        ("fca-dorsal.toml", "max-grip"),
        ("fca-radial.toml", "max-grip"),
    }
    assert {r.variation.factor for r in runs if r.variation} == {0.9, 1.1}
    assert study.settings_values() == {"mesh_size": 5.0, "implant_mesh_size": 1.2, "envelope": 0.4}
    assert study.settings_values(full=True)["mesh_size"] == 1.8


def test_the_mesh_table_sets_the_bone_size_near_the_screws(tmp_path):
    from vsurgery.model.build import ModelSettings

    path = write(tmp_path, LEAST_STUDY + "[mesh]\nbone_near_screws_mesh_size = 1.8\n")
    settings = ModelSettings(**Study.from_toml(path).settings_values())
    assert (settings.mesh_size, settings.bone_near_screws_mesh_size) == (5.0, 1.8)
    # without the key the bone near the screws is meshed as the rest of the bone
    settings = ModelSettings(**Study.from_toml(write(tmp_path, LEAST_STUDY)).settings_values())
    assert settings.bone_near_screws_mesh_size == 5.0
    assert (settings.bone_at_joints_mesh_size, settings.refined_joints) == (5.0, None)


def test_the_mesh_table_refines_the_joints_it_names(tmp_path):
    from vsurgery.model.build import ModelSettings

    text = '[mesh]\nbone_at_joints_mesh_size = 1.8\nrefined_joints = ["scaphoid-trapezium"]\n'
    settings = ModelSettings(
        **Study.from_toml(write(tmp_path, LEAST_STUDY + text)).settings_values()
    )
    assert settings.bone_at_joints_mesh_size == 1.8
    assert settings.refined_joints == ("scaphoid-trapezium",)
    bad = LEAST_STUDY + '[mesh]\nrefined_joints = "scaphoid-trapezium"\n'
    with pytest.raises(InputError, match="refined_joints"):
        Study.from_toml(write(tmp_path, bad))


def test_a_wrong_type_names_the_file_and_line(tmp_path):
    path = write(
        tmp_path,
        """\
        name = "s"
        anatomy = "wrist"
        constructs = ["healthy"]
        load_cases = ["push-up"]

        [[variations]]
        name = "soft"
        tissue = "cancellous"
        constant = "E"
        factor = "a lot"
        """,
    )
    with pytest.raises(InputError, match=rf"study {path}, line 10: variations\[1\].factor"):
        Study.from_toml(path)


def test_an_unknown_key_and_a_missing_one_are_refused(tmp_path):
    path = write(
        tmp_path, 'name = "s"\nanatomy = "wrist"\nconstructs = ["healthy"]\nmesh_sise = 3\n'
    )
    with pytest.raises(InputError) as error:
        Study.from_toml(path)
    assert "mesh_sise" in str(error.value) and "load_cases" in str(error.value)


def test_a_plugin_whose_code_changed_gives_its_runs_new_keys(tmp_path, make_distribution):
    # The version alone says nothing of an edited checkout: the run key hashes the code.
    from vsurgery.plugins.manager import get_plugin_manager
    from vsurgery.plugins.registry import Registry

    info = make_distribution("acme-loads", "1.0", {"acme": "acme_loads"}, {"acme_loads": ""})
    study = Study.from_toml(write(tmp_path, LEAST_STUDY))
    [run] = expand(study)
    registry = Registry(get_plugin_manager(autoload=True))
    key, inputs = run_key(study, run, registry, False)
    assert inputs["plugins"]["acme-loads"] == "1.0"
    assert run_key(study, run, registry, False)[0] == key  # the same code, the same key
    (info.parent / "acme_loads.py").write_text("# a fix, the version unchanged\n")
    assert run_key(study, run, registry, False)[0] != key


def test_names_no_plugin_provides_are_refused_before_any_work(tmp_path, installed_registry):
    path = write(
        tmp_path,
        """\
        name = "s"
        anatomy = "wrist"
        constructs = ["healthy"]
        load_cases = ["push-ups"]
        """,
    )
    with pytest.raises(UnknownNameError, match="push-up"):
        Study.from_toml(path).check(installed_registry)
    path.write_text(path.read_text().replace("push-ups", "push-up") + 'solver = "abaqus"\n')
    with pytest.raises(UnknownNameError, match="abaqus"):
        Study.from_toml(path).check(installed_registry)
    path.write_text(path.read_text().replace('"healthy"', '"healthy", "missing.toml"'))
    path.write_text(path.read_text().replace('solver = "abaqus"\n', ""))
    with pytest.raises(InputError, match=r"missing\.toml does not exist"):
        Study.from_toml(path).check(installed_registry)


def test_a_studys_materials_name_a_tissue_and_a_registered_model(tmp_path, installed_registry):
    base = """\
        name = "s"
        anatomy = "wrist"
        constructs = ["healthy"]
        load_cases = ["max-grip"]
        """
    path = write(tmp_path, base + "[materials.plate]\nmodel = 'mooney-rivlin'\n")
    with pytest.raises(UnknownNameError, match="unknown material model 'mooney-rivlin'"):
        Study.from_toml(path).check(installed_registry)
    path = write(tmp_path, base + "[materials.bone]\nE = 1.0\n")
    with pytest.raises(InputError, match="materials: unknown tissue 'bone'"):
        Study.from_toml(path).check(installed_registry)
    path = write(tmp_path, base + "[materials.plate]\nE = 110000.0\n")
    study = Study.from_toml(path)
    study.check(installed_registry)
    assert study.materials == {"plate": {"E": 110000.0}}


def test_the_joints_table_sets_the_joint_models_parameters(tmp_path, installed_registry):
    from vsurgery.study.runner import _settings

    path = write(tmp_path, LEAST_STUDY + '[joints]\nscaphotrapezial = "contact"\n')
    study = Study.from_toml(path)
    study.check(installed_registry)
    [run] = expand(study)
    assert _settings(study, run, False).joint_parameters == {"scaphotrapezial": "contact"}
    # the joints are in the run's key; without the table the key is what it was
    plain = Study.from_toml(write(tmp_path, LEAST_STUDY))
    [plain_run] = expand(plain)
    key, inputs = run_key(study, run, installed_registry, False)
    assert inputs["joints"] == {"scaphotrapezial": "contact"}
    plain_key, plain_inputs = run_key(plain, plain_run, installed_registry, False)
    assert "joints" not in plain_inputs and plain_key != key
    for table, message in (
        ('scaphotrapezial = "glued"', r"\[joints\]: .*'scaphotrapezial' is 'glued'"),
        ("hinge = 1", r"\[joints\]: wrist-joints: unknown parameter\(s\) \['hinge'\]"),
    ):
        path = write(tmp_path, LEAST_STUDY + f"[joints]\n{table}\n")
        with pytest.raises(InputError, match=message):
            Study.from_toml(path).check(installed_registry)


def test_the_cli_refuses_a_broken_study_and_writes_nothing(tmp_path, capsys):
    path = write(
        tmp_path, 'name = "s"\nanatomy = "wrist"\nconstructs = ["healthy"]\nload_cases = 3\n'
    )
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"study {path}, line 4: load_cases" in err and "Traceback" not in err
    assert not out.exists()


def test_init_copies_the_study_with_its_plans(tmp_path, capsys):
    target = tmp_path / "mine"
    assert main(["init", "fca", str(target)]) == 0
    assert {p.name for p in target.iterdir()} == {"fca.toml", "fca-dorsal.toml", "fca-radial.toml"}
    copied = Study.from_toml(target / "fca.toml")
    assert copied.plan_path("fca-dorsal.toml") == target / "fca-dorsal.toml"
    assert main(["init", "fca", str(target)]) == 2  # never over an existing folder
    assert "exists" in capsys.readouterr().err


EXAMPLES = Path(__file__).parents[1] / "docs" / "examples" / "studies"


def test_a_placement_sweep_lays_each_placement_over_one_plan(installed_registry):
    study = Study.from_toml(EXAMPLES / "radial-plate-turn.toml")
    study.check(installed_registry)
    runs = expand(study)
    constructs = Constructs(study, installed_registry)
    labels = [constructs.label(r.construct) for r in runs]
    assert labels == [
        "radial-offset",
        "radial-turned-6",
        "radial-turned-3",
        "radial-turned+3",
        "radial-turned+6",
    ]
    keys = {run_key(study, r, installed_registry, False)[0] for r in runs}
    assert len(keys) == 5  # each construct its own run
    [step] = [s for s in constructs.plan("radial-turned-6").steps if s.step == "place_implant"]
    assert step.parameters["placement"] == {"spin_deg": -6.0}
    assert step.parameters["parameters"]["offset"] == 2.5  # the plan's own, kept
    # The turn is the plate's: turned 6 deg about its normal from where the plan puts it.
    base = constructs.get(runs[0].construct).implants[0].placement
    turned = constructs.get("radial-turned-6").implants[0].placement
    assert np.allclose(turned.normal, base.normal, atol=1e-9)
    cos = float(turned.frame[:, 0] @ base.frame[:, 0])
    assert np.degrees(np.arccos(min(cos, 1.0))) == pytest.approx(6.0, abs=1e-6)


def test_two_plans_of_one_plate_are_told_apart_by_their_file_names(tmp_path, installed_registry):
    plans = Path(__file__).parents[1] / "docs" / "plans"
    for name in ("a", "b"):
        (tmp_path / f"{name}.toml").write_text((plans / "fca-dorsal.toml").read_text())
    path = write(
        tmp_path,
        """\
        name = "s"
        anatomy = "wrist"
        constructs = ["a.toml", "b.toml", "healthy"]
        load_cases = ["max-grip"]
        """,
    )
    study = Study.from_toml(path)
    constructs = Constructs(study, installed_registry)
    assert [constructs.label(c) for c in study.constructs] == ["a", "b", "healthy"]


@pytest.mark.parametrize(
    ("entry", "message"),
    [
        ('{ name = "t", plan = "p.toml", placement = { spin = 3.0 } }', "line 3: constructs"),
        ('{ name = "healthy", plan = "p.toml" }', "'healthy' is used twice"),
        ('{ plan = "p.toml" }', "line 3: constructs"),
        ("3", "construct 1 is neither a plan file"),
    ],
)
def test_a_broken_construct_table_names_its_line(tmp_path, entry, message):
    path = write(
        tmp_path,
        f"""\
        name = "s"
        anatomy = "wrist"
        constructs = [{entry}]
        load_cases = ["max-grip"]
        """,
    )
    with pytest.raises(InputError, match=re.escape(message)):
        Study.from_toml(path)


def test_a_cohort_gives_each_construct_its_own_patient(installed_registry):
    from vsurgery.anatomy import load_anatomy

    study = Study.from_toml(EXAMPLES / "cohort.toml")
    study.check(installed_registry)
    constructs = Constructs(study, installed_registry)
    assert [constructs.label(c) for c in study.constructs] == [
        "dorsal-right",
        "radial-right",
        "dorsal-left",
        "radial-left",
        "dorsal-x0.9",
        "radial-x0.9",
        "dorsal-x1.1",
        "radial-x1.1",
    ]
    assert constructs.plan("dorsal-right").anatomy == "wrist"  # the plan's own
    assert constructs.plan("radial-left").anatomy == "wrist-left"
    small = constructs.plan("dorsal-x0.9").anatomy
    wrist = load_anatomy("wrist", installed_registry)
    extent = np.ptp(wrist.bone("lunate").mesh.vertices, axis=0)
    assert np.ptp(small.bone("lunate").mesh.vertices, axis=0) == pytest.approx(0.9 * extent)
    keys = {run_key(study, r, installed_registry, False)[0] for r in expand(study)}
    assert len(keys) == 8
