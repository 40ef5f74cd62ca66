"""A plate's screws chosen together: clear of each other, holding first, on blocks whose
purchase is analytic."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from vsurgery.errors import SurgeryError
from vsurgery.geometry.boolean import union
from vsurgery.geometry.collision import segment_distances
from vsurgery.geometry.transforms import frame_from_normal, tilted
from vsurgery.surgery.screws.screw_set import (
    Hole,
    blanks,
    choose_screw_set,
    fit_screws,
    hole_options,
)
from vsurgery.surgery.screws.trajectory import ScrewSpec
from vsurgery.surgery.state.implant import Placement, ScrewChoice

SPEC = ScrewSpec(diameter=2.4, head_height=1.5, lengths=tuple(range(6, 41)), margin=1.0)
FRAME = frame_from_normal(np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]))
PLATE = Placement(origin=np.zeros(3), frame=FRAME)


def block(top: float, depth: float) -> trimesh.Trimesh:
    """A 40 x 40 mm block from z = top - depth to z = top."""
    return trimesh.creation.box(bounds=[[-20, -20, top - depth], [20, 20, top]])


def converging_holes() -> list[Hole]:
    """Two holes 4 mm apart whose nominal axes lean 10 deg toward each other: straight,
    their shafts would meet some 11 mm down."""
    down = np.array([0.0, 0.0, -1.0])
    return [
        Hole(
            f"h{k}",
            np.array([x, 0.0, 1.5]),
            tilted(down, 10.0, az, FRAME[:, 0]),
            15.0,
            ("lunate",),
        )
        for k, (x, az) in enumerate([(-2.0, 0.0), (2.0, 180.0)])
    ]


def shaft_gap(screws) -> float:
    a, b = screws
    ends = [(s.head + s.head_height * s.axis, s.tip) for s in (a, b)]
    (p0, p1), (q0, q1) = ends
    return float(segment_distances(p0[None], p1[None], q0[None], q1[None])[0])


def test_screws_aimed_together_keep_clear_where_each_aimed_alone_would_cross():
    bones = {"lunate": block(0.0, 20.0)}
    holes = converging_holes()
    # Each alone takes its nominal axis (a 20 mm block holds every direction of the cone
    # alike; the straighter wins): the two shafts would cross.
    alone = [hole_options(bones, h, PLATE.choice(h.name), FRAME, SPEC)[0] for h in holes]
    p = [h.head + SPEC.head_height * a.axis for h, a in zip(holes, alone, strict=True)]
    q = [h.head + a.length * a.axis for h, a in zip(holes, alone, strict=True)]
    assert segment_distances(p[0][None], q[0][None], p[1][None], q[1][None])[0] < 2.4
    screws, final = fit_screws(bones, holes, PLATE, SPEC, head_diameter=2.4)
    # Together they keep the shafts 2.4 mm (a diameter) plus 0.5 mm apart, both holding:
    # turned the cone's full 15 deg outward (5 deg past the block's normal), 21 and 22 mm
    # long, 19.5 and 20.4 mm of bone.
    assert shaft_gap(screws) >= 2.4 + 0.5 - 1e-9
    assert [round(s.angulation_deg, 6) for s in screws] == [15.0, 15.0]
    chosen = choose_screw_set(bones, holes, PLATE, SPEC, 2.4)
    assert chosen.holding == 2 and all(a.in_bone >= 19.0 for a in chosen.aims)
    assert set(final.screws) == {"h0", "h1"}


def test_a_placement_where_a_screw_cannot_hold_is_left_at_once():
    # 6 mm of bone below the plate's underside: a 7 mm screw ends 1 mm short of the far
    # face only tilted 20.4 deg or more from the block's normal (7.5 / cos = 8), in bone
    # from 1.5 / cos = 1.6 mm: 5.4 mm at most, short of 6; the cone reaches 25 deg.
    thin = {"lunate": block(0.0, 6.0)}
    holes = converging_holes()
    assert choose_screw_set(thin, holes, PLATE, SPEC, 2.4, only_holding=True) is None
    for hole in holes:
        options = hole_options(thin, hole, PLATE.choice(hole.name), FRAME, SPEC)
        assert 5.3 < max(a.in_bone for a in options) <= 7.0 - 1.5 / (7.5 / 8.0) + 1e-9
    # Without only_holding the set is still made, of screws that seat but do not hold (the
    # checks warn of them).
    chosen = choose_screw_set(thin, holes, PLATE, SPEC, 2.4)
    assert chosen.holding == 0 and len(chosen.aims) == 2
    # No bone under the holes: no trajectory, named.
    beside = {"lunate": block(0.0, 20.0).apply_translation([60.0, 0.0, 0.0])}
    with pytest.raises(SurgeryError, match="screw h0: no direction in its hole's cone"):
        choose_screw_set(beside, holes, PLATE, SPEC, 2.4)


def stepped_block() -> trimesh.Trimesh:
    """A 40 x 40 mm block, 6 mm deep where x < 0 and 20 mm deep where x > 0 (top z = 0)."""
    deep = trimesh.creation.box(bounds=[[0, -20, -20], [20, 20, 0]])
    return union([block(0.0, 6.0), deep], "stepped block")


def parallel_holes() -> list[Hole]:
    """Two straight holes 16 mm apart into the lunate: h0 over its 6 mm part, where no
    direction of a 15 deg cone gives 6 mm of shaft in bone, h1 over its 20 mm part."""
    down = np.array([0.0, 0.0, -1.0])
    return [
        Hole(f"h{k}", np.array([x, 0.0, 1.5]), down, 15.0, ("lunate",))
        for k, x in enumerate([-8.0, 8.0])
    ]


def test_a_screw_that_cannot_hold_is_left_out_where_its_bone_keeps_one_that_does():
    bones = {"lunate": stepped_block()}
    assert bones["lunate"].is_volume and np.isclose(bones["lunate"].bounds[0, 2], -20.0)
    holes = parallel_holes()
    screws, final = fit_screws(bones, holes, PLATE, SPEC, head_diameter=4.0)
    assert [s.name for s in screws] == ["h1"]
    assert final.screws["h0"] == ScrewChoice(empty=True) and not final.screws["h1"].empty
    assert list(final.screws) == ["h0", "h1"]  # the holes' order
    # The empty hole is drilled along its nominal axis by the shortest stock screw.
    [blank] = blanks(holes, final, SPEC, 4.0)
    assert blank.name == "h0" and blank.length == 6.0
    assert np.allclose(blank.axis, [0.0, 0.0, -1.0]) and np.allclose(blank.head, holes[0].head)
    # The plan decides where it says so: h0 filled although it does not hold, or h1 left
    # empty, and then h0 stays, the lunate's only screw.
    forced = Placement(PLATE.origin, PLATE.frame, {"h0": ScrewChoice(empty=False)})
    screws, final = fit_screws(bones, holes, forced, SPEC, head_diameter=4.0)
    assert [s.name for s in screws] == ["h0", "h1"] and final.screws["h0"].empty is False
    chosen = choose_screw_set(bones, holes[:1], PLATE, SPEC, 4.0)
    assert not chosen.aims[0].holds
    emptied = Placement(PLATE.origin, PLATE.frame, {"h1": ScrewChoice(empty=True)})
    screws, final = fit_screws(bones, holes, emptied, SPEC, head_diameter=4.0)
    assert [s.name for s in screws] == ["h0"] and final.screws["h1"].empty
    # A bone whose screws none holds keeps them all (the checks warn of them).
    thin = {"lunate": block(0.0, 6.0)}
    screws, _ = fit_screws(thin, holes, PLATE, SPEC, head_diameter=4.0)
    assert [s.name for s in screws] == ["h0", "h1"]
