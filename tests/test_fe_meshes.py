"""Structured meshes: welding conforming meshes (bone and cartilage) into one, stacking
meshes that touch but stay apart, and a block's faces as a surface of the model."""

import numpy as np
import pytest

from vsurgery.errors import ModelError
from vsurgery.fe.elements import ELEMENT_TYPES
from vsurgery.fe.meshes import block_surface, box, element_volumes, stack, weld
from vsurgery.fe.model import ElementBlock


def test_a_cartilage_layer_welds_onto_its_bone_through_shared_nodes():
    bone = box((4, 4, 3), (2, 2, 2), "C3D10")
    layer = box((4, 4, 0.5), (2, 2, 1), "C3D15", origin=(0, 0, 3))
    nodes, (bone_conn, layer_conn) = weld([bone, layer])
    # Kuhn tets and wedges split a cell's z faces along the same diagonal, so the 5 x 5
    # quadratic grid at z = 3 is shared: 25 nodes fewer
    assert len(nodes) == len(bone[0]) + len(layer[0]) - 25
    np.testing.assert_array_equal(nodes[bone_conn], bone[0][bone[1]])
    np.testing.assert_array_equal(nodes[layer_conn], layer[0][layer[1]])
    shared = np.intersect1d(bone_conn, layer_conn)
    assert len(shared) == 25 and np.allclose(nodes[shared, 2], 3.0)
    assert element_volumes(nodes, layer_conn, ELEMENT_TYPES["C3D15"]).sum() == 8.0


def test_meshes_apart_stay_apart():
    a = box((1, 1, 1), (1, 1, 1), "C3D8")
    b = box((1, 1, 1), (1, 1, 1), "C3D8", origin=(0, 0, 1.05))
    nodes, _ = weld([a, b])
    assert len(nodes) == 16


def test_stacked_meshes_that_touch_keep_their_own_nodes_and_surfaces_count_over_blocks():
    lower = box((2, 2, 1), (2, 2, 1), "C3D8")
    upper = box((2, 2, 1), (1, 1, 1), "C3D10", origin=(0, 0, 1))
    nodes, (lower_conn, upper_conn) = stack([lower, upper])
    assert len(nodes) == len(lower[0]) + len(upper[0])  # the touching face not merged
    np.testing.assert_array_equal(nodes[upper_conn], upper[0][upper[1]])
    blocks = (
        ElementBlock("lower", "C3D8", lower_conn),
        ElementBlock("upper", "C3D10", upper_conn),
    )
    top = block_surface("lower-top", nodes, blocks, "lower", lambda p: np.isclose(p[:, 2], 1))
    bottom = block_surface(
        "upper-bottom", nodes, blocks, "upper", lambda p: np.isclose(p[:, 2], 1)
    )
    # the 4 hexahedra's top faces (S2, 0-based 1); the 6 Kuhn tets of the one upper cell
    # put 2 faces on z = 1, numbered after the lower block's 4 elements
    assert list(top.elements) == [0, 1, 2, 3] and set(top.faces) == {1}
    assert len(bottom.elements) == 2 and (bottom.elements >= 4).all()
    with pytest.raises(ModelError, match="no element block 'middle'"):
        block_surface("x", nodes, blocks, "middle", lambda p: p[:, 2] > 0)
