"""Descriptors that plugins yield from the registration hooks.

Each registration hook (`vsurgery.plugins.hookspec`) yields frozen dataclasses of one type
from this module (`HOOK_TYPES`). A descriptor names a capability and carries the callables
that provide it, each typed by a `Protocol` below that states its signature and return
type; the registry (`vsurgery.plugins.registry`) collects them, checks that names are
unique, and hands them to the pipeline by name. Parametrised descriptors declare their
`Parameter`s (type, unit, default or required, bounds) and check a user's values with
`resolve`.

Names are lower-case words joined by hyphens (``dorsal-spider``, ``max-grip``), unique within
one hook.
"""

from __future__ import annotations

import difflib
import json
import math
import re
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from numbers import Integral, Real
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

from vsurgery.errors import InputError

if TYPE_CHECKING:  # the types the callables take and return, never imported at run time
    import numpy as np

    from vsurgery.anatomy.frame import AnatomicalFrame, Side
    from vsurgery.anatomy.joints import Joint
    from vsurgery.anatomy.model import Anatomy
    from vsurgery.fe.model import FEModel
    from vsurgery.model.builder import ModelBuilder
    from vsurgery.plugins.registry import Registry
    from vsurgery.solvers.solution import Solution
    from vsurgery.surgery.state.construct import Construct
    from vsurgery.surgery.state.implant import Implant, Placement
    from vsurgery.surgery.state.ligaments import Ligament

_NAME = re.compile(r"^[a-z][a-z0-9]*(?:[-_.][a-z0-9]+)*$")

#: The types a `Parameter` can declare, with what a plan file must write for each.
PARAMETER_TYPES: dict[type, str] = {
    float: "a number",
    int: "a whole number",
    bool: "true or false",
    str: "text",
    list: "a list",
    dict: "a table",
}


