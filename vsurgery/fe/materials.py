"""Constitutive models of solids, registered as the built-in `vsurgery_materials` plugin,
and the check of a model's materials against the registered models (`material_models`).

Constants are in MPa (moduli) and 1/MPa (the neo-Hookean compressibility D1); Poisson's
ratio is dimensionless.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING

from vsurgery import hookimpl
from vsurgery.errors import InputError, ModelError, VSurgeryError
from vsurgery.plugins.types import MaterialModel, Parameter

if TYPE_CHECKING:
    from vsurgery.fe.model import FEModel
    from vsurgery.plugins.registry import Registry

LINEAR_ELASTIC = "linear-elastic"
NEO_HOOKEAN = "neo-hookean"


def check_linear_elastic(E: float, nu: float) -> None:
    """Raise `InputError` unless E > 0 MPa and -1 < nu < 0.5 (a stable isotropic solid)."""
    if not E > 0:
        raise InputError(f"{LINEAR_ELASTIC}: Young's modulus E = {E} MPa must be positive")
    if not -1.0 < nu < 0.5:
        raise InputError(f"{LINEAR_ELASTIC}: Poisson's ratio nu = {nu} must be in (-1, 0.5)")


def check_neo_hookean(C10: float, D1: float) -> None:
    """Raise `InputError` unless C10 > 0 MPa and D1 > 0 1/MPa (compressible neo-Hookean)."""
    if not C10 > 0:
        raise InputError(f"{NEO_HOOKEAN}: C10 = {C10} MPa must be positive")
    if not D1 > 0:
        raise InputError(
            f"{NEO_HOOKEAN}: D1 = {D1} 1/MPa must be positive (D1 = 0 is incompressible, "
            "which the compressible formulation cannot represent)"
        )


def neo_hookean_from_elastic(E: float, nu: float) -> tuple[float, float]:
    """Return (C10 in MPa, D1 in 1/MPa) of the neo-Hookean solid whose small-strain limit has
    Young's modulus `E` (MPa) and Poisson's ratio `nu`: C10 = mu / 2 = E / (4 (1 + nu)) and
    D1 = 2 / K = 6 (1 - 2 nu) / E."""
    check_linear_elastic(E, nu)
    return E / (4.0 * (1.0 + nu)), 6.0 * (1.0 - 2.0 * nu) / E


def elastic_from_neo_hookean(C10: float, D1: float) -> tuple[float, float]:
    """Return (E in MPa, nu) of the small-strain limit of a neo-Hookean solid: shear modulus
    mu = 2 C10, bulk modulus K = 2 / D1."""
    check_neo_hookean(C10, D1)
    mu, K = 2.0 * C10, 2.0 / D1
    return 9.0 * K * mu / (3.0 * K + mu), (3.0 * K - 2.0 * mu) / (2.0 * (3.0 * K + mu))


def constrained_modulus(E: float, nu: float) -> float:
    """Return the constrained (oedometric) modulus, MPa, of an isotropic solid of Young's
    modulus `E` (MPa) and Poisson's ratio `nu`: the stress per unit strain of a layer
    compressed with its sides held, M = E (1 - nu) / ((1 + nu) (1 - 2 nu)) = K + 4 mu / 3."""
    check_linear_elastic(E, nu)
    return E * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu))


#: Isotropic Hooke's law (E in MPa, nu), the deck's ``*ELASTIC``.
LINEAR_ELASTIC_MODEL = MaterialModel(
    name=LINEAR_ELASTIC,
    description="isotropic Hooke's law, small strain",
    parameters=(
        Parameter(name="E", required=True, unit="MPa", minimum=0.0, description="Young's modulus"),
        Parameter(
            name="nu",
            required=True,
            unit="-",
            minimum=-1.0,
            maximum=0.5,
            description="Poisson's ratio",
        ),
    ),
    check=check_linear_elastic,
    deck_keyword="*ELASTIC",
)

#: Compressible neo-Hookean (C10 in MPa, D1 in 1/MPa), the deck's ``*HYPERELASTIC, NEO HOOKE``.
NEO_HOOKEAN_MODEL = MaterialModel(
    name=NEO_HOOKEAN,
    description="compressible neo-Hookean, W = C10 (I1bar - 3) + (J - 1)^2 / D1",
    parameters=(
        Parameter(
            name="C10",
            required=True,
            unit="MPa",
            minimum=0.0,
            description="half the initial shear modulus",
        ),
        Parameter(
            name="D1",
            required=True,
            unit="1/MPa",
            minimum=0.0,
            description="twice the inverse of the initial bulk modulus",
        ),
    ),
    check=check_neo_hookean,
    deck_keyword="*HYPERELASTIC, NEO HOOKE",
)

#: The core's own models: what a model built without a registry may name (a deck read by
#: `vsurgery.fe.deck.read_deck`, a model built in Python), and what the embedded solver
#: evaluates.
BUILT_IN_MODELS: tuple[MaterialModel, ...] = (LINEAR_ELASTIC_MODEL, NEO_HOOKEAN_MODEL)


@hookimpl
def vsurgery_materials() -> Iterator[MaterialModel]:
    """Yield the isotropic linear-elastic and compressible neo-Hookean models."""
    yield from BUILT_IN_MODELS


def material_models(model: FEModel, registry: Registry | None = None) -> dict[str, MaterialModel]:
    """Return the constitutive model of each of `model`'s materials, by material name, after
    checking the material's constants against it: every constant the model declares and no
    other, each within its bounds, and admissible together (`MaterialModel.check`).

    registry : where the models are looked up, so that a plugin's material reaches the
        solvers; None looks among the core's own (`BUILT_IN_MODELS`) only.

    This is where constants meet their model, and not `vsurgery.fe.model.Material`: a model
    is built in many places without a registry (the deck reader, tests), while the solvers
    and the model builder, which must know every model they evaluate, have one. Raises
    `ModelError` naming the material.
    """
    own = {m.name: m for m in BUILT_IN_MODELS}
    found: dict[str, MaterialModel] = {}
    for material in model.materials:
        where = f"material {material.name!r}"
        try:
            if registry is not None:
                descriptor = registry.material_model(material.model)
            elif material.model in own:
                descriptor = own[material.model]
            else:
                raise ModelError(
                    f"model {material.model!r} is not one of the core's own ({', '.join(own)}); "
                    "look it up in the registry that has its plugin"
                )
            values = descriptor.resolve(material.constants)
            descriptor.check(**values)
        except VSurgeryError as exc:
            raise ModelError(f"{where}: {exc}") from None
        found[material.name] = descriptor
    return found
