"""Every hook a vsurgery plugin can implement.

A plugin is a module (or any object) with functions decorated by `vsurgery.hookimpl` and
named as the specs below. Built-in plugins are registered from
`vsurgery.plugins.manager.BUILTIN_PLUGINS`; a third-party distribution registers its module
through the entry-point group ``vsurgery``::

    [project.entry-points.vsurgery]
    my-plates = "my_plates"

Registration hooks take no arguments and yield descriptors (`vsurgery.plugins.types`), one
descriptor type a hook. The registry calls each through pluggy (``pm.hook.<name>()``) once,
when the pipeline first asks for a name of that kind, so hook wrappers and ``tryfirst`` /
``trylast`` apply. They must be cheap and must not read files or import heavy modules at the
top of the plugin: hand the descriptor a `vsurgery.lazy.lazy` callable instead, which
imports its module on first use.
"""

from __future__ import annotations

from collections.abc import Iterable

import pluggy

from vsurgery.plugins.types import (
    ImplantFamily,
    Importer,
    JointModel,
    LigamentModel,
    LigamentSet,
    LoadCase,
    MaterialModel,
    Region,
    Reporter,
    Solver,
    StudyFile,
    SurgicalStep,
)

PROJECT = "vsurgery"
hookspec = pluggy.HookspecMarker(PROJECT)


@hookspec
def vsurgery_regions() -> Iterable[Region]:
    """Yield the anatomical regions (their bones and joints) this plugin provides.

    Called when an anatomy is imported: the importer builds it as one `Region` (the
    wrist's importer as the wrist; a folder of surfaces or a label map as the region asked
    for, else the first installed), and everything the core decides by bone or joint, it
    reads from that region: the bones' order and spellings, which are long bones, how the
    anatomical frame is read, the kind of each joint and which kinds carry cartilage, the
    joint the impingement check extends about, the bones' colours in pictures.

    Example::

        @vsurgery.hookimpl
        def vsurgery_regions():
            yield Region(name="knee", description="femur, tibia, patella, fibula",
                         bones=("femur", "patella", "tibia", "fibula"),
                         long_bones=("femur", "tibia", "fibula"),
                         joint_kind=lambda a, b: "tibiofemoral"
                         if {a, b} == {"femur", "tibia"} else "other",
                         cartilage_joints=("tibiofemoral",))
    """


@hookspec
def vsurgery_importers() -> Iterable[Importer]:
    """Yield the segmentation importers this plugin provides.

    Called when an anatomy is loaded (``vsurgery anatomy import SOURCE``, `load_anatomy`).
    Each `Importer` reads a source (a folder, a label-map file, a shipped name) into an
    `Anatomy` and says whether it accepts a given source.

    Example::

        @vsurgery.hookimpl
        def vsurgery_importers():
            yield Importer(name="my-ply-folder", description="one PLY per bone",
                           load=load_ply_folder, accepts=lambda s: s.endswith("/ply"))
    """


@hookspec
def vsurgery_implants() -> Iterable[ImplantFamily]:
    """Yield the implant families this plugin provides.

    Called when a plan places an implant (``place_implant(name, **params)``) or when the
    implants are listed. Each `ImplantFamily` declares its parameters (units, defaults,
    ranges) and builds the placed plate and screws on an anatomy.

    Example::

        @vsurgery.hookimpl
        def vsurgery_implants():
            yield ImplantFamily(name="dorsal-spider", description="circular FCA plate",
                                parameters=(Parameter(name="diameter", default=26.0,
                                                      unit="mm", minimum=18.0),),
                                build=build_spider_plate)
    """


@hookspec
def vsurgery_ligament_models() -> Iterable[LigamentModel]:
    """Yield the ligament constitutive models (force against elongation) this plugin provides.

    Called when the FE model of a construct turns its ligaments into springs: each
    ligament names its model (`vsurgery.surgery.state.ligaments.Ligament.model`). A
    `LigamentModel` gives the force of one spring from its stretch (tension-only linear,
    with a toe region, ...).

    Example::

        @vsurgery.hookimpl
        def vsurgery_ligament_models():
            yield LigamentModel(name="tension-only-linear", description="f = k max(0, s)",
                                parameters=(Parameter(name="stiffness", default=100.0,
                                                      unit="N/mm", minimum=0.0),),
                                force=lambda s, stiffness: stiffness * np.maximum(s, 0))
    """


@hookspec
def vsurgery_ligament_sets() -> Iterable[LigamentSet]:
    """Yield the ligament sets (the ligaments of a region) this plugin provides.

    Called when a plan attaches its ligaments before the first step (the plan's
    ``ligaments = NAME``). A `LigamentSet` places the ligaments of a region on an anatomy:
    insertion areas on both bones, stiffness, and the name of each one's `LigamentModel`.

    Example::

        @vsurgery.hookimpl
        def vsurgery_ligament_sets():
            yield LigamentSet(name="wrist-carpal", description="carpal ligaments",
                              region="wrist",
                              ligaments=lazy("vsurgery_wrist.ligaments:wrist_ligaments"))
    """


