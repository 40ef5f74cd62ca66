"""The material library: what each tissue and implant part of an FE model is made of.

The defaults are the reference study's Tables 1 and 2 (Faudot et al., arXiv 2201.11475):

| tissue | model | constants |
|---|---|---|
| cortical bone | linear elastic | E = 18 000 MPa, nu = 0.2 |
| cancellous bone | linear elastic | E = 300 MPa, nu = 0.25 |
| cartilage | neo-Hookean | C10 = 0.28 MPa, D1 = 0.15 1/MPa (Table 1) |
| plate, titanium grade 4 | linear elastic | E = 105 000 MPa, nu = 0.33 |
| screws, Ti-6Al-4V | linear elastic | E = 110 000 MPa, nu = 0.33 |

The study's Eq. 1 derives the cartilage's constants from E = 1.64 MPa and nu = 0.2 as
C10 = E / (4 (1 + nu)) = 0.342 MPa and D1 = 6 (1 - 2 nu) / E = 2.195 1/MPa, not Table 1's
0.28 and 0.15, which correspond to E = 1.66 MPa with nu = 0.48 (nearly incompressible, as
cartilage is usually modelled). Table 1's are what the study's solver used, so they are the
default (``cartilage = "table-1"``); ``cartilage = "eq-1"`` takes Eq. 1's, for a
sensitivity. Any tissue can be given other constants (`MaterialLibrary.overridden`), by
name of a registered material model (``linear-elastic``, ``neo-hookean`` or a plugin's).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from vsurgery.errors import InputError, ModelError
from vsurgery.fe.materials import (
    LINEAR_ELASTIC,
    NEO_HOOKEAN,
    constrained_modulus,
    elastic_from_neo_hookean,
    neo_hookean_from_elastic,
)
from vsurgery.fe.model import Material

#: The tissues and implant parts an FE model assigns materials to.
TISSUES = ("cortical", "cancellous", "cartilage", "plate", "screw")

#: Cartilage as the study's Eq. 1 gives it: E = 1.64 MPa, nu = 0.2.
CARTILAGE_EQ1 = dict(zip(("C10", "D1"), neo_hookean_from_elastic(1.64, 0.2), strict=True))
CARTILAGE_TABLE1 = {"C10": 0.28, "D1": 0.15}

_STUDY: dict[str, tuple[str, dict[str, float]]] = {
    "cortical": (LINEAR_ELASTIC, {"E": 18000.0, "nu": 0.2}),
    "cancellous": (LINEAR_ELASTIC, {"E": 300.0, "nu": 0.25}),
    "cartilage": (NEO_HOOKEAN, CARTILAGE_TABLE1),
    "plate": (LINEAR_ELASTIC, {"E": 105000.0, "nu": 0.33}),
    "screw": (LINEAR_ELASTIC, {"E": 110000.0, "nu": 0.33}),
}
_NAMES = {
    "cortical": "cortical-bone",
    "cancellous": "cancellous-bone",
    "cartilage": "cartilage",
    "plate": "titanium-grade-4",
    "screw": "ti-6al-4v",
}


@dataclass(frozen=True)
class MaterialLibrary:
    """A material for each tissue of `TISSUES` (`vsurgery.fe.model.Material`)."""

    materials: Mapping[str, Material] = field(default_factory=dict)

    def __post_init__(self) -> None:
        missing = [t for t in TISSUES if t not in self.materials]
        if missing:
            raise InputError(f"materials: no material for {', '.join(missing)}")
        object.__setattr__(self, "materials", MappingProxyType(dict(self.materials)))

    @classmethod
    def study(cls, cartilage: str = "table-1") -> MaterialLibrary:
        """Return the reference study's materials; `cartilage` is ``table-1`` (default) or
        ``eq-1`` (see the module)."""
        choices = {"table-1": CARTILAGE_TABLE1, "eq-1": CARTILAGE_EQ1}
        if cartilage not in choices:
            raise InputError(
                f"materials: cartilage {cartilage!r}; expected one of {sorted(choices)}"
            )
        table = dict(_STUDY) | {"cartilage": (NEO_HOOKEAN, choices[cartilage])}
        return cls(
            {t: Material(_NAMES[t], model, constants) for t, (model, constants) in table.items()}
        )

    def overridden(self, overrides: Mapping[str, Mapping[str, Any]]) -> MaterialLibrary:
        """Return the library with `overrides` applied: tissue -> ``{"model": name,
        **constants}`` (a missing model keeps the tissue's; constants given replace those of
        the same name, the others stay when the model stays)."""
        materials = dict(self.materials)
        for tissue, table in overrides.items():
            if tissue not in TISSUES:
                raise InputError(
                    f"materials: unknown tissue {tissue!r}; tissues: {', '.join(TISSUES)}"
                )
            if not isinstance(table, Mapping):
                raise InputError(f"materials.{tissue}: expected a table of constants")
            old = materials[tissue]
            model = str(table.get("model", old.model))
            given = {k: v for k, v in table.items() if k != "model"}
            for key, value in given.items():
                if isinstance(value, bool) or not isinstance(value, int | float):
                    raise InputError(f"materials.{tissue}.{key} = {value!r}: expected a number")
            constants = (dict(old.constants) if model == old.model else {}) | given
            materials[tissue] = Material(old.name, model, constants)
        return MaterialLibrary(materials)

    def scaled(self, tissue: str, constant: str, factor: float) -> MaterialLibrary:
        """Return the library with one constant of one tissue multiplied by `factor` (a
        sensitivity: cancellous E x 0.9)."""
        material = self[tissue]
        if constant not in material.constants:
            raise InputError(
                f"materials.{tissue}: no constant {constant!r}; it has "
                f"{', '.join(material.constants)}"
            )
        value = material.constants[constant] * factor
        return self.overridden({tissue: {constant: value}})

    def __getitem__(self, tissue: str) -> Material:
        return self.materials[tissue]

    def to_dict(self) -> dict[str, Any]:
        """Return the library as plain data (for model.json)."""
        return {
            tissue: {"name": m.name, "model": m.model, **dict(m.constants)}
            for tissue, m in self.materials.items()
        }


def layer_modulus(material: Material) -> float:
    """Return the modulus, MPa, of the springs that stand for a layer of `material` filling
    a joint space (the wrist's TFCC, the cartilage of a joint modelled by springs, that of
    an excised bone's joints): each spring of area A across a gap t is M A / t, with M the
    material's constrained modulus at small strain. A thin layer pressed between two bones
    cannot spread sideways, so it is as stiff as its bulk allows, not as its Young's
    modulus says: 14.1 MPa for the study's Table 1 cartilage (nearly incompressible,
    nu = 0.48), 8.5 times its E of 1.66 MPa; 1.82 MPa for Eq. 1's (nu = 0.2). The meshed
    layers of the joints in contact are held so too."""
    constants = dict(material.constants)
    if material.model == NEO_HOOKEAN:
        E, nu = elastic_from_neo_hookean(constants["C10"], constants["D1"])
    elif material.model == LINEAR_ELASTIC:
        E, nu = constants["E"], constants["nu"]
    else:
        raise ModelError(
            f"material {material.name!r}: springs standing for it need its small-strain "
            f"modulus, which vsurgery knows for {LINEAR_ELASTIC} and {NEO_HOOKEAN}, not "
            f"{material.model}"
        )
    return constrained_modulus(E, nu)
