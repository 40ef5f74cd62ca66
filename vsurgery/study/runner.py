"""Run a study: every (construct, load case, variation) built, solved, evaluated, cached.

Each run's inputs (the anatomy, the plan file's bytes, the load case and its parameters,
the mesh settings and materials, the solver, the artefact filter, vsurgery's and every
plugin's version, code and data) hash to its key. A finished run is kept in the cache
(``$VSURGERY_CACHE_DIR/study-runs/KEY/``), moved there in one rename from a folder it was
written in: a study interrupted (Ctrl-C, kill -9) keeps the runs it finished and none half
written, and the next start runs only the rest; an unchanged re-run computes nothing. A run
that fails is reported with its error and the others go on; failures are not cached. The
runs not in the cache are computed one after the other in this process, or side by side on
a Dask cluster (`vsurgery.study.cluster`, `compute_run`).

`run_study` returns what ``results.json`` holds (`RESULTS_SCHEMA_VERSION`, documented in
``docs/study.md``) and copies each run's files under ``runs/ID/`` of the output folder.
"""

from __future__ import annotations

import contextlib
import hashlib
import inspect
import json
import os
import shutil
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from vsurgery import __version__
from vsurgery.cache import cache_folder, content_key
from vsurgery.errors import VSurgeryError
from vsurgery.io import to_jsonable, write_json
from vsurgery.report.comparison import BASELINE, HEALTHY
from vsurgery.report.evaluation import summary_line
from vsurgery.study.cluster import Cluster
from vsurgery.study.spec import LoadCaseRun, Study, Variation

#: The version of results.json's layout (docs/study.md).
RESULTS_SCHEMA_VERSION = 1
#: The cache's folder of finished runs.
RUNS_FOLDER = "study-runs"
#: The files each run keeps.
RUN_FILES = ("evaluation.json", "solution.vtu", "model.json", "implant.npz", "run.json")


@dataclass(frozen=True)
class RunSpec:
    """One run of a study: a construct (``healthy`` or a plan file, as the study names
    it) under a load case, with a variation or none."""

    construct: str
    load_case: LoadCaseRun
    variation: Variation | None

    @property
    def variation_name(self) -> str:
        return BASELINE if self.variation is None else self.variation.name


def expand(study: Study) -> list[RunSpec]:
    """Return the study's runs: every construct under every load case, then each variation
    on the runs it applies to."""
    runs = [RunSpec(c, lc, None) for c in study.constructs for lc in study.load_cases]
    for variation in study.variations:
        runs += [
            RunSpec(c, lc, variation)
            for c in study.constructs
            for lc in study.load_cases
            if variation.applies(c, lc.name)
        ]
    return runs


class Constructs:
    """The study's constructs, each planned once per study (plans take seconds)."""

    def __init__(self, study: Study, registry) -> None:
        self.study, self.registry = study, registry
        self._plans: dict[str, Any] = {}
        self._built: dict[str, Any] = {}

    def plan(self, construct: str):
        if construct not in self._plans:
            self._plans[construct] = self.study.plan(construct, self.registry)
        return self._plans[construct]

    def get(self, construct: str):
        if construct not in self._built:
            self._built[construct] = self.plan(construct).run(self.registry)
        return self._built[construct]

    def label(self, construct: str) -> str:
        """``healthy``; a variant's name; else the implant family of the plan's first
        implant, or the plan file's name where two plans of the study place the same."""
        if construct == HEALTHY or construct in self.study.variants:
            return construct
        family = self._family(construct)
        others = [
            c
            for c in self.study.constructs
            if c != construct and c != HEALTHY and c not in self.study.variants
        ]
        if family is None or any(self._family(c) == family for c in others):
            return Path(construct).stem
        return family

    def _family(self, construct: str) -> str | None:
        for step in self.plan(construct).steps:
            if step.step == "place_implant" and "implant" in step.parameters:
                return str(step.parameters["implant"])
        return None


