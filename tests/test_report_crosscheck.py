"""Comparing two solves of one model (`vsurgery.report.crosscheck`): the differences and
their verdicts, on solves whose numbers are chosen so that each is known."""

from __future__ import annotations

import json

import pytest

from vsurgery.report.crosscheck import compare, from_rest, markdown, read_solve


def solve(radius: float, joint: list[float], peak: float, share: float) -> dict:
    # 250 N applied along -y, carried by the radius and the ulna.
    return {
        "solution": {
            "reactions": {"radius": [0.0, radius, 0.0], "ulna": [0.0, 250.0 - radius, 0.0]}
        },
        "evaluation": {
            "joint_forces": {
                "lunate-radius": {"force_N": joint},
                "hamate-pisiform": {"force_N": [0.1, 0.0, 0.0]},
            },
            "implant": {
                "peak_von_mises_MPa": {"raw": peak, "filtered": peak},
                "peak_by_part_MPa": {"plate": peak, "screw-1": 50.0},
            },
            "load_share": {"radius_ulna": {"radius": share, "ulna": 100.0 - share}},
        },
    }


def test_each_quantity_is_judged_by_its_own_tolerance(tmp_path):
    embedded = solve(200.0, [0.0, 200.0, 0.0], 110.0, 80.0)
    ccx = solve(203.0, [0.0, 190.0, 8.0], 100.0, 81.0)
    rows = {(r.quantity, r.subject): r for r in compare(embedded, ccx)}
    # Radius: 3 N of 203 N, 1.5 %; ulna: 3 N of 50 N, 6 %.
    assert rows[("reaction", "radius")].relative == pytest.approx(3.0 / 203.0)
    assert rows[("reaction", "radius")].within is True
    assert rows[("reaction", "ulna")].relative == pytest.approx(3.0 / 50.0)
    assert rows[("reaction", "ulna")].within is False
    # The radiolunate joint: |(0, 10, -8)| = 12.8 N of 200 N, 6.4 %, beyond 5 %.
    lunate = rows[("joint force", "lunate-radius")]
    assert lunate.relative == pytest.approx(12.806 / 200.0, rel=1e-4) and not lunate.within
    # A joint carrying 0.1 N in both is judged against 5 % of the 250 N load: the same.
    assert rows[("joint force", "hamate-pisiform")].relative == 0.0
    # Peaks: 10 MPa of 110, 9.1 %, within 10 %; load shares in points, not judged.
    assert rows[("implant peak", "peak (raw)")].relative == pytest.approx(10.0 / 110.0)
    assert rows[("implant peak", "plate")].within is True
    share = rows[("load share", "radius_ulna: radius")]
    assert share.relative == pytest.approx(1.0) and share.within is None
    # The table says it, and the solves read back from the files a solve writes.
    table = markdown("dorsal, max-grip", list(rows.values()), ("embedded", "ccx"))
    assert "| reaction | ulna | 50 N | 47 N | 6.00 % | 2 % | **no** |" in table
    for name, data in ccx.items():
        (tmp_path / f"{name}.json").write_text(json.dumps(data))
    assert read_solve(tmp_path) == ccx


def test_a_solve_that_carries_load_at_rest_is_compared_by_what_the_load_adds():
    embedded = solve(200.0, [0.0, 200.0, 0.0], 110.0, 80.0)
    # ccx presses the radius by 4 N and the lunate onto it by 5 N before any load; at rest
    # its reactions balance (the forearm pushed apart), the load adds what the embedded has
    loaded = solve(204.0, [0.0, 205.0, 0.0], 140.0, 82.0)
    loaded["solution"]["reactions"]["ulna"] = [0.0, 46.0, 0.0]
    rest = solve(4.0, [0.0, 5.0, 0.0], 30.0, 0.0)
    rest["solution"]["reactions"]["ulna"] = [0.0, -4.0, 0.0]
    raw = {(r.quantity, r.subject): r for r in compare(embedded, loaded)}
    assert raw[("reaction", "ulna")].relative == pytest.approx(4.0 / 50.0)
    rows = {(r.quantity, r.subject): r for r in compare(embedded, from_rest(loaded, rest))}
    assert rows[("reaction", "radius")].second == pytest.approx(200.0)
    assert rows[("reaction", "ulna")].relative == pytest.approx(0.0, abs=1e-12)
    assert rows[("joint force", "lunate-radius")].relative == pytest.approx(0.0, abs=1e-12)
    # the hamate-pisiform joint carries its 0.1 N at rest too: the load adds nothing to it
    assert rows[("joint force", "hamate-pisiform")].second == 0.0
    assert {q for q, _ in rows} == {"reaction", "joint force"}
