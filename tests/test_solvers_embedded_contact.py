"""The embedded solver's penalty contact: its tangent against finite differences of its
forces, for a patch pressed into and sliding over a kinked master surface."""

from __future__ import annotations

import numpy as np
import pytest

from vsurgery.solvers.embedded.contact import PenaltyContact

RADIUS = 8.0  # mm


def cylinder_faces(radius, angles, heights, offset=0, flat=False):
    """Return (nodes (n, 3), 6-node triangles (f, 6), outward) on the cylinder of `radius`
    mm about the y axis: corners at `angles` (rad, from +z) x `heights` (mm); mid-side
    nodes on the cylinder, or at their corners' midpoints (`flat`: flat faces meeting at
    an angle, as a meshed bone's faces do)."""
    na, nh = len(angles), len(heights)
    a = np.interp(np.arange(2 * na - 1) / 2, np.arange(na), angles)
    h = np.interp(np.arange(2 * nh - 1) / 2, np.arange(nh), heights)
    aa, hh = np.meshgrid(a, h, indexing="ij")
    grid = np.stack([radius * np.sin(aa), hh, radius * np.cos(aa)], axis=-1)
    if flat:
        grid[1::2] = 0.5 * (grid[:-1:2] + grid[2::2])
        grid[:, 1::2] = 0.5 * (grid[:, :-1:2] + grid[:, 2::2])

    def node(i, j):
        return offset + i * (2 * nh - 1) + j

    faces = []
    for i in range(0, 2 * na - 2, 2):
        for j in range(0, 2 * nh - 2, 2):
            a0, b, c, d = node(i, j), node(i + 2, j), node(i + 2, j + 2), node(i, j + 2)
            mid_ac = node(i + 1, j + 1)
            faces.append([a0, b, c, node(i + 1, j), node(i + 2, j + 1), mid_ac])
            faces.append([a0, c, d, mid_ac, node(i + 1, j + 2), node(i, j + 1)])
    return grid.reshape(-1, 3), np.array(faces)


@pytest.fixture(scope="module")
def pressed_patch():
    """A curved patch 0.02 mm inside a cylinder whose three flat faces meet at 23 deg,
    slid 0.3 mm across them: (contact pair, nodes, displacements, first slave node)."""
    master, master_faces = cylinder_faces(
        RADIUS, np.linspace(-0.6, 0.6, 4), np.linspace(-3, 3, 4), flat=True
    )
    slave, slave_faces = cylinder_faces(
        RADIUS - 0.02, np.linspace(-0.25, 0.25, 4), np.linspace(-1.3, 1.4, 4), len(master)
    )
    nodes = np.vstack([master, slave])
    pair = PenaltyContact(
        "patch-cylinder",
        {6: slave_faces},
        {6: master_faces},
        nodes,
        stiffness=50.0,
        friction=0.0,
        stick_stiffness=50.0,
        adjust=0.0,
    )
    u = np.zeros_like(nodes)
    u[len(master) :] = [0.3, 0.1, 0.0]
    return pair, nodes, u, len(master)


def tangent_error(pair, nodes, u, first, direction, symmetric):
    """|finite-difference change of the slave's forces - tangent . d| / |the change|, for
    the slave moved along `direction`."""
    d = np.zeros_like(u)
    d[first:] = direction
    state = pair.initial_state()
    eps = 1e-5
    before = pair.evaluate(nodes + u, u, state, symmetric)
    after = pair.evaluate(nodes + u + eps * d, u + eps * d, state, symmetric)
    change = -(after.force - before.force)[first:] / eps
    predicted = (before.stiffness @ d.ravel()).reshape(-1, 3)[first:]
    assert np.linalg.norm(change) > 0
    return np.linalg.norm(change - predicted) / np.linalg.norm(change)


@pytest.mark.parametrize(
    ("direction", "exact", "symmetric"),
    # measured: 4.6% and 67% sliding across the faces, 1.4% and 23% pressing while sliding;
    # what the exact tangent still leaves out is the turning of the normal (of the order of
    # the pressure over the faces' size)
    [([1.0, 0.0, 0.0], 0.08, 0.5), ([1.0, 0.5, -0.3], 0.03, 0.15)],
)
def test_the_contact_tangent_follows_a_patch_sliding_over_kinked_faces(
    pressed_patch, direction, exact, symmetric
):
    pair, nodes, u, first = pressed_patch
    assert tangent_error(pair, nodes, u, first, direction, symmetric=False) < exact
    # the symmetric tangent leaves the gap's slope out, and is far off: the reason the
    # solver takes the unsymmetric one wherever its linear solver can
    assert tangent_error(pair, nodes, u, first, direction, symmetric=True) > symmetric