@hookspec
def vsurgery_load_cases() -> Iterable[LoadCase]:
    """Yield the load cases (tasks) this plugin provides.

    Called when the FE model of a construct is built under a named load case
    (``vsurgery model SOURCE --load-case NAME``, `vsurgery.model.build.build_model`). Each
    `LoadCase` may pose the construct (a rigid motion per bone) and then adds its boundary
    conditions and loads through the model builder, by bone, landmark, axis and patch.

    Example::

        @vsurgery.hookimpl
        def vsurgery_load_cases():
            yield LoadCase(name="key-pinch", description="key pinch, wrist neutral",
                           parameters=(Parameter(name="force", default=50.0, unit="N",
                                                 minimum=0.0),),
                           apply=apply_key_pinch)

        def apply_key_pinch(builder, force):
            builder.fix(builder.end_nodes("radius", "proximal", 3.0))
            mc2 = builder.end_nodes("mc2", "distal", 5.0)
            builder.force("mc2-pinch", mc2, -force * builder.axis("mc2"))
    """


@hookspec
def vsurgery_joint_models() -> Iterable[JointModel]:
    """Yield the joint models (how the joints of a region are modelled) this plugin provides.

    Called when the FE model of a construct is built: the joint model of the anatomy's
    region says which joints are in contact, tied, fused or springs, and adds what the
    anatomy needs besides (rigid connectors, springs where a bone was excised).

    Example::

        @vsurgery.hookimpl
        def vsurgery_joint_models():
            yield JointModel(name="knee-joints", description="tibiofemoral contact",
                             region="knee", treat=lambda joint, construct: None)
    """


@hookspec
def vsurgery_materials() -> Iterable[MaterialModel]:
    """Yield the constitutive models of solids this plugin provides.

    Called when a solver (or the model builder) looks up the model each material of an FE
    model names (`vsurgery.fe.materials.material_models`). Each `MaterialModel` declares its
    constants with units, checks that they are admissible, and says how a deck writes it
    (`deck_keyword`): the CalculiX back end evaluates any model with a keyword, the embedded
    solver its own two, and a solver refuses a model it cannot evaluate by name.

    Example::

        @vsurgery.hookimpl
        def vsurgery_materials():
            yield MaterialModel(name="linear-elastic", description="isotropic Hooke's law",
                                parameters=(Parameter(name="E", required=True, unit="MPa",
                                                      minimum=0.0),
                                            Parameter(name="nu", required=True,
                                                      minimum=-1.0, maximum=0.5)),
                                check=check_linear_elastic, deck_keyword="*ELASTIC")
    """


@hookspec
def vsurgery_steps() -> Iterable[SurgicalStep]:
    """Yield the surgical steps this plugin provides.

    Called when a `SurgicalPlan` runs a step by name (from Python or a plan TOML file). Each
    `SurgicalStep` is a pure function from one construct to the next, recording what it did.

    Example::

        @vsurgery.hookimpl
        def vsurgery_steps():
            yield SurgicalStep(name="excise", description="remove a bone",
                               parameters=(Parameter(name="bone", type=str,
                                                     required=True),),
                               apply=excise)
    """


@hookspec
def vsurgery_solvers() -> Iterable[Solver]:
    """Yield the FE solver back ends this plugin provides.

    Called when a model is solved (``vsurgery solve --solver NAME``). Each `Solver` solves a
    solver-neutral `FEModel` into a `Solution` and says whether it can run on this machine.

    Example::

        @vsurgery.hookimpl
        def vsurgery_solvers():
            yield Solver(name="calculix", description="CalculiX ccx as a subprocess",
                         solve=solve_with_ccx, available=find_ccx_or_say_why)
    """


@hookspec
def vsurgery_reporters() -> Iterable[Reporter]:
    """Yield the outputs (reporters) this plugin provides.

    Called when a run or a study writes its results. Each `Reporter` writes files (JSON,
    VTU, PNG, HTML) into the output folder and returns their paths.

    Example::

        @vsurgery.hookimpl
        def vsurgery_reporters():
            yield Reporter(name="results-json", description="every number in results.json",
                           write=write_results_json)
    """


@hookspec
def vsurgery_studies() -> Iterable[StudyFile]:
    """Yield the studies this plugin ships.

    Called when a study is run or copied by name (``vsurgery run NAME``, ``vsurgery init
    NAME DIR``). Each `StudyFile` names a study TOML file; the plans it refers to are
    found relative to it.

    Example::

        @vsurgery.hookimpl
        def vsurgery_studies():
            yield StudyFile(name="fca", description="four-corner arthrodesis, two plates",
                            path=Path(__file__).parent / "studies" / "fca.toml")
    """
