"""A surgical plan: an anatomy and the ordered steps to perform on it, from Python or TOML.

::

    plan = SurgicalPlan.from_toml("docs/plans/fca-dorsal.toml")
    construct = plan.run(Registry())            # every step, then the checks
    print(construct.checks.format())

A plan file names the anatomy (any SOURCE an importer reads, ``wrist`` for the shipped
one; a path is relative to the plan's folder), the cartilage, the ligament set and the
check limits, then one ``[[steps]]`` table per step: ``step`` is the step's name, every
other key one of its parameters::

    anatomy = "wrist"
    [cartilage]
    mode = "fixed"
    [[steps]]
    step = "excise"
    bone = "scaphoid"

Everything is checked before any work starts (`SurgicalPlan.check`): the file's keys
against `plan_schema`, each step's name and parameters against its declaration and its own
check, the ligament set, and that the anatomy's source is there. An error names the file,
the line and the key, and the step's number and name.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from vsurgery.errors import InputError, UnknownNameError, VSurgeryError
from vsurgery.plugins.types import LigamentSet, Parameter
from vsurgery.schema import InputFile, read_toml
from vsurgery.surgery.checks.construct import CheckSettings, check_construct
from vsurgery.surgery.state.cartilage import RENAMED_KEYS, CartilageSpec, renamed
from vsurgery.surgery.state.construct import DEFAULT_CARTILAGE, Construct

if TYPE_CHECKING:
    from vsurgery.plugins.registry import Registry
    from vsurgery.plugins.types import SurgicalStep

#: The ligament set a plan uses unless it names one: the set registered for the anatomy's
#: region (its ``region`` metadata; `LigamentSet.region`), none if there is none.
AUTO = "auto"
#: The word that switches the cartilage or the ligaments off.
NONE = "none"

log = logging.getLogger(__name__)


def plan_schema() -> Parameter:
    """Return the keys of a plan file, declared (each step's own parameters are the step
    plugin's, checked by `SurgicalPlan.check`)."""
    spec = CartilageSpec()
    cartilage = tuple(_like(f.name, getattr(spec, f.name)) for f in fields(CartilageSpec))
    return Parameter(
        name="plan",
        type=dict,
        fields=(
            Parameter(name="name", type=str, description="the plan's title"),
            Parameter(
                name="anatomy",
                type=str,
                required=True,
                description="say which anatomy (a name an installed importer knows, or a folder "
                "or label map relative to the plan's folder)",
            ),
            Parameter(
                name="ligaments",
                type=str,
                description='a ligament set, "auto" (the anatomy\'s region\'s) or "none"',
            ),
            Parameter(
                name="cartilage",
                type=dict,
                fields=cartilage,
                description='the cartilage layers (or cartilage = "none")',
            ),
            Parameter(name="checks", type=dict, fields=CheckSettings.parameters()),
            Parameter(
                name="steps",
                type=list,
                each=Parameter(name="step", type=dict, description="a [[steps]] table"),
            ),
        ),
    )


def _like(name: str, default: Any) -> Parameter:
    """Return the declaration of a [cartilage] key whose default is `default`: text, a
    list of text (the joint kinds), or a thickness in mm (the spec checks the values)."""
    if isinstance(default, str):
        return Parameter(name=name, type=str)
    if isinstance(default, tuple) or default is None:  # None: the region's kinds
        return Parameter(name=name, type=list, each=Parameter(name=name, type=str))
    return Parameter(name=name, unit="mm")


@dataclass(frozen=True)
class PlanStep:
    """One step of a plan: the step's registered name and its parameters."""

    step: str
    parameters: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class SurgicalPlan:
    """An anatomy (an `Anatomy`, or a SOURCE for `load_anatomy`) and the steps to perform.

    cartilage : the cartilage layers built before the first step (None: none).
    ligaments : the name of the `LigamentSet` attached before the first step; "auto": the
        one registered for the anatomy's region, if any; None: none.
    checks : the limits of the checks run after the last step.
    source : the plan file it was read from (for the lines of its errors), if any.
    """

    anatomy: Any
    steps: tuple[PlanStep, ...]
    cartilage: CartilageSpec | None = DEFAULT_CARTILAGE
    ligaments: str | None = AUTO
    checks: CheckSettings = field(default_factory=CheckSettings)
    name: str = ""
    source: InputFile | None = field(default=None, compare=False, repr=False)

    @classmethod
    def from_toml(cls, path: str | Path) -> SurgicalPlan:
        """Return the plan in the TOML file `path`; a relative anatomy path in it is
        relative to the file's folder."""
        plan = read_toml(path, "plan")
        return cls._from(plan, Path(path).parent)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], where: str = "plan") -> SurgicalPlan:
        """Return the plan described by `data` (a plan file's tables); `where` names it in
        messages, and a relative anatomy path is relative to the working folder."""
        return cls._from(InputFile(where, None, "", dict(data), "toml"), Path())

    @classmethod
    def _from(cls, file: InputFile, folder: Path) -> SurgicalPlan:
        data = file.data
        no_cartilage = data.get("cartilage") == NONE
        if isinstance(data.get("cartilage"), dict):
            try:
                data = {**data, "cartilage": _renamed_cartilage(file, data["cartilage"])}
            except InputError as exc:
                raise file.located(exc, ("cartilage",)) from None
        file.check(
            plan_schema(),
            {k: v for k, v in data.items() if not (no_cartilage and k == "cartilage")},
        )
        steps = []
        for index, table in enumerate(data.get("steps", [])):
            if "step" not in table:
                raise file.error(
                    f'step {index + 1} does not say which step (step = "...")', ("steps", index)
                )
            if not isinstance(table["step"], str):
                raise file.error(
                    f"step {index + 1}: step = {table['step']!r} is not a step's name",
                    ("steps", index, "step"),
                )
            steps.append(PlanStep(table["step"], {k: v for k, v in table.items() if k != "step"}))
        ligaments = data.get("ligaments", AUTO)
        try:
            cartilage = (
                None if no_cartilage else CartilageSpec.from_dict(data.get("cartilage", {}))
            )
        except InputError as exc:
            raise file.located(exc, ("cartilage",)) from None
        try:
            checks = CheckSettings.from_dict(data.get("checks", {}))
        except InputError as exc:
            raise file.located(exc, ("checks",)) from None
        return cls(
            anatomy=source_beside(data["anatomy"], folder),
            steps=tuple(steps),
            cartilage=cartilage,
            ligaments=None if ligaments == NONE else ligaments,
            checks=checks,
            name=data.get("name", ""),
            source=file,
        )

    def check(self, registry: Registry) -> None:
        """Raise a `VSurgeryError` naming the step (and, for a plan file, the file, line
        and key) unless the anatomy's source is there, the ligament set is known, and every
        step is known and its parameters pass its declaration and its own check: everything
        a run needs before its work starts."""
        if isinstance(self.anatomy, str):
            from vsurgery.anatomy.load import find_importer, looks_like_path

            try:
                find_importer(self.anatomy, registry)
            except InputError as exc:
                relative = self.source is not None and self.source.path is not None
                relative &= looks_like_path(self.anatomy) and not Path(self.anatomy).is_absolute()
                hint = "; a path in a plan is relative to the plan's folder" if relative else ""
                raise InputError(
                    f"{self._at(('anatomy',))}anatomy: {exc}{hint}", ("anatomy",)
                ) from None
        if self.ligaments not in (None, AUTO):
            try:
                registry.ligament_set(self.ligaments)
            except UnknownNameError as exc:
                raise UnknownNameError(f"{self._at(('ligaments',))}{exc}") from None
        for index, planned in enumerate(self.steps):
            where = ("steps", index)
            named = f"step {index + 1} ({planned.step})"
            try:
                descriptor = registry.step(planned.step)
            except UnknownNameError as exc:
                raise UnknownNameError(f"{self._at((*where, 'step'))}{named}: {exc}") from None
            try:
                values = descriptor.resolve(planned.parameters)
                descriptor.check(**values, **self._extra(descriptor, registry))
            except InputError as exc:
                message = str(exc).removeprefix(f"{planned.step}: ")
                key = (*where, *exc.key)
                raise InputError(f"{self._at(key)}{named}: {message}", key) from None
            except VSurgeryError as exc:
                raise type(exc)(f"{self._at(where)}{named}: {exc}") from None

    def run(self, registry: Registry, check: bool = True) -> Construct:
        """Perform every step on the anatomy and return the construct; with `check`, run
        the checks and raise `CheckFailed` on a hard failure (the construct with its table
        is on the error, as `error.construct`). `registry` provides the anatomy's importer,
        the ligament set and the steps. Everything is checked first (`check`)."""
        self.check(registry)
        construct = self.start(registry)
        for index, planned in enumerate(self.steps, start=1):
            descriptor = registry.step(planned.step)
            values = descriptor.resolve(planned.parameters)
            try:
                construct = descriptor.apply(
                    construct, **values, **self._extra(descriptor, registry)
                )
            except VSurgeryError as exc:
                raise type(exc)(f"step {index} ({planned.step}): {exc}") from exc
        if not check:
            return construct
        table = check_construct(construct, self.checks)
        construct = replace(construct, checks=table)
        if table.failures:
            from vsurgery.surgery.checks.construct import CheckFailed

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
        if self.ligaments == AUTO:
            chosen = registry.for_region(LigamentSet, anatomy.metadata.get("region"))
        else:
            chosen = None if self.ligaments is None else registry.ligament_set(self.ligaments)
        ligaments = chosen.ligaments(anatomy) if chosen is not None else ()
        return Construct.from_anatomy(anatomy, self.cartilage, ligaments)

    def _at(self, key: tuple[str | int, ...]) -> str:
        """Return ``plan fca.toml, line 14: `` for `key` of the plan file, or nothing for a
        plan made in Python."""
        return f"{self.source.where(key)}: " if self.source is not None else ""

    @staticmethod
    def _extra(descriptor: SurgicalStep, registry: Registry) -> dict[str, Any]:
        return {"registry": registry} if descriptor.uses_registry else {}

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


def _renamed_cartilage(file: InputFile, table: dict[str, Any]) -> dict[str, Any]:
    """Return the plan's ``[cartilage]`` table with its old keys under their new names
    (`RENAMED_KEYS`), warning of each where the plan gives it."""
    for old, new in RENAMED_KEYS.items():
        if old in table:
            log.warning(
                "%s: cartilage.%s is an old name, read as cartilage.%s (the same thickness, "
                "mm); write %s instead",
                file.where(("cartilage", old)),
                old,
                new,
                new,
            )
    return renamed(table)


def source_beside(source: str, folder: Path) -> str:
    """Return an anatomy's `source` as a plan in `folder` means it: a path relative to the
    plan's folder, unless it is absolute or a shipped name (a word with no folder, suffix
    or file of that name beside the plan, such as ``wrist``)."""
    path = Path(source)
    beside = folder / path
    if path.is_absolute() or not (beside.exists() or len(path.parts) > 1 or path.suffix):
        return source
    return str(beside)
