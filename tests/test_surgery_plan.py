"""Surgical plans: the reference study's two constructs from the example plans in docs/,
plan files, and the errors a plan can make, each naming its cause."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np
import pytest

from vsurgery.cli import main
from vsurgery.errors import InputError, SurgeryError, UnknownNameError
from vsurgery.surgery.plan import PlanStep, SurgicalPlan

PLANS = Path(__file__).parents[1] / "docs" / "plans"
FOUR = ["lunate", "capitate", "hamate", "triquetrum"]


def test_the_dorsal_construct_is_the_studys(fca_constructs, surgeon_accepts, shafts_in_bone):
    construct = fca_constructs["dorsal"]
    surgeon_accepts(construct)
    assert "scaphoid" not in construct.bones
    [plate] = construct.implants
    held = [screw.holds for screw in plate.screws]
    # Seven screws: two each in lunate, capitate and triquetrum, one in the hamate.
    assert sorted(held) == sorted(
        [("lunate",)] * 2 + [("capitate",)] * 2 + [("hamate",)] + [("triquetrum",)] * 2
    )
    rows = {r.check: r for r in construct.checks.rows if r.subject == "dorsal-spider"}
    assert rows["plate protrusion"].value <= 0.3  # flush: reamed into the dorsal surface
    assert all(s.angulation_deg <= 15.0 + 1e-9 for s in plate.screws)
    assert set(construct.fused_with("lunate")) == set(FOUR)
    # Turned to neutral, the lunate had its joints' cartilage fitted again (the scaphoid's
    # is gone with it): the radiolunate layers would otherwise cross.
    assert construct.history[1].details["cartilage_refitted"] == [
        "lunate-capitate",
        "lunate-triquetrum",
        "radius-lunate",
        "ulna-lunate",
    ]
    # 8 to 10 mm screws, all aimed out of the cone's centre toward deeper bone (they were
    # 6 to 11 mm, three with 3.6 to 5.9 mm of bone, aimed each for itself at the dome's
    # converging axes): 6.5 to 8.5 mm of shaft in bone each.
    lengths = sorted(s.length for s in plate.screws)
    assert lengths[0] >= 8.0 and lengths[-1] <= 11.0
    assert min(inside for inside, _ in shafts_in_bone(construct, plate)) >= 6.5


def test_the_radial_construct_is_the_studys(fca_constructs, surgeon_accepts, shafts_in_bone):
    construct = fca_constructs["radial"]
    surgeon_accepts(construct)
    [plate] = construct.implants
    # Five screws, each across a fusion site: lunate into triquetrum, capitate into hamate.
    assert sorted(s.holds for s in plate.screws) == sorted(
        [("lunate", "triquetrum")] * 2 + [("capitate", "hamate")] * 3
    )
    assert plate.parameters["offset"] == 2.5 and plate.seat_bones == ("lunate", "capitate")
    holds = [r for r in construct.checks.rows if r.check == "screw holds"]
    assert len(holds) == 5 and all(r.status == "pass" for r in holds)
    # 19 to 26 mm screws, 16 to 23 mm of bone each; the plate, moved clear of the radius
    # through the sweep, no longer touches it at 37.2 deg.
    lengths = sorted(s.length for s in plate.screws)
    assert lengths[0] >= 19.0 and lengths[-1] <= 26.0
    assert min(inside for inside, _ in shafts_in_bone(construct, plate)) >= 15.0


def test_a_plan_file_reads_into_its_steps():
    plan = SurgicalPlan.from_toml(PLANS / "fca-dorsal.toml")
    assert [s.step for s in plan.steps] == [
        "excise",
        "realign",
        "remove_cartilage",
        "fuse",
        "place_implant",
    ]
    assert plan.steps[4].parameters["parameters"]["diameter"] == 17.0
    assert plan.cartilage.thick == 0.8 and plan.cartilage.thin == 0.7
    assert plan.ligaments == "wrist-carpal"


def test_an_older_plan_s_cartilage_keys_are_read_under_their_new_names(tmp_path, caplog):
    # radiocarpal and intercarpal were the thick and thin thicknesses' names: still read,
    # to the same spec, with a warning naming the line and the new key.
    old = tmp_path / "old.toml"
    old.write_text(
        'anatomy = "wrist"\n[cartilage]\nmode = "fixed"\nradiocarpal = 0.9\nintercarpal = 0.6\n'
    )
    with caplog.at_level(logging.WARNING, logger="vsurgery.surgery.plan"):
        plan = SurgicalPlan.from_toml(old)
    assert (plan.cartilage.mode, plan.cartilage.thick, plan.cartilage.thin) == ("fixed", 0.9, 0.6)
    assert [r.getMessage() for r in caplog.records] == [
        f"plan {old}, line 4: cartilage.radiocarpal is an old name, read as cartilage.thick "
        "(the same thickness, mm); write thick instead",
        f"plan {old}, line 5: cartilage.intercarpal is an old name, read as cartilage.thin "
        "(the same thickness, mm); write thin instead",
    ]
    renamed = tmp_path / "new.toml"
    renamed.write_text('anatomy = "wrist"\n[cartilage]\nmode = "fixed"\nthick = 0.9\nthin = 0.6\n')
    assert SurgicalPlan.from_toml(renamed).cartilage == plan.cartilage
    both = tmp_path / "both.toml"
    both.write_text('anatomy = "wrist"\n[cartilage]\nthick = 0.9\nradiocarpal = 0.8\n')
    with pytest.raises(
        InputError,
        match=r"both.toml, line 4: cartilage: radiocarpal is the old name of thick, and both "
        "are given; keep thick",
    ):
        SurgicalPlan.from_toml(both)


def test_plan_file_errors_are_named(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('anatomy = "wrist"\ncolour = "blue"\n')
    with pytest.raises(InputError, match=r"bad.toml, line 2: colour is not a known key"):
        SurgicalPlan.from_toml(bad)
    bad.write_text('anatomy = "wrist"\n[[steps]]\nbone = "scaphoid"\n')
    with pytest.raises(InputError, match="step 1 does not say which step"):
        SurgicalPlan.from_toml(bad)
    bad.write_text("anatomy = [\n")
    with pytest.raises(InputError, match="not valid TOML"):
        SurgicalPlan.from_toml(bad)


def test_an_unknown_step_is_refused_before_any_step_runs(shipped_wrist, installed_registry):
    plan = SurgicalPlan(
        shipped_wrist, (PlanStep("excise", {"bone": "scaphoid"}), PlanStep("excize"))
    )
    with pytest.raises(
        UnknownNameError,
        match=r"step 2 \(excize\): unknown surgical step 'excize'; did you mean 'excise'\?",
    ):
        plan.run(installed_registry)


def test_an_unknown_implant_is_named(shipped_wrist, installed_registry):
    plan = SurgicalPlan(
        shipped_wrist, (PlanStep("place_implant", {"implant": "dorsal-spyder"}),), ligaments=None
    )
    with pytest.raises(
        UnknownNameError, match="unknown implant 'dorsal-spyder'; did you mean 'dorsal-spider'"
    ):
        plan.run(installed_registry)


def test_a_plan_with_a_missing_bone_names_it(shipped_wrist, installed_registry):
    plan = SurgicalPlan(shipped_wrist, (PlanStep("excise", {"bone": "scafoid"}),), ligaments=None)
    with pytest.raises(
        SurgeryError,
        match=r"step 1 \(excise\): excise needs scafoid, but 'scafoid' is not in the "
        r"anatomy \(did you mean 'scaphoid'\?\)",
    ):
        plan.run(installed_registry)


def test_an_implant_on_an_excised_bone_names_the_step_that_took_it(
    shipped_wrist, installed_registry
):
    plan = SurgicalPlan(
        shipped_wrist,
        (
            PlanStep("excise", {"bone": "lunate"}),
            PlanStep("place_implant", {"implant": "dorsal-spider"}),
        ),
        ligaments=None,
    )
    with pytest.raises(
        SurgeryError,
        match=r"step 2 \(place_implant\): the dorsal spider plate needs lunate, but lunate "
        r"was removed by step 1 \(excised the lunate whole",
    ):
        plan.run(installed_registry)


def test_vsurgery_plan_writes_the_construct(tmp_path, capsys):
    out = tmp_path / "fca"
    assert main(["plan", str(PLANS / "fca-dorsal.toml"), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "step 5 (place_implant): placed the dorsal-spider plate with 7 screws" in printed
    assert "0 failed" in printed
    data = json.loads((out / "construct.json").read_text())
    assert [s["step"] for s in data["construct"]["steps"]] == [
        "excise",
        "realign",
        "remove_cartilage",
        "fuse",
        "place_implant",
    ]
    assert data["construct"]["checks"] and data["plan"]["name"].startswith("Four-corner")
    assert len(list((out / "implants").rglob("screw-*.stl"))) == 7
    assert (out / "implants" / "1-dorsal-spider" / "plate.stl").stat().st_size > 10_000
    assert not (out / "bones" / "scaphoid.stl").exists()
    assert (out / "construct.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_vsurgery_plan_reports_a_user_error_in_one_line(tmp_path, capsys):
    plan = tmp_path / "p.toml"
    plan.write_text('anatomy = "wrist"\n[[steps]]\nstep = "excize"\nbone = "scaphoid"\n')
    assert main(["plan", str(plan), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown surgical step 'excize'" in err[0]
    assert not (tmp_path / "o").exists()


def test_the_construct_picture_shows_the_fusion_the_implant_and_the_excision(
    fca_constructs, tmp_path
):
    from matplotlib.image import imread
    from vsurgery_wrist.region import BONE_COLOURS

    from vsurgery.report.construct import FUSED_COLOURS, draw_construct
    from vsurgery.report.render import PART_COLOURS

    def share(image: np.ndarray, colour, tolerance: float = 0.12) -> float:
        """The share of the picture within `tolerance` of `colour` in hue, any shade."""
        rgb = image[..., :3] / np.maximum(image[..., :3].max(axis=-1, keepdims=True), 1e-6)
        target = np.asarray(colour) / max(colour)
        return float(np.mean(np.abs(rgb - target).max(axis=-1) < tolerance))

    construct = fca_constructs["dorsal"]
    with_cartilage = imread(draw_construct(construct, tmp_path / "c.png"))
    without = imread(draw_construct(construct, tmp_path / "n.png", cartilage=False))
    # The fused block stands out in its warm colours, the plate and screws in theirs.
    # (The picture of before, in the anatomy's colours and grey implants: 0 of each.)
    assert share(with_cartilage, FUSED_COLOURS[0]) > 0.002  # the lunate, orange
    assert share(with_cartilage, FUSED_COLOURS[1]) > 0.005  # the capitate
    assert share(with_cartilage, PART_COLOURS["plate"]) > 0.003
    assert share(with_cartilage, PART_COLOURS["screw"]) > 0.001
    # The lunate is no longer drawn in the anatomy's light blue, which the cartilage's
    # blue was taken for (0.7 % of the picture before).
    assert share(with_cartilage, BONE_COLOURS["lunate"], 0.05) < 0.001
    # The cartilage is subdued: with it or without, the picture differs on a few percent
    # of its pixels.
    changed = np.abs(with_cartilage[..., :3] - without[..., :3]).max(axis=-1) > 0.1
    assert 0.002 < changed.mean() < 0.08


def test_write_failed_publishes_the_failed_construct_and_still_exits_2(tmp_path, capsys):
    # A screw tilted 18 deg in a hole whose cone is 15 deg: a hard failure of the checks.
    plan = tmp_path / "tilted.toml"
    plan.write_text(
        (PLANS / "fca-dorsal.toml").read_text() + "\n[steps.placement.screws.lunate-1]\n"
        "tilt_deg = 18.0\n"
    )
    out = tmp_path / "fca"
    argv = ["plan", str(plan), "--out", str(out), "--no-picture", "--write-failed"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("vsurgery: error: 1 hard check(s) failed: screw angulation ")
    assert "dorsal-spider / lunate-1: 18.00 deg (limit <= 15)" in err
    data = json.loads((out / "construct.json").read_text())
    failed = [r for r in data["construct"]["checks"] if r["status"] == "fail"]
    assert [(r["check"], r["subject"]) for r in failed] == [
        ("screw angulation", "dorsal-spider / lunate-1")
    ]
