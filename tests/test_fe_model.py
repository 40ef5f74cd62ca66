"""The FE model: construction, lookups and the errors that name what is wrong."""

import dataclasses

import meshio
import numpy as np
import pytest

from vsurgery.errors import ModelError
from vsurgery.fe.materials import material_models
from vsurgery.fe.meshes import box, faces_where
from vsurgery.fe.model import (
    Boundary,
    ContactPair,
    ElementBlock,
    ElementSet,
    FEModel,
    Interaction,
    Material,
    NodalLoad,
    NodeSet,
    OutputRequest,
    Section,
    SpringSet,
    Step,
    Surface,
)
from vsurgery.fe.vtk import write_vtu


def two_block_model(**changes) -> FEModel:
    """A 2 x 1 x 1 mm bar: a C3D20 cube of bone beside a C3D15 wedge cube of cartilage."""
    bone_nodes, bone = box((1, 1, 1), (1, 1, 1), "C3D20")
    soft_nodes, soft = box((1, 1, 1), (1, 1, 1), "C3D15", origin=(1, 0, 0))
    nodes = np.concatenate([bone_nodes, soft_nodes])
    soft = soft + len(bone_nodes)
    fixed = np.flatnonzero(np.isclose(nodes[:, 0], 0))
    elements, faces = faces_where(
        nodes, soft, ElementBlock("x", "C3D15", soft).type, lambda p: np.isclose(p[:, 0], 2)
    )
    fields = dict(
        nodes=nodes,
        node_ids=np.arange(len(nodes)) + 101,
        blocks=(
            ElementBlock("bone", "C3D20", bone, ids=[7], part="lunate", region="cortical"),
            ElementBlock("soft", "c3d15", soft, ids=[8, 9], part="lunate", region="cartilage"),
        ),
        materials=(
            Material.linear_elastic("cortical", 18000.0, 0.2),
            Material.neo_hookean("cartilage", 0.28, 0.15),
        ),
        sections=(Section("bone", "cortical"), Section("soft", "cartilage")),
        node_sets=(NodeSet("fixed", fixed),),
        element_sets=(ElementSet("all", [0, 1, 2]),),
        surfaces=(Surface("end", elements + 1, faces),),
        springs=(SpringSet.tension_only("lig", [[0, 30]], 100.0),),
        steps=(
            Step(
                nlgeom=True,
                boundaries=(Boundary("fixed"),),
                loads=(NodalLoad("pull", [30], [[1.0, 0, 0]]),),
                outputs=(OutputRequest("node", "fixed", ("u", "RF")),),
            ),
        ),
    )
    fields.update(changes)
    return FEModel(**fields)


def test_indices_ids_and_materials():
    model = two_block_model()
    assert model.n_elements == 3
    assert model.block_offsets.tolist() == [0, 1, 3]
    assert model.element_ids.tolist() == [7, 8, 9]
    assert model.element_index([9, 7]).tolist() == [2, 0]
    assert model.node_index([101, 110]).tolist() == [0, 9]
    assert model.block("soft").element == "C3D15"
    assert model.block_material("soft").constants["C10"] == 0.28
    assert model.element_set("soft").tolist() == [1, 2]
    assert model.steps[0].outputs[0].variables == ("U", "RF")
    with pytest.raises(ValueError, match="read-only"):
        model.nodes[0, 0] = 5.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        model.heading = "x"


def test_surface_faces_are_outward_node_rings_on_the_surface():
    model = two_block_model()
    faces = model.surface_faces("end")
    assert sorted(faces) == [8]  # one quadratic quad on x = 2 (the other wedge has none)
    assert faces[8].shape == (1, 8)
    points = model.nodes[faces[8]]
    assert np.allclose(points[..., 0], 2.0)
    normal = np.cross(points[:, 1] - points[:, 0], points[:, 2] - points[:, 0])
    assert (normal[:, 0] > 0).all()  # outward is +x


