"""A third party's material plugin: the compressible two-term Mooney-Rivlin solid.

The module a material distribution registers through the entry-point group ``vsurgery``
(see docs/plugin-guide.md). It declares the model's constants with their units, checks that
they are admissible, and names the CalculiX keyword that evaluates it, so that a model
whose material names ``mooney-rivlin`` is solved by ``--solver calculix`` and refused, by
name, by the embedded solver (which implements linear-elastic and neo-Hookean only).

    W = C10 (I1bar - 3) + C01 (I2bar - 3) + (J - 1)^2 / D1

Small-strain limit: shear modulus mu = 2 (C10 + C01), bulk modulus K = 2 / D1.
"""

from vsurgery import hookimpl
from vsurgery.errors import InputError
from vsurgery.plugins.types import MaterialModel, Parameter


def check(C10: float, C01: float, D1: float) -> None:
    """Raise `InputError` unless the initial shear and bulk moduli are positive."""
    if not C10 + C01 > 0:
        raise InputError(f"mooney-rivlin: C10 + C01 = {C10 + C01} MPa must be positive")
    if not D1 > 0:
        raise InputError(f"mooney-rivlin: D1 = {D1} 1/MPa must be positive")


@hookimpl
def vsurgery_materials():
    """Yield the Mooney-Rivlin model."""
    yield MaterialModel(
        name="mooney-rivlin",
        description="compressible two-term Mooney-Rivlin",
        parameters=(
            Parameter(name="C10", required=True, unit="MPa", description="first constant"),
            Parameter(name="C01", required=True, unit="MPa", description="second constant"),
            Parameter(name="D1", required=True, unit="1/MPa", minimum=0.0, description="2 / K"),
        ),
        check=check,
        deck_keyword="*HYPERELASTIC, MOONEY-RIVLIN",  # data line: C10, C01, D1
    )
