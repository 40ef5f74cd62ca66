"""The healthy wrist and the radial construct solved by the embedded solver and read joint by
joint (issue 12), at the suite's coarse mesh (`coarse_settings`) and a tenth of the grip,
ramped in increments of half of it: the full grip takes 6 to 9 minutes at this mesh
(docs/evaluation.md), this about 3 each beside another solve (the healthy wrist: 5
increments, 31 Newton iterations; with the grip's own increments, a tenth of the step, 9
and 44 with the solver of 2026-12-24, and the same load shares to 0.01 points). The
healthy wrist's load shares are checked against the study's literature values, as the
study checks its own model, but for the split between the two fossae, which the coarse
mesh moves by 5 points; the radial construct's implant is read screw by screw, where each
screw crosses from the one bone it holds into the other. The suite's 15 minutes hold no
wrist solve (it runs in 13 to 15 without one, and
two pytest-xdist workers took 16.5 with it), so the module runs when
VSURGERY_STUDY_TESTS=1 (`VSURGERY_STUDY_TESTS=1 ./run.sh test tests/test_wrist_solve.py`)."""

from __future__ import annotations

import os
import re
from dataclasses import replace

import pytest
from vsurgery_wrist import GRIP_FORCES_N

from vsurgery.model.build import build_model
from vsurgery.model.implants import screw_body
from vsurgery.plugins.manager import get_plugin_manager
from vsurgery.plugins.registry import Registry
from vsurgery.report.evaluation import equilibrium_error, evaluate

#: The study's cadaver figures for the healthy wrist, percent (its acceptance threshold:
#: 10 points): radius / ulna, and radioscaphoid / radiolunate / TFCC.
LITERATURE = {
    "radius_ulna": {"radius": 80.0, "ulna": 20.0},
    "carpus": {"radioscaphoid": 50.0, "radiolunate": 35.0, "TFCC": 15.0},
}
SCALE = 0.1

pytestmark = pytest.mark.skipif(
    os.environ.get("VSURGERY_STUDY_TESTS") != "1",
    reason="two wrist solves of 3 minutes each: set VSURGERY_STUDY_TESTS=1 to run them",
)


def _tenth_of_the_grip(construct, settings):
    """(built model, solution, evaluation) of `construct` under a tenth of the grip."""
    registry = Registry(get_plugin_manager(autoload=True))
    settings = replace(settings, load_scale=SCALE)
    built = build_model(construct, registry, "max-grip", settings=settings)
    [step] = built.model.steps
    half = 0.5 * step.time
    step = replace(step, initial_increment=half, maximum_increment=half)
    built = replace(built, model=replace(built.model, steps=(step,)))
    solution = registry.solver("embedded").solve(built.model, registry=registry)
    return built, solution, evaluate(built, solution)


@pytest.fixture(scope="module")
def healthy_grip(healthy_construct, coarse_settings):
    """The healthy wrist under a tenth of the grip (`_tenth_of_the_grip`)."""
    return _tenth_of_the_grip(healthy_construct, coarse_settings)


@pytest.fixture(scope="module")
def radial_grip(fca_constructs, coarse_settings):
    """The radial construct under a tenth of the grip (`_tenth_of_the_grip`)."""
    return _tenth_of_the_grip(fca_constructs["radial"], coarse_settings)


def test_the_solve_converges_in_equilibrium_with_its_dampers_settled(healthy_grip):
    built, solution, evaluation = healthy_grip
    assert evaluation["solver"]["name"] == "embedded" and evaluation["solver"]["converged"]
    assert solution.increments[-1].converged and solution.increments[-1].time == 1.0
    assert equilibrium_error(built.model, solution) == evaluation["equilibrium_error"] < 0.005
    # The dampers that hold the carpus until its joints close carry (almost) nothing at the
    # end: the last increment's stabilisation energy is under 0.05% of the strain energy.
    [*_, last] = (line for line in solution.log if re.match(r"step '.*' increment \d+:", line))
    share = float(re.search(r"stabilisation energy ([0-9.]+)%", last).group(1))
    assert share < 0.05, last


