"""The verdict: which construct's implant is less stressed under each load case, said from
the numbers of results.json alone (runs written here as a study writes them)."""

from __future__ import annotations

from vsurgery.report.comparison import hot_spot, rankings, verdict


def run(construct: str, case: str, peak: float, spot: float | None, variation="baseline"):
    implant = {"peak_von_mises_MPa": {"raw": peak, "filtered": peak}}
    if spot is not None:
        implant["hot_spot"] = {"volume_mm3": 1.0, "implant_MPa": spot, "part": "plate"}
    return {
        "status": "solved",
        "construct": construct,
        "load_case": case,
        "variation": variation,
        "metrics": {"implant": implant, "load_share_detail": {}},
    }


def results(*runs, bones=1.8):
    return {"runs": list(runs), "study": {"variations": [], "mesh": {"mesh_size": bones}}}


def test_the_constructs_are_ranked_by_peak_and_by_hot_spot():
    study = results(
        run("dorsal", "max-grip", 108.0, 30.0),
        run("radial", "max-grip", 72.0, 20.0),
        run("radial", "push-up", 50.0, 25.0),
        run("dorsal", "push-up", 60.0, 15.0),
    )
    assert rankings(study)["max-grip"] == [("radial", 72.0), ("dorsal", 108.0)]
    assert rankings(study, measure=hot_spot)["push-up"] == [("dorsal", 15.0), ("radial", 25.0)]
    grip, push = verdict(study)
    assert grip.startswith("Under max-grip, the radial construct's implant carries the lower")
    assert "72 MPa against 108 MPa" in grip and "33% lower" in grip
    assert (
        "most stressed 1 mm^3" in grip
        and "the radial construct is lower too: 20 against 30" in grip
    )
    # the two measures disagree under the push-up: the verdict says so
    assert push.startswith("Under push-up, the radial construct's")
    assert "the order is the other way round: the dorsal construct's is 15 MPa" in push
    assert "not one the mesh can be trusted with" in push


def test_a_run_evaluated_before_the_hot_spot_was_read_is_ranked_by_peak_alone():
    study = results(run("dorsal", "max-grip", 108.0, None), run("radial", "max-grip", 72.0, None))
    [sentence] = verdict(study)
    assert "72 MPa against 108 MPa" in sentence and "hot spot" not in sentence


def test_a_ranking_on_coarse_bones_is_said_to_say_little():
    runs = (run("dorsal", "max-grip", 108.0, 30.0), run("radial", "max-grip", 72.0, 20.0))
    assert len(verdict(results(*runs, bones=1.8))) == 1
    _, caution = verdict(results(*runs, bones=5.0))
    assert caution.startswith("The bones were meshed at 5 mm, coarser than 2.5 mm")
    assert "do not yet say which construct is better" in caution
