"""A surgical plan: an anatomy and the ordered steps to perform on it, from Python or TOML.

::

    plan = SurgicalPlan.from_toml("docs/plans/fca-dorsal.toml")
    construct = plan.run(Registry())            # every step, then the checks
    print(construct.checks.format())

A plan file names the anatomy (any SOURCE an importer reads, ``wrist`` for the shipped
one), the cartilage, the ligament set and the check limits, then one ``[[steps]]`` table
per step: ``step`` is the step's name, every other key one of its parameters::

    anatomy = "wrist"
    [cartilage]
    mode = "fixed"
    [[steps]]
    step = "excise"
    bone = "scaphoid"

Every step name and parameter is checked before the first step runs; an error in a step
names the step's number and name.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from vsurgery.errors import InputError, VSurgeryError
from vsurgery.surgery.cartilage import CartilageSpec
from vsurgery.surgery.checks import CheckSettings, check_construct
from vsurgery.surgery.construct import DEFAULT_CARTILAGE, Construct

if TYPE_CHECKING:
    from vsurgery.plugins.registry import Registry

#: The ligament set a plan uses unless it says otherwise (``ligaments = "none"``: none).
DEFAULT_LIGAMENTS = "wrist-carpal"


@dataclass(frozen=True)
class PlanStep:
    """One step of a plan: the step's registered name and its parameters."""

    step: str
    parameters: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class SurgicalPlan:
    """An anatomy (an `Anatomy`, or a SOURCE for `load_anatomy`) and the steps to perform.

    cartilage : the cartilage layers built before the first step (None: none).
    ligaments : the name of the `LigamentSet` attached before the first step (None: none).
    checks : the limits of the checks run after the last step.
    """

    anatomy: Any
    steps: tuple[PlanStep, ...]
    cartilage: CartilageSpec | None = DEFAULT_CARTILAGE
    ligaments: str | None = DEFAULT_LIGAMENTS
    checks: CheckSettings = field(default_factory=CheckSettings)
    name: str = ""

    @classmethod
    def from_toml(cls, path: str | Path) -> SurgicalPlan:
        """Return the plan in the TOML file `path`."""
        path = Path(path)
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except OSError as exc:
            raise InputError(f"plan {path}: cannot read it ({exc.strerror})") from exc
        except tomllib.TOMLDecodeError as exc:
            raise InputError(f"plan {path}: not valid TOML: {exc}") from exc
        return cls.from_dict(data, where=str(path))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], where: str = "plan") -> SurgicalPlan:
        """Return the plan described by `data` (a plan file's tables)."""
        known = {"name", "anatomy", "cartilage", "ligaments", "checks", "steps"}
        unknown = sorted(set(data) - known)
        if unknown:
            raise InputError(f"{where}: unknown key(s) {unknown}; known: {sorted(known)}")
        if "anatomy" not in data:
            raise InputError(f'{where}: say which anatomy (anatomy = "wrist")')
        steps = data.get("steps", [])
        if not isinstance(steps, Sequence) or not all(isinstance(s, Mapping) for s in steps):
            raise InputError(f"{where}: steps must be [[steps]] tables")
        parsed = []
        for i, table in enumerate(steps, start=1):
            if "step" not in table:
                raise InputError(f'{where}: step {i} does not say which step (step = "...")')
            parsed.append(
                PlanStep(str(table["step"]), {k: v for k, v in table.items() if k != "step"})
            )
        cartilage = data.get("cartilage", {})
        ligaments = data.get("ligaments", DEFAULT_LIGAMENTS)
        try:
            return cls(
                anatomy=data["anatomy"],
                steps=tuple(parsed),
                cartilage=None if cartilage == "none" else CartilageSpec.from_dict(cartilage),
                ligaments=None if ligaments == "none" else str(ligaments),
                checks=CheckSettings.from_dict(data.get("checks", {})),
                name=str(data.get("name", "")),
            )
        except InputError as exc:
            raise InputError(f"{where}: {exc}") from exc

    def run(self, registry: Registry, check: bool = True) -> Construct:
        """Perform every step on the anatomy and return the construct; with `check`, run
        the checks and raise `CheckFailed` on a hard failure (the construct with its table
        is on the error, as `error.construct`). `registry` provides the anatomy's importer,
        the ligament set and the steps."""
        steps = [(registry.step(s.step), s) for s in self._checked(registry)]
        construct = self.start(registry)
        for index, (descriptor, planned) in enumerate(steps, start=1):
            values = descriptor.resolve(planned.parameters)
            extra = {"registry": registry} if descriptor.uses_registry else {}
            try:
                construct = descriptor.apply(construct, **values, **extra)
            except VSurgeryError as exc:
                raise type(exc)(f"step {index} ({planned.step}): {exc}") from exc
        if not check:
            return construct
        table = check_construct(construct, self.checks)
        construct = replace(construct, checks=table)
        if table.failures:
            from vsurgery.surgery.checks import CheckFailed

            error = CheckFailed(table)
            error.construct = construct
            raise error
        return construct

    def start(self, registry: Registry) -> Construct:
        """Return the pre-operative construct: the anatomy with cartilage and ligaments."""
        from vsurgery.anatomy import Anatomy, load_anatomy

        anatomy = self.anatomy
        if not isinstance(anatomy, Anatomy):
            anatomy = load_anatomy(str(anatomy), registry)
        ligaments = ()
        if self.ligaments is not None:
            ligaments = registry.ligament_set(self.ligaments).ligaments(anatomy)
        return Construct.from_anatomy(anatomy, self.cartilage, ligaments)

    def _checked(self, registry: Registry) -> tuple[PlanStep, ...]:
        """Return the steps after checking every name and parameter, naming the step."""
        for index, planned in enumerate(self.steps, start=1):
            try:
                registry.step(planned.step).resolve(planned.parameters)
            except VSurgeryError as exc:
                raise type(exc)(f"step {index} ({planned.step}): {exc}") from exc
        return self.steps

    def to_dict(self) -> dict[str, Any]:
        """Return the plan as plain data (what a plan file holds)."""
        anatomy = (
            self.anatomy
            if isinstance(self.anatomy, str)
            else self.anatomy.metadata.get("source", "given in Python")
        )
        return {
            "name": self.name,
            "anatomy": str(anatomy),
            "cartilage": None if self.cartilage is None else self.cartilage.__dict__,
            "ligaments": self.ligaments,
            "checks": self.checks.__dict__,
            "steps": [{"step": s.step, **s.parameters} for s in self.steps],
        }