@dataclass(frozen=True, kw_only=True)
class Parameter:
    """A named, typed, bounded parameter of a plugin (an implant, step, load case, ...).

    type : what the value must be, one of `PARAMETER_TYPES` (``float`` takes whole numbers
        too); `choices` only with ``str``, `minimum` and `maximum` only with numbers
    required : the user must give it; a required parameter has no `default`
    default : the value when the user gives none; None (and no `required`) means the
        parameter is optional and absent unless given
    unit : written as in the docs (``mm``, ``N``, ``MPa``, ``deg``, ``1/MPa``, ``-`` for
        dimensionless); `minimum` and `maximum` are inclusive bounds, None where unbounded
    each : with ``list``, what every item must be; with ``dict`` and no `fields`, what every
        value must be, under keys the user chooses (screws by name). Its `name` is unused.
    fields : with ``dict``, the table's keys, each a `Parameter`; any other key is refused
    length : with ``list``, exactly this many items (3 for a point)
    nonzero : with a ``list`` of numbers, the items must not all be zero (a direction)

    `vector` declares a point or a direction. A declaration that contradicts itself (a
    default of the wrong type or out of bounds, a required parameter with a default) is a
    ValueError where the plugin declares it.
    """

    name: str
    type: type = float
    required: bool = False
    default: Any = None
    unit: str = "-"
    description: str = ""
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[str, ...] = ()
    each: Parameter | None = None
    fields: tuple[Parameter, ...] | None = None
    length: int | None = None
    nonzero: bool = False

    def __post_init__(self) -> None:
        where = f"parameter {self.name!r}"
        if self.type not in PARAMETER_TYPES:
            known = ", ".join(t.__name__ for t in PARAMETER_TYPES)
            raise ValueError(f"{where}: type {self.type!r} is not one of {known}")
        if self.choices and self.type is not str:
            raise ValueError(f"{where}: choices need type=str")
        bounded = self.minimum is not None or self.maximum is not None
        if bounded and self.type not in (float, int):
            raise ValueError(f"{where}: bounds need type=float or int")
        if self.each is not None and self.type not in (list, dict):
            raise ValueError(f"{where}: each needs type=list or dict")
        if self.fields is not None and (self.type is not dict or self.each is not None):
            raise ValueError(f"{where}: fields need type=dict (and no each)")
        if (self.length is not None or self.nonzero) and self.type is not list:
            raise ValueError(f"{where}: length and nonzero need type=list")
        if self.nonzero and (self.each is None or self.each.type not in (float, int)):
            raise ValueError(f"{where}: nonzero needs each to be a number")
        if self.required and self.default is not None:
            raise ValueError(f"{where}: a required parameter has no default")
        problem = None if self.default is None else next(self.problems(self.default), None)
        if problem:
            raise ValueError(f"{where}: its default {problem[1]}")

    def check(self, value: Any, owner: str) -> Any:
        """Return `value` if it is valid for this parameter, else raise `InputError`.

        `owner` names the plugin the parameter belongs to, for the message; the error's
        `key` is the path to the bad value, starting with this parameter's name.
        """
        for path, problem in self.problems(value):
            raise InputError(
                f"{owner}: parameter {key_name((self.name, *path))!r} {problem}",
                key=(self.name, *path),
            )
        return value

    def problems(self, value: Any) -> Iterator[tuple[tuple[str | int, ...], str]]:
        """Yield what is wrong with `value`, each as (the path to the bad part below this
        parameter, ``is 'a lot'; expected a number in N``); nothing if it is valid."""
        if self.type in (float, int):
            numbers = Integral if self.type is int else Real
            if isinstance(value, bool) or not isinstance(value, numbers):
                yield (), f"is {_shown(value)}; expected {self.expected()}"
            elif not math.isfinite(value):
                yield (), f"is {_shown(value)}; expected a finite number"
            elif self.minimum is not None and value < self.minimum:
                yield (), f"= {value}{self._in_unit()} is below {self.minimum}"
            elif self.maximum is not None and value > self.maximum:
                yield (), f"= {value}{self._in_unit()} is above {self.maximum}"
        elif self.choices:
            if value not in self.choices:
                yield (), f"is {_shown(value)}; expected one of {list(self.choices)}"
        elif not _is_a(value, self.type):
            yield (), f"is {_shown(value)}; expected {self.expected()}"
        elif self.type is list:
            yield from self._list_problems(list(value))
        elif self.fields is not None:
            yield from self._table_problems(value)
        elif self.each is not None:
            for key, item in value.items():
                yield from (((key, *path), p) for path, p in self.each.problems(item))

    def _list_problems(self, items: list) -> Iterator[tuple[tuple[str | int, ...], str]]:
        if self.length is not None and len(items) != self.length:
            yield (), f"is {_shown(items)}; expected {self.expected()}"
            return
        if self.each is None:
            return
        if self.each.type not in (list, dict):  # a point or a list of names: say it whole
            if any(True for item in items for _ in self.each.problems(item)):
                yield (), f"is {_shown(items)}; expected {self.expected()}"
            elif self.nonzero and not any(items):
                yield (), f"is {_shown(items)}; a direction cannot be zero"
            return
        for index, item in enumerate(items):
            yield from (((index, *path), p) for path, p in self.each.problems(item))

    def _table_problems(self, table: Mapping) -> Iterator[tuple[tuple[str | int, ...], str]]:
        fields = {f.name: f for f in self.fields or ()}
        for key in table:
            if key not in fields:
                close = difflib.get_close_matches(str(key), fields, n=1)
                hint = f"did you mean {close[0]!r}? " if close else ""
                yield (key,), f"is not a known key ({hint}known: {', '.join(sorted(fields))})"
        for name, field_ in fields.items():
            if table.get(name) is not None:
                yield from (((name, *path), p) for path, p in field_.problems(table[name]))
            elif field_.required:
                what = f": {field_.description}" if field_.description else ""
                yield (name,), f"is required{what}"

    def _in_unit(self) -> str:
        return "" if self.unit == "-" else f" {self.unit}"

    def expected(self) -> str:
        """Say what a value must be (``a number in mm``, ``3 numbers in mm``)."""
        if self.type in (float, int):
            return PARAMETER_TYPES[self.type] + (f" in {self.unit}" if self.unit != "-" else "")
        if self.choices:
            return f"one of {list(self.choices)}"
        if self.type is list and self.each is not None and self.each.type not in (list, dict):
            count = str(self.length) if self.length is not None else "a list of"
            if self.each.type in (float, int):
                noun = "numbers" if self.each.type is float else "whole numbers"
                unit = f" in {self.each.unit}" if self.each.unit != "-" else ""
                return f"{count} {noun}{unit}" + (", not all zero" if self.nonzero else "")
            return f'{count} {PARAMETER_TYPES[self.each.type]} values, such as ["a", "b"]'
        return PARAMETER_TYPES[self.type]