def source_sha256(registry) -> str:
    """Return the sha256 of the code and data that compute a run: the files of vsurgery's
    package and of the top-level package (or module file) of every plugin `registry` has
    (the shipped wrist's data among them; compiled bytecode left out), so that a run
    computed by other code under the same versions (an edited checkout) is not taken from
    the cache."""
    roots = {Path(__file__).parents[1]}
    for _, plugin in registry.manager.list_name_plugin():
        module = inspect.getmodule(plugin) or inspect.getmodule(type(plugin))
        top = sys.modules.get(module.__name__.split(".")[0]) if module else None
        if top is not None and getattr(top, "__file__", None):
            path = Path(top.__file__)
            roots.add(path.parent if path.name == "__init__.py" else path)
    digest = hashlib.sha256()
    for root in sorted(roots, key=lambda r: r.name):
        files = [root] if root.is_file() else root.rglob("*")
        for file in sorted(f for f in files if f.is_file() and "__pycache__" not in f.parts):
            digest.update(f"{file.relative_to(root.parent)}\n".encode())
            digest.update(hashlib.sha256(file.read_bytes()).digest())
    return digest.hexdigest()


def run_key(study: Study, spec: RunSpec, registry, full: bool) -> tuple[str, dict[str, Any]]:
    """Return (key, inputs): the hash of everything the run's numbers depend on, and those
    inputs as data (results.json's ``inputs``)."""
    plan = study.plan_path(spec.construct)
    inputs = {
        "vsurgery": __version__,
        "plugins": registry.versions(),
        "source_sha256": source_sha256(registry),
        "anatomy": study.anatomy,
        "plan_sha256": None if plan is None else hashlib.sha256(plan.read_bytes()).hexdigest(),
        # only for a variant, so that the key of a plain plan's run stays as it was
        **(
            {"variant": study.variants[spec.construct].__dict__}
            if spec.construct in study.variants
            else {}
        ),
        "load_case": spec.load_case.name,
        "parameters": dict(spec.load_case.parameters),
        "mesh": study.settings_values(full),
        "variation": None if spec.variation is None else spec.variation.__dict__,
        "solver": study.solver,
        "artefact_filter": dict(study.artefact_filter),
        # only when given, so that the key of a study without them stays as it was
        **({"materials": dict(study.materials)} if study.materials else {}),
        **({"joints": dict(study.joints)} if study.joints else {}),
    }
    text = json.dumps(to_jsonable(inputs), sort_keys=True)
    return content_key([text]), inputs


def _settings(study: Study, spec: RunSpec, full: bool):
    from vsurgery.model.build import ModelSettings
    from vsurgery.model.materials import MaterialLibrary

    materials = MaterialLibrary.study().overridden(study.materials)
    if spec.variation is not None:
        v = spec.variation
        materials = materials.scaled(v.tissue, v.constant, v.factor)
    return ModelSettings(
        **study.settings_values(full), materials=materials, joint_parameters=study.joints
    )


def implant_surface(built, solution) -> dict[str, np.ndarray]:
    """Return the arrays of the implant's surface coloured by von Mises (for the report's
    maps): ``points`` (p, 3) mm in the deformed shape, ``triangles`` (t, 3), ``von_mises``
    (p,) MPa, ``part`` (t,) index into ``parts``, ``frame`` (3, 3) the anatomy's distal,
    radial and dorsal unit vectors (rows: the maps' views); empty arrays without an
    implant."""
    from vsurgery.fe.elements import ELEMENT_TYPES
    from vsurgery.model.tetmesh import boundary_faces

    corner_faces = np.array(ELEMENT_TYPES["C3D4"].faces)  # boundary_faces' face order
    model = built.model
    stress = solution.von_mises
    triangles, owners, parts = [], [], []
    for block in model.blocks:
        if block.region not in ("plate", "screw"):
            continue
        corners = block.connectivity[:, :4]
        elements, faces = boundary_faces(corners)
        faces_nodes = corners[elements[:, None], corner_faces[faces]]
        if block.part not in parts:
            parts.append(block.part)
        triangles.append(faces_nodes)
        owners.append(np.full(len(faces_nodes), parts.index(block.part)))
    if not triangles:
        return {"points": np.zeros((0, 3)), "triangles": np.zeros((0, 3), int)}
    tri = np.concatenate(triangles)
    used, inverse = np.unique(tri, return_inverse=True)
    points = (model.nodes + solution.displacement)[used]
    frame = built.builder.frame
    return {
        "points": points,
        "triangles": inverse.reshape(-1, 3),
        "von_mises": stress[used],
        "part": np.concatenate(owners),
        "parts": np.array(parts),
        "frame": np.array([frame.axis(name) for name in ("distal", "radial", "dorsal")]),
    }


