"""The Solution every solver returns, and its solution.vtu / solution.json writers."""

import json
import pickle

import meshio
import numpy as np
import pytest
from test_fe_model import two_block_model

from vsurgery.errors import ModelError
from vsurgery.solvers.solution import (
    ContactResult,
    Increment,
    Solution,
    boundary_reactions,
    held_part,
    principal,
    von_mises,
    write_solution_json,
    write_solution_vtu,
)


def test_von_mises_and_principal_stresses():
    uniaxial = np.array([10.0, 0, 0, 0, 0, 0])
    shear = np.array([0.0, 0, 0, 0, 0, 4.0])  # tau_zx
    assert von_mises(uniaxial) == pytest.approx(10.0)
    assert von_mises(shear) == pytest.approx(4.0 * np.sqrt(3))
    np.testing.assert_allclose(principal(shear), [4.0, 0.0, -4.0], atol=1e-12)
    hydrostatic = np.array([-3.0, -3.0, -3.0, 0, 0, 0])
    assert von_mises(hydrostatic) == pytest.approx(0.0)


def a_solution(model):
    n = model.n_nodes
    displacement = model.nodes * 1e-3  # uniform stretch
    stress = tuple(np.full((len(b), 4, 6), [5.0, 0, 0, 0, 0, 0]) for b in model.blocks)
    reaction_forces = held_part(model, np.full((n, 3), -0.25))
    return Solution(
        solver="test",
        version="1",
        displacement=displacement,
        stress=stress,
        nodal_stress=np.tile([5.0, 0, 0, 0, 0, 0], (n, 1)),
        reaction_forces=reaction_forces,
        reactions=boundary_reactions(model, reaction_forces),
        spring_forces={"lig": [3.0]},
        contact={"c": ContactResult(force=np.array([3.0, 0, 4.0]), normal_force=4.0, area=2.0)},
        increments=(Increment("step-1", 1.0, 1.0, 3),),
        log=("linear solver: test",),
    )


def test_reactions_sum_over_the_boundary_set():
    model = two_block_model()
    solution = a_solution(model)
    fixed = len(model.node_set("fixed"))
    np.testing.assert_allclose(solution.reactions["fixed"], [-0.25 * fixed] * 3)
    assert solution.contact["c"].shear_force == pytest.approx(3.0)
    with pytest.raises(ValueError, match="read-only"):
        solution.displacement[0, 0] = 1.0


def test_writers_keep_deck_numbers(tmp_path):
    model = two_block_model()
    solution = a_solution(model)
    mesh = meshio.read(write_solution_vtu(model, solution, tmp_path / "solution.vtu"))
    assert mesh.point_data["node_id"].tolist() == model.node_ids.tolist()
    assert np.concatenate(mesh.cell_data["element_id"]).tolist() == [7, 8, 9]
    np.testing.assert_allclose(mesh.point_data["von_mises"], 5.0)
    np.testing.assert_allclose(mesh.point_data["displacement"], model.nodes * 1e-3)

    record = json.loads(write_solution_json(model, solution, tmp_path / "s.json").read_text())
    fixed_ids = model.node_ids[model.node_set("fixed")]
    assert sorted(record["node_print"]["fixed"]["U"]) == sorted(str(i) for i in fixed_ids)
    assert record["node_print"]["fixed"]["RF"][str(fixed_ids[0])] == [-0.25] * 3
    assert record["contact"]["c"]["shear_force"] == pytest.approx(3.0)
    assert record["increments"][0]["iterations"] == 3
    assert record["solver"] == "test"


def test_a_solution_of_another_model_is_refused(tmp_path):
    model = two_block_model()
    solution = a_solution(model)
    smaller = two_block_model(
        blocks=model.blocks[:1], sections=model.sections[:1], element_sets=(), surfaces=()
    )
    with pytest.raises(ModelError, match="stress blocks"):
        write_solution_vtu(smaller, solution, tmp_path / "x.vtu")


def test_a_solution_pickles_whole_and_read_only():
    # a study's workers send solutions between processes, scripts keep them on disk
    solution = a_solution(two_block_model())
    back = pickle.loads(pickle.dumps(solution))
    np.testing.assert_array_equal(back.displacement, solution.displacement)
    np.testing.assert_array_equal(back.stress[1], solution.stress[1])
    assert back.contact["c"].normal_force == 4.0
    assert back.spring_forces["lig"].tolist() == [3.0]
    assert [i.iterations for i in back.increments] == [3] and back.log == solution.log
    with pytest.raises(TypeError):
        back.contact["d"] = back.contact["c"]  # still read-only
    with pytest.raises(ValueError, match="read-only"):
        back.displacement[0, 0] = 1.0