def vector(name: str, *, unit: str = "mm", direction: bool = False, **declared: Any) -> Parameter:
    """Return the declaration of three numbers: a point in `unit`, or with `direction` a
    direction (not all zero; its length does not matter)."""
    return Parameter(
        name=name,
        type=list,
        unit=unit,
        each=Parameter(name=name, unit=unit),
        length=3,
        nonzero=direction,
        **declared,
    )


def key_name(path: Sequence[str | int]) -> str:
    """Return a key path as a user reads it: ``placement.screws.L1.tilt_deg``,
    ``steps[2].angle`` (list positions from 1), ``"seg 07.stl"`` (quoted as in TOML)."""
    text = ""
    for key in path:
        if isinstance(key, int):
            text += f"[{key + 1}]"
            continue
        word = key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else json.dumps(key)  # TOML's quoting
        text += f".{word}" if text else word
    return text


def _shown(value: Any) -> str:
    """Return `value` as a message quotes it: as the user wrote it (an array as a list),
    cut short past 80 characters."""
    if hasattr(value, "tolist"):
        value = value.tolist()
    elif isinstance(value, list):
        value = [v.tolist() if hasattr(v, "tolist") else v for v in value]
    text = repr(value)
    return text if len(text) <= 80 else text[:76] + " ..."


def _is_a(value: Any, kind: type) -> bool:
    if kind is list:  # a plan's list, or a sequence or array given in Python
        return isinstance(value, list | tuple) or hasattr(value, "__array__")
    if kind is dict:
        return isinstance(value, Mapping)
    return isinstance(value, kind)


@dataclass(frozen=True, kw_only=True)
class Descriptor:
    """Fields common to every descriptor: a unique `name` and a one-line `description`."""

    name: str
    description: str

    def __post_init__(self) -> None:
        if not _NAME.match(self.name):
            raise ValueError(
                f"plugin name {self.name!r} must be lower-case words joined by '-', '_' or '.'"
            )