def _compute(study, spec, registry, constructs, full, folder: Path, say) -> dict[str, Any]:
    """Build, solve and evaluate one run into `folder`; return run.json's data."""
    from vsurgery.model.build import build_model
    from vsurgery.model.summary import model_summary
    from vsurgery.report.evaluation import ArtefactFilter, evaluate
    from vsurgery.solvers.solution import write_solution_vtu

    seconds: dict[str, float] = {}
    clock = time.perf_counter()
    construct = constructs.get(spec.construct)
    seconds["plan"] = time.perf_counter() - clock
    say("meshing and building the model")
    built = build_model(
        construct,
        registry,
        spec.load_case.name,
        dict(spec.load_case.parameters),
        _settings(study, spec, full),
    )
    seconds |= {f"model {k}": v for k, v in built.seconds.items()}
    # model.json only: `vsurgery model` writes the deck and the mesh when they are wanted
    write_json(folder / "model.json", model_summary(built))
    say(f"solving {built.model.n_nodes} nodes with {study.solver}")
    clock = time.perf_counter()
    solution = registry.solver(study.solver).solve(built.model, registry=registry)
    seconds["solve"] = time.perf_counter() - clock
    evaluation = evaluate(built, solution, ArtefactFilter(**study.artefact_filter))
    write_json(folder / "evaluation.json", evaluation)
    write_solution_vtu(built.model, solution, folder / "solution.vtu")
    np.savez_compressed(folder / "implant.npz", **implant_surface(built, solution))
    return {
        "seconds": seconds,
        "nodes": built.model.n_nodes,
        "elements": built.model.n_elements,
        "solver": {"name": solution.solver, "version": solution.version},
    }


def compute_run(
    study: Study, spec: RunSpec, full: bool, blocked: tuple[str, ...], label: str = ""
) -> dict:
    """Compute one run where it is sent (a Dask worker: `vsurgery.study.cluster`) and
    return its files and run.json's data, ``{"record": ..., "files": {name: bytes}}``, or
    ``{"error": message}`` for a run that fails as a user's error does; its progress
    lines start with `label`."""
    import tempfile

    from vsurgery.plugins.manager import get_plugin_manager
    from vsurgery.plugins.registry import Registry

    registry = Registry(get_plugin_manager(blocked=blocked))
    with tempfile.TemporaryDirectory(prefix="vsurgery-run-") as scratch:
        folder = Path(scratch)
        try:
            record = _compute(
                study,
                spec,
                registry,
                Constructs(study, registry),
                full,
                folder,
                lambda what: _say(f"{label}: {what}" if label else what),
            )
        except VSurgeryError as exc:
            return {"error": str(exc)}
        files = {name: (folder / name).read_bytes() for name in RUN_FILES if name != "run.json"}
    return {"record": record, "files": files}


def _written(outcome: dict) -> Callable[[Path], dict[str, Any]]:
    """Return a `_finish` computation that writes a run `compute_run` returned."""

    def write(folder: Path) -> dict[str, Any]:
        for name, data in outcome["files"].items():
            (folder / name).write_bytes(data)
        return outcome["record"]

    return write


