"""The `vsurgery_materials` hook: built-in constitutive models and their constants."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from vsurgery.errors import InputError, ModelError, SolverError
from vsurgery.fe.deck import read_deck
from vsurgery.fe.materials import elastic_from_neo_hookean, neo_hookean_from_elastic
from vsurgery.fe.model import Material
from vsurgery.solvers.calculix import find_ccx


def test_builtin_materials(registry):
    assert registry.names(type(registry.material_model("linear-elastic"))) == [
        "linear-elastic",
        "neo-hookean",
    ]


def test_cartilage_constants_of_the_study():
    # Study note: Eq. 1 with E = 1.64 MPa, nu = 0.2 gives C10 = 0.342 MPa, D1 = 2.195 1/MPa.
    C10, D1 = neo_hookean_from_elastic(1.64, 0.2)
    assert pytest.approx(0.3417, abs=5e-4) == C10
    assert pytest.approx(2.195, abs=5e-4) == D1
    # Table 1's C10 = 0.28 MPa, D1 = 0.15 1/MPa correspond to E = 1.66 MPa, nu = 0.48.
    E, nu = elastic_from_neo_hookean(0.28, 0.15)
    assert pytest.approx(1.66, abs=5e-3) == E
    assert nu == pytest.approx(0.48, abs=5e-3)


@pytest.mark.parametrize(
    ("name", "values", "message"),
    [
        ("linear-elastic", {"E": 18000.0, "nu": 0.5}, r"nu = 0.5 must be in \(-1, 0.5\)"),
        ("linear-elastic", {"E": 0.0, "nu": 0.2}, "E = 0.0 MPa must be positive"),
        ("neo-hookean", {"C10": 0.28, "D1": 0.0}, "D1 = 0.0 1/MPa must be positive"),
    ],
)
def test_inadmissible_constants_are_refused(registry, name, values, message):
    with pytest.raises(InputError, match=message):
        registry.material_model(name).check(**values)


# The plugin guide's example material distribution (docs/plugin-guide.md).
MOONEY_RIVLIN = (Path(__file__).parents[2] / "docs" / "examples" / "mooney_rivlin.py").read_text()

# The bar of tests/data/bar-c3d8.inp (10 mm long, 10 MPa of uniaxial tension) made of a
# Mooney-Rivlin solid whose small-strain limit is E = 1e5 MPa, nu = 0.3: shear modulus
# mu = 2 (C10 + C01) = E / (2 (1 + nu)), bulk modulus K = 2 / D1 = E / (3 (1 - 2 nu)).
E, NU = 1.0e5, 0.3
MU, K = E / (2 * (1 + NU)), E / (3 * (1 - 2 * NU))
RUBBER = {"C10": 0.6 * MU / 2, "C01": 0.4 * MU / 2, "D1": 2 / K}
BAR = Path(__file__).parents[1] / "data" / "bar-c3d8.inp"


def rubber_bar(constants=RUBBER):
    model = read_deck(BAR)
    name = model.materials[0].name
    return dataclasses.replace(model, materials=(Material(name, "mooney-rivlin", constants),))


def test_a_third_party_material_is_refused_by_a_solver_that_cannot_evaluate_it(
    registry_with,
):
    registry = registry_with(MOONEY_RIVLIN)
    assert [p.unit for p in registry.material_model("mooney-rivlin").parameters] == [
        "MPa",
        "MPa",
        "1/MPa",
    ]
    embedded = registry.solver("embedded")
    with pytest.raises(
        SolverError,
        match=r"solver 'embedded' cannot evaluate material 'STEEL' \(element block 'BAR'\): "
        r"its model 'mooney-rivlin'",
    ):
        embedded.solve(rubber_bar(), registry=registry)
    # Without the registry that has the plugin, the model is not known at all.
    with pytest.raises(ModelError, match="'mooney-rivlin' is not one of the core's own"):
        embedded.solve(rubber_bar())


def test_a_third_party_materials_constants_are_checked_by_its_model(registry_with):
    registry = registry_with(MOONEY_RIVLIN)
    bad = rubber_bar({"C10": -1.0, "C01": 0.5, "D1": 0.1})
    with pytest.raises(ModelError, match=r"material 'STEEL': mooney-rivlin: C10 \+ C01 = -0.5"):
        registry.solver("calculix").solve(bad, registry=registry)
    with pytest.raises(ModelError, match="parameter 'D1' is required"):
        registry.solver("embedded").solve(rubber_bar({"C10": 1.0, "C01": 0.0}), registry=registry)


@pytest.mark.calculix
@pytest.mark.skipif(find_ccx() is None, reason="ccx is not installed")
def test_a_third_party_material_is_evaluated_by_calculix_through_its_deck_keyword(
    registry_with,
):
    registry = registry_with(MOONEY_RIVLIN)
    solution = registry.solver("calculix").solve(rubber_bar(), registry=registry)
    model = rubber_bar()
    # Small strain (1e-4): the bar stretches sigma L / E and narrows nu sigma / E (1 mm wide).
    tip = solution.displacement[model.node_set("TIP"), 0]
    np.testing.assert_allclose(tip, 10.0 * 10.0 / E, rtol=1e-3)
    # The pressure acts on the end face as it narrowed (NLGEOM): its area is 1 - 2 nu eps.
    reaction = -10.0 * (1 - 2 * NU * 10.0 / E)
    np.testing.assert_allclose(solution.reactions["LEFT"][0], reaction, rtol=1e-6)
    narrowing = solution.displacement[:, 1].min()
    assert narrowing == pytest.approx(-NU * 10.0 / E, rel=2e-3)