@dataclass(frozen=True, kw_only=True)
class Parametrised(Descriptor):
    """A descriptor whose behaviour is tuned by declared `parameters`."""

    parameters: tuple[Parameter, ...] = ()

    def resolve(self, values: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """Return every parameter's value: `values` checked against the declarations,
        defaults for the rest (a value None counts as not given). An unknown key or a missing
        required parameter is an `InputError` naming it."""
        values = dict(values or {})
        known = {p.name: p for p in self.parameters}
        unknown = sorted(set(values) - set(known))
        if unknown:
            raise InputError(
                f"{self.name}: unknown parameter(s) {unknown}; known: {sorted(known)}",
                key=(unknown[0],),
            )
        resolved = {}
        for p in self.parameters:
            value = values.get(p.name)
            if value is not None:
                resolved[p.name] = p.check(value, self.name)
            elif p.required:
                what = f": {p.description}" if p.description else ""
                raise InputError(
                    f"{self.name}: parameter {p.name!r} is required{what}", key=(p.name,)
                )
            else:
                resolved[p.name] = p.default
        return resolved


# -- what each descriptor's callables take and return -------------------------------------
# vsurgery calls them with the positional arguments shown and the descriptor's resolved
# parameters (or a material's constants, an importer's options) as keywords; the trailing
# ``*args: Any, **parameters: Any`` lets a type checker accept any such keywords, as the
# parameters are declared at run time.
class NameBone(Protocol):
    """Return the bone's name that `spelling` means (a file's stem, a label: ``Lunate_R``,
    ``os_capitatum``, ``MC3``), or None when it names none of the region's bones."""

    def __call__(self, spelling: str, /) -> str | None: ...


class KindOfJoint(Protocol):
    """Return the kind of the joint between bones `a` and `b` (``radiocarpal``,
    ``midcarpal``), or ``other``."""

    def __call__(self, a: str, b: str, /) -> str: ...


class ReadFrame(Protocol):
    """Return the anatomical frame that the bones' centres of volume `centroids` (3,) mm
    and long axes `long_axes` (3,) (unit, any sign; the region's `long_bones` present) say,
    by bone name; `side` overrides the side read from them. Raise `AnatomyError` when the
    bones present cannot tell a direction, or contradict `side`."""

    def __call__(
        self,
        centroids: Mapping[str, np.ndarray],
        long_axes: Mapping[str, np.ndarray],
        /,
        side: Side | None = None,
    ) -> AnatomicalFrame: ...


class LoadAnatomy(Protocol):
    """Read `source` (a path, or a shipped name such as ``wrist``) into an `Anatomy`, with
    the importer's own `options` (``units``, ``side``, ``labels``, ...)."""

    def __call__(self, source: str | Path, /, *args: Any, **options: Any) -> Anatomy: ...


class AcceptsSource(Protocol):
    """Say whether the importer reads `source`, cheaply (by its name or suffix)."""

    def __call__(self, source: str, /) -> bool: ...


class RecordedRegion(Protocol):
    """Return the name of the region `source` says its bones are of (a folder that
    ``vsurgery anatomy import`` wrote records it), or None when it says none."""

    def __call__(self, source: str, /) -> str | None: ...


class PlaceImplant(Protocol):
    """Propose the family's default placement on `construct`."""

    def __call__(self, construct: Construct, /, *args: Any, **parameters: Any) -> Placement: ...


class BuildImplant(Protocol):
    """Build the plate, screws and reamers at `placement` on `construct`."""

    def __call__(
        self, construct: Construct, placement: Placement, /, *args: Any, **parameters: Any
    ) -> Implant: ...


class LigamentForce(Protocol):
    """Return the force (n,) N, positive in tension, at elongations `stretch_mm` (n,) mm
    beyond the slack length."""

    def __call__(self, stretch_mm: np.ndarray, /, *args: Any, **parameters: Any) -> np.ndarray: ...


class PlaceLigaments(Protocol):
    """Return the region's ligaments with their insertion areas on `anatomy`'s bones."""

    def __call__(self, anatomy: Anatomy, /) -> Sequence[Ligament]: ...


class PoseConstruct(Protocol):
    """Return the rigid motions (4, 4) by bone name that put `construct` in the task's pose
    (bones left out stay where they are); everything a bone carries moves with it."""

    def __call__(
        self, construct: Construct, /, *args: Any, **parameters: Any
    ) -> Mapping[str, np.ndarray]: ...


class ApplyLoadCase(Protocol):
    """Add the task's boundary conditions and loads through `builder`
    (`vsurgery.model.builder.ModelBuilder`), which names bones, landmarks, axes and
    surface patches of the posed construct, never node numbers."""

    def __call__(self, builder: ModelBuilder, /, *args: Any, **parameters: Any) -> None: ...


class TreatJoint(Protocol):
    """Return how `joint` of `construct` is modelled (one of
    `vsurgery.model.joints.TREATMENTS`), or None for the default."""

    def __call__(
        self, joint: Joint, construct: Construct, /, *args: Any, **parameters: Any
    ) -> str | None: ...


class AddJointParts(Protocol):
    """Add what the region's anatomy needs beyond its joints' treatments (ligaments as
    rigid connectors, springs where a bone was excised) through `builder`; return what
    model.json should say of them."""

    def __call__(self, builder: ModelBuilder, /, *args: Any, **parameters: Any) -> Any: ...


class CheckConstants(Protocol):
    """Raise `InputError` unless the constants (by parameter name) are admissible."""

    def __call__(self, *args: Any, **constants: Any) -> None: ...


class CheckStep(Protocol):
    """Raise `InputError` if the step cannot be done with these resolved parameters (a
    bone relative to itself, an implant's own parameters), before any step of a plan runs;
    the error's `key` names the parameter (``("parameters", "diameter")``)."""

    def __call__(self, *args: Any, **parameters: Any) -> None: ...


class ApplyStep(Protocol):
    """Return the construct after the step (and record what the step did on it)."""

    def __call__(self, construct: Construct, /, *args: Any, **parameters: Any) -> Construct: ...


class Solve(Protocol):
    """Solve `model` and return its `Solution`, the model's material models looked up in
    `registry`. A back end may take options of its own as further keywords."""

    def __call__(self, model: FEModel, /, *, registry: Registry) -> Solution: ...


class Unavailable(Protocol):
    """Return None when the back end can run here, else what is missing and how to get it."""

    def __call__(self) -> str | None: ...


class Version(Protocol):
    """Return the back end's version as its program reports it."""

    def __call__(self) -> str: ...


class WriteReport(Protocol):
    """Write the output's files into `out_dir` from `results` (what results.json holds) and
    return their paths."""

    def __call__(self, results: Mapping[str, Any], out_dir: Path, /) -> Sequence[Path]: ...


def _accepts_nothing(source: str, /) -> bool:
    return False


def _records_no_region(source: str, /) -> str | None:
    return None


def _other_joint(a: str, b: str, /) -> str:
    return "other"


def _admits_any(**values: Any) -> None:
    return None


def _runs_anywhere() -> str | None:
    return None


def _unknown_version() -> str:
    return "unknown"


# -- the descriptors -----------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class Region(Descriptor):
    """An anatomical region (the wrist, a knee): which bones and joints it has, and how the
    core reads them. An `Anatomy` carries the region it was imported as (its `region`),
    and every region-specific decision of the core is read from it.

    bones : every bone's name, in the order an anatomy lists its bones and a joint names
        its two (proximal to distal, say); bones not listed follow, as given
    name_bone : the bone's name a spelling means (`NameBone`); the built-in importers name
        files and labels with it. None: a spelling names the bone it spells, lower case
    long_bones : bones whose long axis is a landmark (`vsurgery.anatomy.landmarks`), and
        whose axes `frame` is given; `shaft_bones` among them take their shaft's axis
        (a wide end would tilt the principal axis)
    frame : reads the anatomical frame from the bones (`ReadFrame`); None, or too few
        bones: the importer gives the frame, else distal +z, radial +x, dorsal +y is assumed
    joint_kind : the kind of a joint between two bones (`KindOfJoint`), which its
        cartilage and pictures go by; ``other`` for every joint by default
    cartilage_joints : the joint kinds that carry articular cartilage; `thick_cartilage_joints`
        among them take the thicker of a `CartilageSpec`'s two thicknesses
    extension_pivot : (fixed bone, moving bone): the joint about whose moving surface the
        distal bones turn when the impingement check extends them; None: no such check
    colours : RGB in [0, 1] by bone name, for pictures; other bones are drawn pale
    """

    bones: tuple[str, ...] = ()
    name_bone: NameBone | None = field(repr=False, default=None)
    long_bones: tuple[str, ...] = ()
    shaft_bones: tuple[str, ...] = ()
    frame: ReadFrame | None = field(repr=False, default=None)
    joint_kind: KindOfJoint = field(repr=False, default=_other_joint)
    cartilage_joints: tuple[str, ...] = ()
    thick_cartilage_joints: tuple[str, ...] = ()
    extension_pivot: tuple[str, str] | None = None
    colours: Mapping[str, tuple[float, float, float]] = field(default_factory=dict)

    def order(self, bone: str) -> int:
        """Return `bone`'s place in `bones` (past the end for a bone not listed)."""
        return self.bones.index(bone) if bone in self.bones else len(self.bones)


@dataclass(frozen=True, kw_only=True)
class Importer(Descriptor):
    """Reads segmented bones into an `Anatomy`.

    `load(source, **options)` returns the anatomy. `accepts(source)` says whether this
    importer reads `source` (a path or a shipped name), so that ``vsurgery anatomy import
    SOURCE`` can pick the importer without being told.

    An importer that names the bones of any region (a folder of files, a label map) sets
    `uses_region`: `load_anatomy` then passes it ``region=``, the `Region` asked for (else
    the one `recorded_region(source)` names, else the registry's default one,
    `Registry.default_region`; None when none is installed), to name the bones with and to
    hand to `vsurgery.anatomy.checks.checked_anatomy`.
    """

    load: LoadAnatomy = field(repr=False)
    accepts: AcceptsSource = field(repr=False, default=_accepts_nothing)
    uses_region: bool = False
    recorded_region: RecordedRegion = field(repr=False, default=_records_no_region)


@dataclass(frozen=True, kw_only=True)
class ImplantFamily(Parametrised):
    """A parametric implant: its plate, its screws and a default placement on an anatomy.

    `place(construct, **parameters)` proposes the default
    `vsurgery.surgery.state.implant.Placement` from the construct's landmarks and surfaces: plate
    origin and orientation, and each screw's angulation within its hole's cone. The user may
    override any of it. A family without `place` (None) must be given its whole placement (origin,
    normal, long axis).

    `build(construct, placement, **parameters)` returns the
    `vsurgery.surgery.state.implant.Implant` at that placement: the plate as a closed solid, the
    screws (head point, axis, diameter, length, head geometry, the bones each must hold, the hole's
    cone), and the bone work the implant needs (reamers; the drill holes follow from the screws). A
    screw whose length the placement does not fix gets one that ends a set margin short of the far
    cortex.
    """

    build: BuildImplant = field(repr=False)
    place: PlaceImplant | None = field(repr=False, default=None)


@dataclass(frozen=True, kw_only=True)
class LigamentModel(Parametrised):
    """A ligament's constitutive law: `force(stretch_mm, **parameters)` in N.

    `stretch_mm` is the elongation beyond the slack length, (n,) float, mm; the returned
    force is (n,) float, N, positive in tension.
    """

    force: LigamentForce = field(repr=False)


@dataclass(frozen=True, kw_only=True)
class LigamentSet(Descriptor):
    """The ligaments of one anatomical region: `ligaments(anatomy)` returns them
    (`vsurgery.surgery.state.ligaments.Ligament`) with their insertion areas on both bones,
    stiffness and the name of their `LigamentModel`."""

    region: str = ""
    ligaments: PlaceLigaments = field(repr=False)


@dataclass(frozen=True, kw_only=True)
class LoadCase(Parametrised):
    """A task the construct must bear.

    `pose(construct, **parameters)` (optional) returns a rigid motion (4, 4) per bone that
    puts the construct in the task's pose (the wrist extended 30 deg for a push-up);
    the bones are meshed where the surgery left them and then moved, so a pose costs no
    meshing. `apply(builder, **parameters)` then adds the boundary conditions and loads
    through the model builder of the posed construct (`vsurgery.model.builder`): by bone,
    landmark, axis and surface patch. A load on a bone the construct lacks, an unknown
    landmark or a parameter out of range is a clear error.
    """

    apply: ApplyLoadCase = field(repr=False)
    pose: PoseConstruct | None = field(repr=False, default=None)


@dataclass(frozen=True, kw_only=True)
class JointModel(Parametrised):
    """How the joints of an anatomical `region` are modelled in an FE model.

    `treat(joint, construct, **parameters)` returns a joint's treatment (``contact``,
    ``tie``, ``fused``, ``springs``, ``none``; `vsurgery.model.joints`) or None for the
    default (contact between cartilage layers of a joint that moves, a tie across a fused
    one). `extras(builder, **parameters)` (optional) adds what the anatomy needs besides
    (the wrist's TFCC springs, its collateral ligaments as rigid connectors, springs in
    the space of an excised scaphoid). A model whose anatomy's ``region`` metadata is
    `region` uses it unless told otherwise.

    `load_shares` names the groups a solution is read in (`vsurgery.report.evaluation`):
    group -> member -> its sources, each a bone pair ``("radius", "lunate")`` (the joint's
    force on the second bone) or a boundary node set (its reaction); `literature` gives,
    per group, the published shares (percent) to compare with, each alternative applying
    when its members are those present (the healthy wrist's, say).
    """

    region: str
    treat: TreatJoint = field(repr=False)
    extras: AddJointParts | None = field(repr=False, default=None)
    load_shares: Mapping[str, Mapping[str, tuple[Any, ...]]] = field(default_factory=dict)
    literature: Mapping[str, Sequence[Mapping[str, float]]] = field(default_factory=dict)


@dataclass(frozen=True, kw_only=True)
class MaterialModel(Parametrised):
    """A constitutive model of a solid (linear elastic, neo-Hookean).

    `parameters` are its constants, each required (a `vsurgery.fe.model.Material` names
    the model and gives them); `check(**constants)` raises `InputError` when they are not
    physically admissible (for example nu >= 0.5 for a compressible solid).

    `deck_keyword` is the Abaqus/CalculiX keyword line that introduces the model in a deck
    (``*ELASTIC``, ``*HYPERELASTIC, MOONEY-RIVLIN``), its data line the constants in the
    order of `parameters`: the CalculiX back end evaluates any model that has one. None: no
    deck can hold it. A solver that cannot evaluate a model refuses it, naming the material,
    the model and itself.
    """

    check: CheckConstants = field(repr=False, default=_admits_any)
    deck_keyword: str | None = None


@dataclass(frozen=True, kw_only=True)
class SurgicalStep(Parametrised):
    """A surgical step: `apply(construct, **parameters)` returns the construct after it.

    `check(**parameters)` refuses, before a plan's first step runs, what the declared
    parameters alone cannot (a bone realigned relative to itself); by default it admits
    all. A step that looks up other plugins (``place_implant`` finds its implant family)
    sets `uses_registry`; the plan then also passes ``registry=`` (a `Registry`) to both.
    """

    apply: ApplyStep = field(repr=False)
    check: CheckStep = field(repr=False, default=_admits_any)
    uses_registry: bool = False


@dataclass(frozen=True, kw_only=True)
class Solver(Descriptor):
    """A solver back end: `solve(model, registry=registry, **options)` returns a `Solution`.

    `available()` returns None when the back end can run here, else a sentence saying what
    is missing and how to install it; `version()` the version it reports.
    """

    solve: Solve = field(repr=False)
    available: Unavailable = field(repr=False, default=_runs_anywhere)
    version: Version = field(repr=False, default=_unknown_version)


@dataclass(frozen=True, kw_only=True)
class Reporter(Descriptor):
    """An output of a run or a study: `write(results, out_dir)` writes files and returns
    their paths."""

    write: WriteReport = field(repr=False)


@dataclass(frozen=True, kw_only=True)
class StudyFile(Descriptor):
    """A study a plugin ships: the TOML file at `path` (`vsurgery.study.spec`), run by its
    name (``vsurgery run fca``) and copied for editing (``vsurgery init fca DIR``) with the
    files of its folder (its plans)."""

    path: Path

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "path", Path(self.path))


#: The registration hooks and the one descriptor type each yields, in the order `vsurgery
#: plugins` lists them.
HOOK_TYPES: dict[str, type[Descriptor]] = {
    "vsurgery_regions": Region,
    "vsurgery_importers": Importer,
    "vsurgery_implants": ImplantFamily,
    "vsurgery_ligament_models": LigamentModel,
    "vsurgery_ligament_sets": LigamentSet,
    "vsurgery_load_cases": LoadCase,
    "vsurgery_joint_models": JointModel,
    "vsurgery_materials": MaterialModel,
    "vsurgery_steps": SurgicalStep,
    "vsurgery_solvers": Solver,
    "vsurgery_reporters": Reporter,
    "vsurgery_studies": StudyFile,
}
