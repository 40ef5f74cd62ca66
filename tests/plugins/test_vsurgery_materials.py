"""The `vsurgery_materials` hook: built-in constitutive models and their constants."""

import pytest

from vsurgery.errors import InputError
from vsurgery.fe.materials import elastic_from_neo_hookean, neo_hookean_from_elastic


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


def test_a_third_party_material(registry_with):
    registry = registry_with("""
        from vsurgery import hookimpl
        from vsurgery.plugins.types import MaterialModel, Parameter

        @hookimpl
        def vsurgery_materials():
            yield MaterialModel(name="mooney-rivlin", description="two-term rubber",
                           parameters=(Parameter(name="C10", required=True, unit="MPa"),
                                       Parameter(name="C01", required=True, unit="MPa")))
        """)
    assert [p.unit for p in registry.material_model("mooney-rivlin").parameters] == ["MPa", "MPa"]