def test_spring_curves_extend_linearly():
    lig = SpringSet.tension_only("lig", [[0, 1]], 100.0, slack=0.5)
    assert lig.force_at(np.array([-3.0, 0.4, 1.0, 5.0])).tolist() == [0, 0, 50, 450]
    push = SpringSet.compression_only("push", [[0, 1]], 20.0)
    assert push.force_at(np.array([-2.0, 2.0])).tolist() == [-40, 0]


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"node_sets": (NodeSet("fixed", [0, 999]),)}, "node set 'fixed' names node index 999"),
        ({"sections": (Section("bone", "cortical"),)}, "block 'soft': element 8 has no section"),
        (
            {"sections": (Section("bone", "cortical"), Section("soft", "glue"))},
            "no material 'glue'",
        ),
        (
            {"sections": (Section("all", "cortical"), Section("soft", "cartilage"))},
            "element 8 is already in the section on 'all'",
        ),
        ({"surfaces": (Surface("end", [0], [6]),)}, "element 7 has no face S7"),
        (
            {
                "contacts": (ContactPair("c", "end", "nowhere", "i"),),
                "interactions": (Interaction("i", 100.0),),
            },
            "master surface 'nowhere' is not in the model",
        ),
        ({"steps": (Step(boundaries=(Boundary("gone"),)),)}, "boundary on node set 'gone'"),
        ({"steps": ()}, "no step"),
        ({"node_ids": np.zeros(42, int)}, "node numbers repeat"),
    ],
)
def test_inconsistent_models_are_named_errors(changes, message):
    with pytest.raises(ModelError, match=message):
        two_block_model(**changes)


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: Surface("s", [], []), "surface 's' has no faces"),
        (lambda: ElementBlock("b", "C3D10", np.zeros((2, 4), int)), r"shape \(2, 4\)"),
        (lambda: Material("m", "linear-elastic", {"E": "stiff"}), "E = 'stiff' is not a number"),
        (lambda: Material("m", "", {}), "names no constitutive model"),
        (lambda: Material.linear_elastic("m", 100.0, 0.5), "nu = 0.5"),
        (lambda: SpringSet("s", [[0, 1]], [1.0, 0.0], [0, 1]), "must increase"),
        (lambda: Step(initial_increment=2.0), "increments must satisfy"),
        (lambda: Boundary("s", axes=(3,)), "axes"),
        (lambda: OutputRequest("element", "e", ("PEEQ",)), "PEEQ"),
    ],
)
def test_inconsistent_parts_are_named_errors(make, message):
    with pytest.raises(ModelError, match=message):
        make()


@pytest.mark.parametrize(
    ("material", "message"),
    [
        (
            Material("m", "linear-elastic", {"E": 1.0}),
            r"'m': linear-elastic: parameter 'nu' is required",
        ),
        (Material("m", "linear-elastic", {"E": 1.0, "nu": 0.7}), r"'nu' = 0.7 is above 0.5"),
        (Material("m", "neo-hookean", {"C10": 1.0, "D1": 0.0}), "D1 = 0.0 1/MPa must be positive"),
        (
            Material("m", "linear-elastic", {"E": 1, "nu": 0, "G": 1}),
            r"unknown parameter\(s\) \['G'\]",
        ),
        (Material("m", "mooney", {}), "model 'mooney' is not one of the core's own"),
    ],
)
def test_constants_are_checked_against_their_model(material, message):
    model = two_block_model(
        materials=(material, Material.neo_hookean("cartilage", 0.28, 0.15)),
        sections=(Section("bone", "m"), Section("soft", "cartilage")),
    )
    with pytest.raises(ModelError, match=message):
        material_models(model)


def test_the_registry_knows_the_models_of_plugins(registry):
    model = two_block_model()
    assert {n: m.name for n, m in material_models(model, registry).items()} == {
        "cortical": "linear-elastic",
        "cartilage": "neo-hookean",
    }
    foam = two_block_model(
        materials=(Material("cortical", "foam", {}), Material.neo_hookean("cartilage", 0.28, 0.15))
    )
    with pytest.raises(ModelError, match="material 'cortical': unknown material model 'foam'"):
        material_models(foam, registry)


def test_vtu_export_keeps_numbers_and_wedge_orientation(tmp_path):
    model = two_block_model()
    path = write_vtu(model, tmp_path / "model.vtu", point_data={"x": model.nodes[:, 0]})
    mesh = meshio.read(path)
    assert [c.type for c in mesh.cells] == ["hexahedron20", "wedge15"]
    assert mesh.point_data["node_id"].tolist() == model.node_ids.tolist()
    assert np.concatenate(mesh.cell_data["element_id"]).tolist() == [7, 8, 9]
    wedge = mesh.cells[1].data
    # first VTK corner triangle turned away from the second (VTK's wedge convention)
    p = mesh.points[wedge[0]]
    assert np.cross(p[1] - p[0], p[2] - p[0]) @ (p[3] - p[0]) < 0
    np.testing.assert_allclose(mesh.point_data["x"], model.nodes[:, 0])


def test_a_layer_pressed_between_bones_is_as_stiff_as_its_constrained_modulus():
    """Springs standing for cartilage take its constrained modulus, M = K + 4 mu / 3: from
    Table 1's neo-Hookean constants K = 2 / D1 = 13.33 and mu = 2 C10 = 0.56 MPa, and
    E (1 - nu) / ((1 + nu) (1 - 2 nu)) from Eq. 1's E = 1.64 MPa, nu = 0.2."""
    from vsurgery.model.materials import MaterialLibrary, layer_modulus

    assert layer_modulus(MaterialLibrary.study()["cartilage"]) == pytest.approx(
        2 / 0.15 + 4 / 3 * 0.56, rel=1e-12
    )
    assert layer_modulus(MaterialLibrary.study("eq-1")["cartilage"]) == pytest.approx(
        1.64 * 0.8 / (1.2 * 0.6), rel=1e-12
    )
    assert layer_modulus(Material("disc", "linear-elastic", {"E": 10.0, "nu": 0.0})) == 10.0
    with pytest.raises(ModelError, match="springs standing for it need its small-strain"):
        layer_modulus(Material("disc", "foam", {}))