def test_the_forearm_carries_the_grip_as_the_literature_says(healthy_grip):
    _, _, evaluation = healthy_grip
    shares, detail = evaluation["load_share"], evaluation["load_share_detail"]
    for group, literature in LITERATURE.items():
        assert set(shares[group]) == set(literature)
        assert sum(shares[group].values()) == pytest.approx(100.0, abs=1e-9)
    # The study's check, 10 points from the literature: the radius / ulna split, the TFCC,
    # and the two fossae together.
    radius_ulna, carpus = shares["radius_ulna"], shares["carpus"]
    assert abs(radius_ulna["radius"] - 80.0) <= 10.0 and detail["radius_ulna"]["passed"]
    assert abs(carpus["TFCC"] - 15.0) <= 10.0, carpus
    assert abs(carpus["radioscaphoid"] + carpus["radiolunate"] - 85.0) <= 10.0, carpus
    # How the fossae share it depends on the coarse mesh: two meshings (fTetWild's differ
    # from run to run) gave radioscaphoid / radiolunate 43.3 / 36.5 and 38.5 / 41.3 %,
    # the second 11.5 points off the literature's 50 (TFCC 20.3 and 20.2 %).
    for name in ("radioscaphoid", "radiolunate"):
        assert abs(carpus[name] - LITERATURE["carpus"][name]) <= 15.0, carpus
    # Along the forearm the radius and ulna carry most of the metacarpals' push; the rest
    # goes to the guides that let each metacarpal slide only along its own axis, which
    # leans off the forearm's (80% of it on the coarse wrist).
    forearm = sum(detail["radius_ulna"]["axial_force_N"].values())
    applied = SCALE * sum(GRIP_FORCES_N.values())
    assert 0.7 * applied < forearm < applied


def test_the_radial_construct_solves_and_its_implant_is_read_screw_by_screw(
    radial_grip, fca_constructs
):
    _, solution, evaluation = radial_grip
    assert evaluation["solver"]["converged"] and solution.increments[-1].time == 1.0
    assert evaluation["equilibrium_error"] < 0.005
    # after the arthrodesis: the springs in the scaphoid's place, the lunate fossa, the TFCC
    carpus = evaluation["load_share"]["carpus"]
    assert set(carpus) == {"scaphoid-springs", "radiolunate", "TFCC"}
    assert sum(carpus.values()) == pytest.approx(100.0, abs=1e-9)
    assert carpus["radiolunate"] == max(carpus.values()), carpus  # the study's expectation
    # The implant's peak: the whole grip gives 40.7 MPa at this mesh (docs/evaluation.md);
    # a tenth of it, about a tenth of that (measured: 3.4 MPa; the contacts make it less
    # than proportional). Nothing at the bonded interface is above the study's 500 MPa,
    # so the filter drops nothing.
    implant = evaluation["implant"]
    peak = implant["peak_von_mises_MPa"]
    assert 0.5 * 4.07 < peak["raw"] == peak["filtered"] < 1.5 * 4.07, peak
    assert implant["filter"]["elements_dropped"] == 0
    # Each of the five screws holds two fused bones and is read where it leaves the plate
    # and where it crosses from the one into the other, loaded axially and in bending.
    [plate] = fca_constructs["radial"].implants
    assert [row["screw"] for row in implant["screws"]] == [
        screw_body(plate, s) for s in plate.screws
    ]
    for screw, row in zip(plate.screws, implant["screws"], strict=True):
        first, second = screw.holds
        crossings = [section["crossing"] for section in row["sections"]]
        assert crossings == [f"plate-{first}", f"{first}-{second}"], row
        for section in row["sections"]:
            assert section["axial_MPa"] != 0.0 and section["bending_MPa"] > 0.0, row
            assert max(abs(section["axial_MPa"]), section["bending_MPa"]) < peak["raw"]
