"""A comparative study: which constructs, under which load cases, at which resolution.

A study file (TOML) names the anatomy, the constructs (``healthy`` or surgical plans, paths
relative to the study file), the load cases (a name, or a table with its parameters), the
mesh resolution, the solver, parameter variations (a tissue's constant scaled: cancellous
E x 0.9 and x 1.1), the artefact filter of the implant's peak stress and the reporters::

    name = "fca"
    anatomy = "wrist"
    constructs = ["healthy", "plans/fca-dorsal.toml", "plans/fca-radial.toml"]
    load_cases = ["max-grip", "push-up"]
    resolution = "demo"            # or "full" (the study's h = 1.8 mm), or [mesh] below
    solver = "embedded"
    reporters = ["results-json", "markdown", "html"]

    [materials.plate]              # optional: a tissue's material (model and constants)
    model = "linear-elastic"       # any registered material model, a plugin's too
    E = 110000.0

    [[variations]]
    name = "cancellous-E-x0.9"
    tissue = "cancellous"
    constant = "E"
    factor = 0.9
    constructs = ["dorsal", "radial"]   # optional: the runs it applies to
    load_cases = ["max-grip"]

A construct may be a table instead of a plan file: ``{ name = "radial-turned-6", plan =
"plans/fca-radial.toml", placement = { spin_deg = -6.0 } }``, the plan with its implant
placed otherwise (`ConstructVariant`).

The same is a `Study` in Python. Every key is checked against `study_schema` before any
work starts: an unknown key, a wrong type or a value out of range is an `InputError` with
the file and line; names no plugin provides are refused by `Study.check`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from vsurgery.errors import InputError
from vsurgery.plugins.types import Parameter
from vsurgery.report.comparison import BASELINE, HEALTHY
from vsurgery.schema import InputFile, read_toml

#: The mesh of each named resolution (`vsurgery.model.build.ModelSettings` keys, mm): the
#: study's own, and a demo coarse enough for a 2-core machine.
RESOLUTIONS: dict[str, dict[str, float]] = {
    "full": {"mesh_size": 1.8, "implant_mesh_size": 0.8, "envelope": 0.1},
    "demo": {"mesh_size": 5.0, "implant_mesh_size": 1.2, "envelope": 0.4},
}


@dataclass(frozen=True)
class Variation:
    """A sensitivity: `constant` of `tissue` multiplied by `factor`, in the runs of
    `constructs` under `load_cases` (empty: all)."""

    name: str
    tissue: str
    constant: str
    factor: float
    constructs: tuple[str, ...] = ()
    load_cases: tuple[str, ...] = ()

    def applies(self, construct: str, load_case: str) -> bool:
        """Whether the run of `construct` under `load_case` gets this variation."""
        return (not self.constructs or construct in self.constructs) and (
            not self.load_cases or load_case in self.load_cases
        )


@dataclass(frozen=True)
class ConstructVariant:
    """A construct given as a table, called `name` in the study's runs and report: the
    `plan` file (relative to the study's folder; None: no surgery, the healthy anatomy)
    with `placement` and `parameters` laid over those of each of its ``place_implant``
    steps (a key given here replaces the plan's: a plate-placement or plate-size sweep),
    on the `anatomy` (a source, a name or a folder relative to the study's; None: the
    plan's, or the study's for no plan) made `scale` times larger (a cohort's size
    variant, `vsurgery.anatomy.model.Anatomy.scaled`)."""

    name: str
    plan: str | None = None
    placement: Mapping[str, Any] = field(default_factory=dict)
    parameters: Mapping[str, Any] = field(default_factory=dict)
    anatomy: str | None = None
    scale: float = 1.0

    def applied_to(self, plan, folder: Path, registry):  # -> SurgicalPlan, imported lazily
        """Return `plan` (a `SurgicalPlan`; the healthy anatomy's for no plan) on this
        construct's anatomy, with its placement and parameters over those of the plan's
        ``place_implant`` steps; an `InputError` if they are given and it has none."""
        from vsurgery.surgery.plan import PlanStep, source_beside

        steps = []
        for step in plan.steps:
            if step.step == "place_implant":
                values = dict(step.parameters)
                for key in ("placement", "parameters"):
                    given = getattr(self, key)
                    if given:
                        values[key] = {**dict(values.get(key, {})), **given}
                step = PlanStep(step.step, values)
            steps.append(step)
        placed = any(step.step == "place_implant" for step in steps)
        if (self.placement or self.parameters) and not placed:
            raise InputError(
                f"construct {self.name!r}: its plan places no implant for the placement or "
                "parameters given"
            )
        anatomy = plan.anatomy if self.anatomy is None else source_beside(self.anatomy, folder)
        if self.scale != 1.0:
            from vsurgery.anatomy import load_anatomy

            if isinstance(anatomy, str):
                anatomy = load_anatomy(anatomy, registry)
            anatomy = anatomy.scaled(self.scale)
        return replace(plan, steps=tuple(steps), anatomy=anatomy)


@dataclass(frozen=True)
class LoadCaseRun:
    """A load case of the study: its plugin's name and the parameters given."""

    name: str
    parameters: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Study:
    """A comparative study (see the module). `constructs` are ``healthy`` or plan files;
    `folder` is where relative paths are found."""

    name: str
    anatomy: str
    constructs: tuple[str, ...]
    load_cases: tuple[LoadCaseRun, ...]
    title: str = ""
    resolution: str = "demo"
    mesh: Mapping[str, Any] = field(default_factory=dict)
    solver: str = "embedded"
    materials: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    variations: tuple[Variation, ...] = ()
    artefact_filter: Mapping[str, Any] = field(default_factory=dict)
    joints: Mapping[str, Any] = field(default_factory=dict)
    reporters: tuple[str, ...] = ("results-json", "markdown", "html")
    folder: Path = Path()
    source: str = ""
    variants: Mapping[str, ConstructVariant] = field(default_factory=dict)

    @classmethod
    def from_toml(cls, path: str | Path) -> Study:
        """Return the study in the TOML file `path`, checked."""
        file = read_toml(path, "study")
        return cls._from(file, Path(path).resolve().parent, str(path))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], folder: str | Path = ".") -> Study:
        """Return the study described by `data` (a study file's tables), paths relative
        to `folder`."""
        return cls._from(InputFile("study", None, "", dict(data), "toml"), Path(folder), "")

    @classmethod
    def _from(cls, file: InputFile, folder: Path, source: str) -> Study:
        data = file.data
        file.check(study_schema())
        loads = []
        for index, entry in enumerate(data["load_cases"]):
            if isinstance(entry, str):
                loads.append(LoadCaseRun(entry))
            elif isinstance(entry, dict) and isinstance(entry.get("name"), str):
                loads.append(
                    LoadCaseRun(entry["name"], {k: v for k, v in entry.items() if k != "name"})
                )
            else:
                raise file.error(
                    f"load case {index + 1} is neither a name nor a table with a name",
                    ("load_cases", index),
                )
        constructs, variants = [], {}
        for index, entry in enumerate(data["constructs"]):
            if isinstance(entry, str):
                constructs.append(entry)
                continue
            if not isinstance(entry, dict):
                raise file.error(
                    f"construct {index + 1} is neither a plan file (or healthy) nor a table "
                    "of a name, a plan and its placement",
                    ("constructs", index),
                )
            file.check(variant_schema(), entry, ("constructs", index))
            if entry["name"] in (*constructs, HEALTHY):
                raise file.error(
                    f"construct name {entry['name']!r} is used twice (or is healthy's)",
                    ("constructs", index, "name"),
                )
            constructs.append(entry["name"])
            variants[entry["name"]] = ConstructVariant(
                entry["name"],
                entry.get("plan"),
                dict(entry.get("placement", {})),
                dict(entry.get("parameters", {})),
                entry.get("anatomy"),
                float(entry.get("scale", 1.0)),
            )
        variations = tuple(
            Variation(
                v["name"],
                v["tissue"],
                v["constant"],
                float(v["factor"]),
                tuple(v.get("constructs", ())),
                tuple(v.get("load_cases", ())),
            )
            for v in data.get("variations", ())
        )
        names = [v.name for v in variations]
        for index, name in enumerate(names):
            if name in names[:index] or name == BASELINE:
                raise file.error(
                    f"variation name {name!r} is used twice (or is the baseline's)",
                    ("variations", index, "name"),
                )
        return cls(
            name=data["name"],
            anatomy=data["anatomy"],
            constructs=tuple(constructs),
            load_cases=tuple(loads),
            title=data.get("title", ""),
            resolution=data.get("resolution", "demo"),
            mesh=dict(data.get("mesh", {})),
            joints=dict(data.get("joints", {})),
            solver=data.get("solver", "embedded"),
            materials={k: dict(v) for k, v in data.get("materials", {}).items()},
            variations=variations,
            artefact_filter=dict(data.get("artefact_filter", {})),
            reporters=tuple(data.get("reporters", cls.reporters)),
            folder=folder,
            source=source,
            variants=variants,
        )

    def settings_values(self, full: bool = False) -> dict[str, Any]:
        """Return the mesh settings: the resolution's (``full`` when `full`), then the
        study's [mesh] keys over them."""
        return dict(RESOLUTIONS["full" if full else self.resolution]) | dict(self.mesh)

    def plan_path(self, construct: str) -> Path | None:
        """Return the plan file of `construct` (None for the healthy anatomy)."""
        if construct in self.variants:
            plan = self.variants[construct].plan
            return None if plan is None else self.folder / plan
        return None if construct == HEALTHY else (self.folder / construct)

    def plan(self, construct: str, registry):  # -> SurgicalPlan, imported lazily
        """Return the surgical plan of `construct`: its plan file's, or no surgery on the
        study's anatomy for ``healthy``; a construct table's laid over it
        (`ConstructVariant.applied_to`)."""
        from vsurgery.surgery.plan import SurgicalPlan

        path = self.plan_path(construct)
        plan = (
            SurgicalPlan(anatomy=self.anatomy, steps=(), name=HEALTHY)
            if path is None
            else SurgicalPlan.from_toml(path)
        )
        variant = self.variants.get(construct)
        return plan if variant is None else variant.applied_to(plan, self.folder, registry)

    def check(self, registry) -> None:
        """Refuse, before any work, what no plugin provides or no file holds: the load
        cases and their parameters, the solver, the reporters, the plans, the materials'
        tissues and models, the tissues of the variations."""
        from vsurgery.model.materials import TISSUES, MaterialLibrary
        from vsurgery.report.evaluation import ArtefactFilter

        for construct in self.constructs:
            path = self.plan_path(construct)
            if path is not None and not path.is_file():
                raise InputError(f"study {self.name!r}: construct plan {path} does not exist")
        for variant in self.variants.values():
            try:
                self.plan(variant.name, registry).check(registry)
            except InputError as exc:
                raise InputError(
                    f"study {self.name!r}: construct {variant.name!r}: {exc}"
                ) from None
        for case in self.load_cases:
            registry.load_case(case.name).resolve(dict(case.parameters))
        solver = registry.solver(self.solver)
        missing = solver.available()
        if missing is not None:
            raise InputError(f"study {self.name!r}: solver {self.solver!r} cannot run: {missing}")
        for name in self.reporters:
            registry.reporter(name)
        library = MaterialLibrary.study().overridden(self.materials)
        for tissue in self.materials:
            registry.material_model(library[tissue].model)
        for v in self.variations:
            if v.tissue not in TISSUES:
                raise InputError(
                    f"study {self.name!r}: variation {v.name!r}: unknown tissue {v.tissue!r}; "
                    f"tissues: {', '.join(TISSUES)}"
                )
        ArtefactFilter(**self.artefact_filter)
        if self.joints:
            self._check_joints(registry)

    def _check_joints(self, registry) -> None:
        """Refuse [joints] keys the anatomy's joint model does not declare."""
        from vsurgery.anatomy import load_anatomy
        from vsurgery.plugins.types import JointModel

        region = load_anatomy(self.anatomy, registry).metadata.get("region")
        joint_model = registry.for_region(JointModel, region)
        if joint_model is None:
            raise InputError(
                f"study {self.name!r}: [joints] {sorted(self.joints)} given, but no joint "
                f"model is registered for the anatomy's region {region!r}"
            )
        try:
            joint_model.resolve(self.joints)
        except InputError as exc:
            raise InputError(f"study {self.name!r}: [joints]: {exc}") from None


def _names(name: str, description: str) -> Parameter:
    return Parameter(
        name=name, type=list, each=Parameter(name=name, type=str), description=description
    )


def study_schema() -> Parameter:
    """Return the keys of a study file, declared."""
    variation = Parameter(
        name="variation",
        type=dict,
        fields=(
            Parameter(name="name", type=str, required=True),
            Parameter(name="tissue", type=str, required=True),
            Parameter(name="constant", type=str, required=True),
            Parameter(name="factor", type=float, required=True, minimum=0.01, maximum=100.0),
            _names("constructs", "the constructs it applies to (default: all)"),
            _names("load_cases", "the load cases it applies to (default: all)"),
        ),
    )
    mesh = (
        *(
            Parameter(name=key, type=float, unit="mm", minimum=0.01, maximum=10.0)
            for key in (
                *RESOLUTIONS["full"],
                "bone_near_screws_mesh_size",
                "bone_at_joints_mesh_size",
            )
        ),
        _names(
            "refined_joints",
            "the joints bone_at_joints_mesh_size applies to (default: "
            "every joint modelled by contact)",
        ),
    )
    return Parameter(
        name="study",
        type=dict,
        fields=(
            Parameter(name="name", type=str, required=True),
            Parameter(name="title", type=str),
            Parameter(name="anatomy", type=str, required=True),
            Parameter(
                name="constructs",
                type=list,
                required=True,
                description='"healthy", surgical plan files, or tables of a name, a plan and '
                "the placement or implant parameters laid over the plan's",
            ),
            Parameter(
                name="load_cases",
                type=list,
                required=True,
                description="load case names, or tables of a name and its parameters",
            ),
            Parameter(name="resolution", type=str, choices=tuple(RESOLUTIONS)),
            Parameter(name="mesh", type=dict, fields=mesh),
            Parameter(
                name="joints",
                type=dict,
                description="the joint model's parameters (the wrist's scaphotrapezial: "
                '"springs", the default, or "contact")',
            ),
            Parameter(name="solver", type=str),
            Parameter(
                name="materials",
                type=dict,
                each=Parameter(name="material", type=dict),
                description="by tissue: a material model's name (model) and its constants",
            ),
            Parameter(name="variations", type=list, each=variation),
            Parameter(
                name="artefact_filter",
                type=dict,
                fields=(
                    Parameter(name="rule", type=str, choices=("interface", "percentile", "none")),
                    Parameter(name="threshold_MPa", type=float, unit="MPa", minimum=0.0),
                    Parameter(name="percentile", type=float, minimum=50.0, maximum=100.0),
                ),
            ),
            _names("reporters", "the reporters that write the study's outputs"),
        ),
    )


def variant_schema() -> Parameter:
    """Return the keys of a construct given as a table (`ConstructVariant`)."""
    from vsurgery.surgery.steps import PLACEMENT

    return Parameter(
        name="construct",
        type=dict,
        fields=(
            Parameter(name="name", type=str, required=True),
            Parameter(name="plan", type=str, description="a plan file (none: no surgery)"),
            Parameter(name="anatomy", type=str, description="an anatomy source"),
            Parameter(
                name="scale",
                type=float,
                minimum=0.5,
                maximum=2.0,
                description="the anatomy made this many times larger",
            ),
            Parameter(name="placement", type=dict, fields=PLACEMENT),
            Parameter(name="parameters", type=dict, description="the implant family's parameters"),
        ),
    )


def study_of(source: str | Path, registry) -> Study:
    """Return the study `source`: a study file, or the name of one a plugin ships."""
    path = Path(source)
    if path.suffix == ".toml" or path.exists():
        return Study.from_toml(path)
    return Study.from_toml(registry.study(str(source)).path)