def test_a_patch_sliding_off_the_masters_rim_leaves_contact_gradually():
    """A patch pressed 0.1 mm into a flat master and slid past its edge: its points leave
    contact over as far as they are pressed in, not at once (cut off at once, a point of
    the wrist's scaphotrapezoid joint pressed 0.3 mm in at the rim carried 12 to 15 MPa in
    one Newton iterate and nothing in the next, and Newton cycled)."""
    flat = 1e5  # mm, the radius of a cylinder that is flat here
    master, master_faces = cylinder_faces(flat, np.linspace(-2e-5, 2e-5, 5), np.linspace(-2, 2, 5))
    slave, slave_faces = cylinder_faces(
        flat - 0.1, np.linspace(-5e-6, 5e-6, 3), np.linspace(-1, 1, 3), len(master)
    )
    nodes = np.vstack([master, slave])
    pair = PenaltyContact(
        "patch-edge", {6: slave_faces}, {6: master_faces}, nodes, 50.0, 0.0, 50.0, 0.0
    )
    state = pair.initial_state()
    slides = np.arange(0.0, 3.0, 0.01)  # mm along x: the master ends 1.5 mm past the patch
    normal = []
    for slide in slides:
        u = np.zeros_like(nodes)
        u[len(master) :, 0] = slide
        normal.append(pair.evaluate(nodes + u, u, state).normal)
    normal = np.array(normal)
    full = normal[0]
    assert full == pytest.approx(50.0 * 0.1 * 1.0 * 2.0, rel=1e-5)  # k_n x depth x area
    assert normal[-1] == 0.0
    assert np.abs(np.diff(normal)).max() < 0.02 * full


def test_an_overclosed_patch_starts_unloaded_where_overclosure_is_strain_free():
    """A patch set 0.1 mm into a flat master (as a plate set into a reamed pit overlaps a
    coarse bone mesh): as load, the penalty pushes it out with k_n x 0.1 mm from the
    start; strain-free, it starts touching, unloaded, and pressing it 0.01 mm further in
    carries k_n x 0.01 mm."""
    flat = 1e5  # mm
    master, master_faces = cylinder_faces(flat, np.linspace(-2e-5, 2e-5, 5), np.linspace(-2, 2, 5))
    slave, slave_faces = cylinder_faces(
        flat - 0.1, np.linspace(-5e-6, 5e-6, 3), np.linspace(-1, 1, 3), len(master)
    )
    nodes = np.vstack([master, slave])
    area = 1.0 * 2.0  # mm^2
    pressed = np.zeros_like(nodes)
    pressed[len(master) :, 2] = -0.01
    for strain_free, at_rest in ((False, 50.0 * 0.1 * area), (True, 0.0)):
        pair = PenaltyContact(
            "patch",
            {6: slave_faces},
            {6: master_faces},
            nodes,
            50.0,
            0.0,
            50.0,
            0.0,
            strain_free=strain_free,
        )
        state = pair.initial_state()
        zero = np.zeros_like(nodes)
        assert pair.evaluate(nodes, zero, state).normal == pytest.approx(
            at_rest, rel=1e-5, abs=1e-9
        )
        further = pair.evaluate(nodes + pressed, pressed, state).normal
        assert further == pytest.approx(at_rest + 50.0 * 0.01 * area, rel=1e-5)


def test_a_patch_inside_a_concave_kink_starts_unloaded_at_a_clearance_of_0(monkeypatch):
    """A patch 0.6 mm inside a concave master (a reamed bed's floor and wall: two flat faces
    meeting at 46 deg, the master's solid outside the cylinder), at a clearance of 0:
    each point moved out along its first normal finds the other face still over it, and
    the pair carried 29 N at rest (at a tenth of the grip the dorsal plate's peak was
    446 MPa, ccx's on the same deck 25 MPa). Moved out again until nothing is left inside,
    it carries under 0.02 % of the 300 N that the overlap would press with as load."""
    from vsurgery.solvers.embedded import contact

    def reversed_faces(faces):  # normals toward the axis: the master's solid is r > R
        return faces[:, [0, 2, 1, 5, 4, 3]]

    master, master_faces = cylinder_faces(
        RADIUS, np.linspace(-0.8, 0.8, 3), np.linspace(-3, 3, 3), flat=True
    )
    slave, slave_faces = cylinder_faces(
        RADIUS + 0.6, np.linspace(-0.3, 0.3, 5), np.linspace(-1, 1, 3), len(master)
    )
    nodes = np.vstack([master, slave])
    faces = ({6: reversed_faces(slave_faces)}, {6: reversed_faces(master_faces)})

    def at_rest() -> float:
        pair = PenaltyContact("bed", *faces, nodes, 50.0, 0.0, 50.0, 0.0, clearance=0.0)
        zero = np.zeros_like(nodes)
        return pair.evaluate(nodes, zero, pair.initial_state()).normal

    as_load = 50.0 * 0.6 * (RADIUS + 0.6) * 0.6 * 2.0  # k_n x depth x area, N
    assert at_rest() < 2e-4 * as_load
    monkeypatch.setattr(contact, "CLOSING_PASSES", 0)  # moved out once, along one normal
    assert at_rest() > 0.05 * as_load


def test_a_contact_pair_names_an_unknown_overclosure_rule():
    from vsurgery.errors import ModelError
    from vsurgery.fe.model import ContactPair

    with pytest.raises(ModelError, match="overclosure 'shrink' is not one of load, strain-free"):
        ContactPair("plate-bone", "plate", "bone", "behaviour", overclosure="shrink")