def run_study(
    study: Study,
    registry,
    out: Path,
    full: bool = False,
    progress: Callable[[str], None] | None = None,
    cluster: Cluster | None = None,
) -> dict[str, Any]:
    """Run every run of `study` (cached ones are read), copy their files under
    ``out/runs/ID/`` and return results.json's data (see the module). The runs not in the
    cache are computed in this process, one after the other, or on `cluster`, side by
    side."""
    study.check(registry)
    say = progress or _say
    constructs = Constructs(study, registry)
    specs = expand(study)
    store = cache_folder() / RUNS_FOLDER
    entries, labels, tells = [], [], []
    started = time.perf_counter()
    for index, spec in enumerate(specs, start=1):
        label = constructs.label(spec.construct)
        run_id = f"{label}--{spec.load_case.name}--{spec.variation_name}"
        key, inputs = run_key(study, spec, registry, full)
        entries.append(
            {
                "id": run_id,
                "construct": label,
                "plan": spec.construct,
                "load_case": spec.load_case.name,
                "parameters": dict(spec.load_case.parameters),
                "variation": spec.variation_name,
                "inputs": inputs | {"key": key},
                "cached": _complete(store / key),
            }
        )

        labels.append(f"[{index}/{len(specs)}] {run_id}")
        tells.append(lambda what, label=labels[-1]: say(f"{label}: {what}"))
    todo = [k for k, entry in enumerate(entries) if not entry["cached"]]
    for k, entry in enumerate(entries):
        if entry["cached"]:
            tells[k]("cached")
    errors: dict[int, str] = {}

    def finished(k: int, compute: Callable[[Path], dict[str, Any]]) -> None:
        try:
            _finish(store / entries[k]["inputs"]["key"], compute)
        except VSurgeryError as exc:
            errors[k] = str(exc)
            tells[k](f"failed: {exc}")
            return
        _publish(entries[k], store, out, tells[k])

    if cluster is None or not todo:
        for k in todo:
            finished(
                k,
                lambda folder, spec=specs[k], tell=tells[k]: _compute(
                    study, spec, registry, constructs, full, folder, tell
                ),
            )
    else:
        import distributed

        with cluster.client() as client:
            say(f"sending {len(todo)} run(s) to the Dask scheduler at {client.scheduler.address}")
            futures = {
                client.submit(
                    compute_run, study, specs[k], full, cluster.blocked, labels[k], pure=False
                ): k
                for k in todo
            }
            for future in distributed.as_completed(futures):
                k, outcome = futures[future], future.result()
                if "error" in outcome:
                    errors[k] = outcome["error"]
                    tells[k](f"failed: {outcome['error']}")
                else:
                    finished(k, _written(outcome))
    for k, entry in enumerate(entries):
        if entry["cached"]:
            _publish(entry, store, out, tells[k])
        elif k in errors:
            entry |= {"status": "failed", "error": errors[k]}
    return {
        "schema_version": RESULTS_SCHEMA_VERSION,
        "study": {
            "name": study.name,
            "title": study.title,
            "source": study.source,
            "anatomy": study.anatomy,
            "resolution": "full" if full else study.resolution,
            "mesh": study.settings_values(full),
            "solver": study.solver,
            "artefact_filter": dict(study.artefact_filter),
            "variations": [v.__dict__ for v in study.variations],
        },
        "vsurgery": __version__,
        "plugins": registry.versions(),
        "seconds": time.perf_counter() - started,
        "runs": entries,
    }


def _publish(entry: dict[str, Any], store: Path, out: Path, tell: Callable[[str], None]) -> None:
    """Copy a finished run's files from the cache under ``out/runs/ID/`` and fill in its
    entry of results.json."""
    cached = store / entry["inputs"]["key"]
    run_id = entry["id"]
    record = json.loads((cached / "run.json").read_text())
    metrics = json.loads((cached / "evaluation.json").read_text())
    target = out / "runs" / run_id
    target.mkdir(parents=True, exist_ok=True)
    for name in RUN_FILES:
        _link_or_copy(cached / name, target / name)
    entry |= {
        "status": "solved",
        "metrics": metrics,
        "solver": record["solver"],
        "seconds": record["seconds"],
        "nodes": record["nodes"],
        "elements": record["elements"],
        "files": {name: f"runs/{run_id}/{name}" for name in RUN_FILES},
    }
    tell(summary_line(metrics))


def _complete(folder: Path) -> bool:
    return all((folder / name).is_file() for name in RUN_FILES)


def _finish(folder: Path, compute: Callable[[Path], dict[str, Any]]) -> None:
    """Compute a run into a fresh folder beside `folder` and rename it into place."""
    folder.parent.mkdir(parents=True, exist_ok=True)
    for stale in folder.parent.glob(f"{folder.name}.partial-*"):
        if not _alive(stale.name.rsplit("-", 1)[-1]):
            shutil.rmtree(stale, ignore_errors=True)  # a killed run's leftovers
    work = folder.parent / f"{folder.name}.partial-{os.getpid()}"
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir()
    try:
        record = compute(work)
        write_json(work / "run.json", record)
        shutil.rmtree(folder, ignore_errors=True)
        os.replace(work, folder)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _alive(pid: str) -> bool:
    try:
        os.kill(int(pid), 0)
    except (ValueError, ProcessLookupError):
        return False
    except PermissionError:
        return True
    return True


def _link_or_copy(source: Path, target: Path) -> None:
    with contextlib.suppress(FileNotFoundError):
        target.unlink()
    try:
        os.link(source, target)
    except OSError:
        shutil.copy2(source, target)


def _say(message: str) -> None:
    """Print a progress line on stderr (a terminal's or a batch job's log: a study runs for
    many minutes)."""
    print(message, file=sys.stderr, flush=True)
