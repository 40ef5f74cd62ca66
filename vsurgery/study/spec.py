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

The same is a `Study` in Python. Every key is checked against `study_schema` before any
work starts: an unknown key, a wrong type or a value out of range is an `InputError` with
the file and line; names no plugin provides are refused by `Study.check`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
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
    mesh: Mapping[str, float] = field(default_factory=dict)
    solver: str = "embedded"
    materials: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    variations: tuple[Variation, ...] = ()
    artefact_filter: Mapping[str, Any] = field(default_factory=dict)
    reporters: tuple[str, ...] = ("results-json", "markdown", "html")
    folder: Path = Path()
    source: str = ""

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
            constructs=tuple(data["constructs"]),
            load_cases=tuple(loads),
            title=data.get("title", ""),
            resolution=data.get("resolution", "demo"),
            mesh=dict(data.get("mesh", {})),
            solver=data.get("solver", "embedded"),
            materials={k: dict(v) for k, v in data.get("materials", {}).items()},
            variations=variations,
            artefact_filter=dict(data.get("artefact_filter", {})),
            reporters=tuple(data.get("reporters", cls.reporters)),
            folder=folder,
            source=source,
        )

    def settings_values(self, full: bool = False) -> dict[str, float]:
        """Return the mesh settings: the resolution's (``full`` when `full`), then the
        study's [mesh] keys over them."""
        return dict(RESOLUTIONS["full" if full else self.resolution]) | dict(self.mesh)

    def plan_path(self, construct: str) -> Path | None:
        """Return the plan file of `construct` (None for the healthy anatomy)."""
        return None if construct == HEALTHY else (self.folder / construct)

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
    mesh = tuple(
        Parameter(name=key, type=float, unit="mm", minimum=0.01, maximum=10.0)
        for key in RESOLUTIONS["full"]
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
                each=Parameter(name="constructs", type=str),
                description='"healthy" or surgical plan files',
            ),
            Parameter(
                name="load_cases",
                type=list,
                required=True,
                description="load case names, or tables of a name and its parameters",
            ),
            Parameter(name="resolution", type=str, choices=tuple(RESOLUTIONS)),
            Parameter(name="mesh", type=dict, fields=mesh),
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


def study_of(source: str | Path, registry) -> Study:
    """Return the study `source`: a study file, or the name of one a plugin ships."""
    path = Path(source)
    if path.suffix == ".toml" or path.exists():
        return Study.from_toml(path)
    return Study.from_toml(registry.study(str(source)).path)
