"""The wrist FE model, built from the shipped wrist and the study's constructs at a coarse
mesh (`COARSE_MODEL`), checked against what the reference study says it must hold."""

from __future__ import annotations

import json
import os
from dataclasses import replace

import numpy as np
import pytest

from vsurgery.cli import main
from vsurgery.errors import InputError, ModelError, UnknownNameError
from vsurgery.fe.deck import write_deck
from vsurgery.geometry.collision import signed_distance
from vsurgery.model.build import ModelSettings, build_model
from vsurgery.model.summary import model_summary
from vsurgery.plugins.manager import get_plugin_manager
from vsurgery.plugins.registry import Registry
from vsurgery.report.evaluation import equilibrium_error, screw_sections
from vsurgery.solvers import calculix
from vsurgery.solvers.solution import Solution
from vsurgery.surgery.state.ligaments import GRAZE_MM


@pytest.fixture(scope="module")
def healthy_push_up(coarse_model, healthy_construct):
    return coarse_model(healthy_construct, "push-up")


@pytest.fixture(scope="module")
def dorsal_push_up(coarse_model, fca_constructs):
    return coarse_model(fca_constructs["dorsal"], "push-up")


def test_every_bone_is_meshed_in_two_regions_named_after_it(healthy_push_up):
    model = healthy_push_up.model
    blocks = {b.name: b for b in model.blocks}
    for bone in healthy_push_up.builder.bones:
        assert f"{bone}-cortical" in blocks
        assert blocks[f"{bone}-cortical"].element == "C3D10"
    # The pisiform is nowhere thicker than twice the 2.6 mm cortex: all cortical.
    assert "pisiform-cancellous" not in blocks and "lunate-cancellous" in blocks
    assert blocks["lunate-cartilage-radius"].element == "C3D15"
    assert model.block_material("lunate-cortical").constants == {"E": 18000.0, "nu": 0.2}
    assert model.block_material("lunate-cancellous").constants == {"E": 300.0, "nu": 0.25}
    # Table 1 of the study, not its Eq. 1 (see vsurgery.model.materials).
    assert model.block_material("lunate-cartilage-radius").constants == {"C10": 0.28, "D1": 0.15}


def test_the_summary_accounts_for_every_part_and_interaction(healthy_push_up):
    summary = model_summary(healthy_push_up)
    parts = summary["parts"]
    for bone in healthy_push_up.builder.bones:
        part = parts[bone]
        # A 0.4 mm envelope on bones of 350 to 13 600 mm^3: within 7% (1% at the study's
        # settings: test_the_study_mesh_keeps_volume_and_cortex below). fTetWild meshes on
        # all threads and its meshes differ from run to run: the pisiform (the smallest)
        # came out at 6.3% in one fresh clone, under 6% in others.
        assert abs(part["volume_error"]) < 0.07, bone
        assert all(r["invalid"] == 0 for r in part["regions"].values())
    assert parts["pisiform"]["all_cortical"] and parts["pisiform"]["cortical_share"] == 1.0
    assert "radius-lunate-contact" in summary["contact_pairs"]
    assert summary["contact_pairs"]["radius-lunate-contact"]["friction"] == 0.02
    assert (
        summary["joints"]["capitate-mc3"] == "tie" and summary["joints"]["ulna-lunate"] == "none"
    )
    assert {"TFCC-lunate-1", "RSC-1", "LRL"} <= set(summary["springs"])
    assert {"CMC-mc3-capitate", "RCL"} <= set(summary["rigid_connectors"])


def test_no_spring_runs_through_bone(healthy_push_up, dorsal_push_up):
    for built in (healthy_push_up, dorsal_push_up):
        springs = model_summary(built)["springs"]
        worst = max(springs.items(), key=lambda item: item[1]["max_in_bone_mm"])
        assert worst[1]["max_in_bone_mm"] <= GRAZE_MM, worst
    # The DIC-Td, whose straight spring would cross the reamed capitate by 3.6 mm (the
    # construct's check says so, for information), is laid over it in the model.
    [dic] = [
        r for r in model_summary(dorsal_push_up)["ligaments"] if r["abbreviation"] == "DIC-Td"
    ]
    assert "capitate" in dic["wraps_over"]


def test_springs_carry_nothing_when_slack_and_pull_or_push_as_they_should(healthy_push_up):
    kinds = {name: r["kind"] for name, r in model_summary(healthy_push_up)["springs"].items()}
    for springs in healthy_push_up.model.springs:
        assert springs.force_at(np.array([0.0]))[0] == 0.0, springs.name
        pulled, pushed = springs.force_at(np.array([0.5, -0.5]))
        if kinds[springs.name].startswith("compression-only"):  # cartilage: the TFCC, STT
            assert pulled == 0.0 and pushed < 0.0
        else:  # ligaments: tension only
            assert pulled > 0.0 and pushed == 0.0, springs.name


#: The constrained modulus of Table 1's cartilage, K + 4 mu / 3 = 2 / D1 + 8 C10 / 3, MPa.
CONSTRAINED_MODULUS = 2 / 0.15 + 8 * 0.28 / 3


def test_the_scaphotrapezial_joints_stand_on_springs_of_their_cartilage(healthy_push_up):
    """The scaphoid's joints with the trapezium and trapezoid are carried by compression
    springs, not a meshed layer: each spring M A / gap, so the set's stiffness lies between
    M A over its longest and over its shortest spring (A its patch area), not E A."""
    summary = model_summary(healthy_push_up)
    nodes = healthy_push_up.model.nodes
    layers = {r["name"] for r in summary["cartilage"]}
    for joint in ("scaphoid-trapezium", "scaphoid-trapezoid"):
        assert summary["joints"][joint] == "springs"
        other = joint.split("-")[1]
        assert not {f"scaphoid-cartilage-{other}", f"{other}-cartilage-scaphoid"} & layers
        records = {n: r for n, r in summary["springs"].items() if r.get("joint") == joint}
        assert records
        for record in records.values():
            assert record["modulus_MPa"] == pytest.approx(CONSTRAINED_MODULUS)
        area = sum(r["area_mm2"] for r in records.values())
        stiffness = sum(r["stiffness_N_per_mm"] for r in records.values())
        sets = [s for s in healthy_push_up.model.springs if s.name in records]
        length = np.concatenate(
            [np.linalg.norm(nodes[s.nodes[:, 1]] - nodes[s.nodes[:, 0]], axis=1) for s in sets]
        )
        assert CONSTRAINED_MODULUS * area / length.max() <= stiffness, joint
        assert stiffness <= CONSTRAINED_MODULUS * area / length.min(), joint


def test_a_ligament_spring_set_shares_the_ligament_stiffness(healthy_push_up):
    # LRL runs straight: its springs in parallel give its 100 N/mm (wrist plugin's table).
    [lrl] = [s for s in healthy_push_up.model.springs if s.name == "LRL"]
    stiffness = (
        len(lrl) * (lrl.force_at(np.array([1.0]))[0] - lrl.force_at(np.array([0.5]))[0]) / 0.5
    )
    assert stiffness == pytest.approx(100.0, rel=1e-9)


def test_push_up_loads_the_palmar_lunate_and_triquetrum_toward_dorsal(healthy_push_up):
    built = healthy_push_up
    step = built.model.steps[0]
    resultant = np.sum([load.forces.sum(axis=0) for load in step.loads], axis=0)
    dorsal = built.builder.pose["lunate"][:3, :3] @ built.builder.frame.dorsal
    # 100 N on each (Faudot et al.), toward the carpus's dorsal side in 30 deg extension.
    assert np.allclose(resultant, 200.0 * dorsal, atol=0.1)
    assert np.degrees(np.arccos(dorsal @ built.builder.frame.dorsal)) == pytest.approx(30.0)
    fixed = {b.nodes for b in step.boundaries}
    assert fixed == {"radius-proximal-end", "ulna-proximal-end"}


def test_a_push_up_with_guided_metacarpals_holds_the_hand_as_the_grip_does(
    coarse_model, healthy_construct
):
    # The hand resting on the chair: each metacarpal's distal end slides along its long
    # axis, turned with the wrist into 30 deg extension; the loads are the study's.
    built = coarse_model(healthy_construct, "push-up", metacarpals="guided")
    step = built.model.steps[0]
    resultant = np.sum([load.forces.sum(axis=0) for load in step.loads], axis=0)
    assert np.linalg.norm(resultant) == pytest.approx(200.0, abs=0.1)
    sliding = {t.nodes: t for t in built.model.transforms}
    for mc in ("mc1", "mc2", "mc3", "mc4", "mc5"):
        frame = sliding[f"{mc}-distal-end"]
        turned = built.builder.pose[mc][:3, :3] @ healthy_construct.landmarks(mc).long_axis
        assert np.allclose(frame.axes[0], turned / np.linalg.norm(turned), atol=1e-9)
    held = {b.nodes for b in step.boundaries}
    assert held == {"radius-proximal-end", "ulna-proximal-end"} | {
        f"mc{k}-distal-end" for k in range(1, 6)
    }
    with pytest.raises(InputError, match="metacarpals"):
        coarse_model(healthy_construct, "push-up", metacarpals="held")


def test_max_grip_pushes_each_metacarpal_along_its_axis_which_it_slides_on(
    coarse_model, healthy_construct
):
    built = coarse_model(healthy_construct, "max-grip")
    model, builder = built.model, built.builder
    step = model.steps[0]
    # the study's table, already halved for post-operative strength loss
    table = {"mc1": 112.8, "mc2": 60.2, "mc3": 53.2, "mc4": 44.0, "mc5": 38.7}
    frames = {t.nodes: t.axes for t in model.transforms}
    for mc, magnitude in table.items():
        [load] = [x for x in step.loads if x.name == f"{mc}-grip"]
        resultant = load.forces.sum(axis=0)
        assert np.linalg.norm(resultant) == pytest.approx(magnitude, abs=0.1)
        axis = builder.axis(mc)
        assert resultant @ axis == pytest.approx(-magnitude, abs=0.1)  # toward the carpus
        # its loaded end is free along that axis alone
        end = [name for name in frames if name.startswith(mc)]
        assert len(end) == 1
        np.testing.assert_allclose(frames[end[0]][0], axis, atol=1e-12)
        held = {b.axes for b in step.boundaries if b.nodes == end[0]}
        assert held == {(1, 2)}
    assert {"radius-proximal-end", "ulna-proximal-end"} <= {b.nodes for b in step.boundaries}
    assert write_deck(model).count("*TRANSFORM, NSET=") == 5


def test_a_load_scale_scales_every_force_and_nothing_else(
    coarse_model, coarse_settings, healthy_construct
):
    full = coarse_model(healthy_construct, "max-grip")
    registry = Registry(get_plugin_manager(autoload=True))
    settings = replace(coarse_settings, load_scale=0.1)
    tenth = build_model(healthy_construct, registry, "max-grip", None, settings)
    step, scaled = full.model.steps[0], tenth.model.steps[0]
    assert [x.name for x in scaled.loads] == [x.name for x in step.loads]
    for load, less in zip(step.loads, scaled.loads, strict=True):
        np.testing.assert_array_equal(less.nodes, load.nodes)
        np.testing.assert_allclose(less.forces, 0.1 * load.forces, rtol=1e-12)
    # the first metacarpal's 112.8 N (the study's table, halved) becomes 11.28 N
    [mc1] = [x for x in scaled.loads if x.name == "mc1-grip"]
    assert np.linalg.norm(mc1.forces.sum(axis=0)) == pytest.approx(11.28, abs=0.01)
    assert scaled.boundaries == step.boundaries
    assert tenth.model.n_nodes == full.model.n_nodes
    assert model_summary(tenth)["settings"]["load_scale"] == 0.1
    with pytest.raises(InputError, match="load scale 0: expected more than 0 and at most 10"):
        replace(coarse_settings, load_scale=0)


def test_the_scaphotrapezial_joints_can_be_modelled_in_contact(
    coarse_settings, healthy_construct, healthy_push_up
):
    registry = Registry(get_plugin_manager(autoload=True))
    settings = replace(coarse_settings, joint_parameters={"scaphotrapezial": "contact"})
    built = build_model(healthy_construct, registry, "push-up", None, settings)
    summary, default = model_summary(built), model_summary(healthy_push_up)
    for joint in ("scaphoid-trapezium", "scaphoid-trapezoid"):
        assert default["joints"][joint] == "springs" and summary["joints"][joint] == "contact"
        groups = {spring.get("group") for spring in default["springs"].values()}
        assert f"{joint}-springs" in groups
        assert not any(s.get("joint") == joint for s in summary["springs"].values())
    blocks = {b.name for b in built.model.blocks}
    assert {"scaphoid-cartilage-trapezium", "trapezium-cartilage-scaphoid"} <= blocks
    assert "scaphoid-trapezium-contact" in summary["contact_pairs"]
    assert summary["settings"]["joint_parameters"] == {"scaphotrapezial": "contact"}
    wrong = replace(coarse_settings, joint_parameters={"scaphotrapezial": "glued"})
    with pytest.raises(InputError, match=r"'scaphotrapezial' is 'glued'; expected one of"):
        build_model(healthy_construct, registry, "push-up", None, wrong)
    none = replace(coarse_settings, joint_model="none", joint_parameters={"a": 1})
    with pytest.raises(InputError, match=r"joint parameters \['a'\] given, but the model has no"):
        build_model(healthy_construct, registry, "push-up", None, none)


def test_after_fca_the_scaphoid_ligaments_are_gone_and_rsc_and_lrl_stay(dorsal_push_up):
    names = {s.name for s in dorsal_push_up.model.springs}
    scaphoid_ligaments = {"RSL", "SLIL-d", "SLIL-p", "STT", "SC"}
    assert not {n for n in names if n.split("-")[0] in scaphoid_ligaments}
    assert any(n.startswith("RSC") for n in names) and "LRL" in names


def test_the_scaphoid_springs_replace_its_cartilage(dorsal_push_up, fca_constructs):
    construct = fca_constructs["dorsal"]
    springs = {s.name: s for s in dorsal_push_up.model.springs}
    total = 0.0
    for bone in ("trapezium", "trapezoid"):
        s = springs[f"scaphoid-springs-{bone}"]
        assert s.force_at(np.array([0.5]))[0] == 0.0  # compression only
        total += len(s) * -s.force_at(np.array([-1.0]))[0]

    # Independently: each joint's two layers in series (M A / 2t, the layer left facing
    # the excised scaphoid and its twin; M = K + 4 mu / 3 of Table 1's cartilage),
    # radioscaphoid in series with the two distal joints in parallel.
    def joint(bone):
        [layer] = [x for x in construct.cartilage if x.bone == bone and x.facing == "scaphoid"]
        return CONSTRAINED_MODULUS * layer.area / (2.0 * layer.mean_thickness)

    expected = 1.0 / (1.0 / joint("radius") + 1.0 / (joint("trapezium") + joint("trapezoid")))
    assert total == pytest.approx(expected, rel=1e-9)


def test_model_json_says_where_the_cartilage_departs_from_the_study(
    dorsal_push_up, fca_constructs
):
    """The gap-limited layers (the plans' default) are the study's 0.8 and 0.7 mm where the
    joint space holds two of them, thinner where it does not: model.json says so per
    layer, as the construct's check table does ("cartilage fitted to the joint space")."""
    records = {r["name"]: r for r in model_summary(dorsal_push_up)["cartilage"]}
    layers = {f"{x.bone}-cartilage-{x.facing}": x for x in fca_constructs["dorsal"].cartilage}
    for name, record in records.items():
        layer = layers[name]
        assert record["study_thickness_mm"] == layer.nominal
        assert record["share_fitted_to_the_joint_space"] == round(layer.thinned_fraction, 4)
        assert record["bare_area_mm2"] == round(layer.trimmed_area, 2)
    assert records["radius-cartilage-lunate"]["study_thickness_mm"] == 0.8
    # The narrowest joint of the shipped wrist: the capitate's layer facing the trapezoid
    # is thinner than 0.7 mm over 70 % of it (the check table's figure, 69.8 %).
    fitted = records["capitate-cartilage-trapezoid"]
    assert fitted["study_thickness_mm"] == 0.7
    assert fitted["share_fitted_to_the_joint_space"] == pytest.approx(0.698, abs=0.005)
    assert fitted["mean_thickness_mm"] < 0.7
    # Where the space holds two layers the study's thickness stands.
    assert records["lunate-cartilage-radius"]["share_fitted_to_the_joint_space"] < 0.5


#: Joints a refinement test names: a contact joint and a tied one, of three small bones.
REFINED = ("lunate-triquetrum", "triquetrum-pisiform")


def test_a_refined_joint_has_its_bone_and_cartilage_meshed_finer(
    healthy_push_up, healthy_construct, coarse_settings
):
    """Refined to 2.5 mm, the lunotriquetral joint's layers (about 55 mm^2, two dozen
    wedges at 5 mm, some with edges over 2.5 mm) stand on no bone face with an edge longer
    than 2.5 mm and have more wedges covering the same patch, as does the tied
    triquetrum-pisiform joint when named; the joints of bones not named keep their mesh;
    model.json says which joints were refined."""
    settings = replace(coarse_settings, bone_at_joints_mesh_size=2.5, refined_joints=REFINED)
    registry = Registry(get_plugin_manager(autoload=True))
    refined = build_model(healthy_construct, registry, "push-up", settings=settings)
    coarse = {r["name"]: r for r in model_summary(healthy_push_up)["cartilage"]}
    fine = {r["name"]: r for r in model_summary(refined)["cartilage"]}

    def longest_bottom_edge(built, name):
        wedges = next(b for b in built.model.blocks if b.name == name)
        bottom = built.model.nodes[wedges.connectivity[:, :3]]  # the face on the bone
        return np.linalg.norm(bottom - np.roll(bottom, 1, axis=1), axis=2).max()

    named = {bone for joint in REFINED for bone in joint.split("-")}
    for layer in healthy_construct.cartilage:
        name = f"{layer.bone}-cartilage-{layer.facing}"
        if name not in coarse:  # a joint modelled otherwise (the TFCC, STT: springs)
            assert name not in fine
        elif layer.joint in REFINED:
            assert longest_bottom_edge(refined, name) <= 2.5 + 1e-6, name
            assert fine[name]["wedges"] > coarse[name]["wedges"], name
            # the faces whose centres lie on the patch: finer, more of them reach over its rim
            assert 0.7 * layer.area < fine[name]["area_mm2"] < 1.5 * layer.area, name
        elif not {layer.bone, layer.facing} & named:
            assert fine[name]["wedges"] == coarse[name]["wedges"], name
    layers = [
        f"{x.bone}-cartilage-{x.facing}" for x in healthy_construct.cartilage if x.joint in REFINED
    ]
    assert max(longest_bottom_edge(healthy_push_up, name) for name in layers) > 2.5
    assert model_summary(refined)["settings"]["refined_joints"] == list(REFINED)
    with pytest.raises(InputError, match=r"refined joints \['scaphoid-moon'\]"):
        build_model(
            healthy_construct,
            registry,
            "push-up",
            settings=replace(settings, refined_joints=("scaphoid-moon",)),
        )


def test_the_implant_is_bonded_and_rests_on_the_bones(dorsal_push_up, fca_constructs):
    built = dorsal_push_up
    [implant] = fca_constructs["dorsal"].implants
    ties = {t.name for t in built.model.ties}
    for screw in implant.screws:
        assert f"dorsal-spider-{screw.name}-plate-tie" in ties
        for bone in screw.holds:
            assert f"dorsal-spider-{screw.name}-{bone}-tie" in ties
    contacts = {c.name: c for c in built.model.contacts}
    pair = contacts["dorsal-spider-lunate-contact"]
    interaction = built.model.interaction(pair.interaction)
    assert (interaction.stiffness, interaction.friction) == (600.0, 0.37)
    # The plate faces the coarse bones' facets overlap start touching, unloaded (a
    # clearance of 0: no load in either solver); the others keep their gaps, and none of
    # their nodes is inside the bone.
    seats = [c for c in built.model.contacts if c.name.endswith("-seat")]
    assert seats and all(c.clearance == 0.0 for c in seats)
    for name, c in contacts.items():
        if name.startswith("dorsal-spider-") and name.endswith("-contact"):
            bone = name.removeprefix("dorsal-spider-").removesuffix("-contact")
            nodes = built.model.nodes[built.builder.surface_nodes(c.slave)]
            depth = signed_distance(built.builder.surface_mesh(bone), nodes, 1.0)
            assert c.clearance is None and not (depth > 0).any(), name
    # Fused bones bonded across their joints.
    assert {"lunate-capitate-fused", "capitate-hamate-fused"} <= ties
    assert built.model.block_material("dorsal-spider").constants == {"E": 105000.0, "nu": 0.33}


def test_each_radial_screw_is_read_where_it_leaves_the_plate_and_crosses_bones(
    coarse_model, fca_constructs
):
    # The radial plate's screws each hold two fused bones: the per-screw table reads each
    # where it leaves the plate and where it crosses from the first bone into the second.
    # Under a uniform 10 MPa tension along x each reads 10 (a . x)^2 axially, no bending;
    # the reading takes the screw's axis from its meshed nodes, which fTetWild's mesh
    # tilts by a fraction of a degree from run to run (6.31 against 6.26 MPa in one).
    built = coarse_model(fca_constructs["radial"], "max-grip")
    model = built.model
    n = model.n_nodes
    sigma = np.array([10.0, 0, 0, 0, 0, 0])
    solution = Solution(
        "uniform",
        "0",
        np.zeros((n, 3)),
        tuple(np.tile(sigma, (len(b), 4, 1)) for b in model.blocks),
        np.tile(sigma, (n, 1)),
        np.zeros((n, 3)),
    )
    table = screw_sections(built, solution)
    [implant] = fca_constructs["radial"].implants
    assert len(table) == len(implant.screws) == 5
    for screw, row in zip(implant.screws, table, strict=True):
        first, second = screw.holds
        assert [s["crossing"] for s in row["sections"]] == [
            f"plate-{first}",
            f"{first}-{second}",
        ], row["screw"]
        for section in row["sections"]:
            assert section["axial_MPa"] == pytest.approx(
                10.0 * screw.axis[0] ** 2, rel=0.02, abs=0.05
            )
            assert section["bending_MPa"] < 0.05
        assert 0 < row["sections"][0]["at_mm"] < row["sections"][1]["at_mm"] < screw.length


def test_a_load_on_a_bone_the_construct_lacks_is_refused(coarse_model, fca_constructs):
    from dataclasses import replace

    construct = fca_constructs["dorsal"]
    without = replace(construct, bones={b: m for b, m in construct.bones.items() if b != "lunate"})
    with pytest.raises(ModelError, match="lunate"):
        coarse_model(without, "push-up")


def test_unknown_load_cases_and_mesh_sizes_are_refused(healthy_construct):
    registry = Registry(get_plugin_manager(autoload=True))
    with pytest.raises(UnknownNameError, match="push-up"):
        build_model(healthy_construct, registry, "push-ups")
    with pytest.raises(InputError, match=r"mesh size 0.1 mm is outside \[0.5, 5.0\]"):
        ModelSettings(mesh_size=0.1)
    with pytest.raises(InputError, match="extension"):
        registry.load_case("push-up").resolve({"extension": 90.0})


@pytest.mark.skipif(calculix.find_ccx() is None, reason="ccx is not installed")
def test_ccx_solves_the_dorsal_grip_deck_to_its_first_increment(
    coarse_model, fca_constructs, monkeypatch
):
    """The deck runs through ccx (issue 11): the dorsal construct under the grip, with
    every kind of interaction the wrist has (cartilage contact, the plate on the bones,
    tension-only and compression-only springs, rigid connectors, ties, the metacarpals'
    *TRANSFORM), solved to a tenth of the grip, the first increment of the whole step
    (on two threads 1.5 to 5 minutes, 7 to 34 Newton iterations over five meshings: the
    suite's longest test; the whole grip: docs/evaluation.md). ccx's reactions balance
    the load, and the radius and ulna carry most of its axial part, the radius more: the
    rest is carried across the metacarpals' own axes, which lean off the forearm's, by the
    boundary conditions that let each slide only along its own (measured: 85%)."""
    monkeypatch.setenv("OMP_NUM_THREADS", str(min(2, os.cpu_count() or 1)))
    built = coarse_model(fca_constructs["dorsal"], "max-grip")
    [step] = built.model.steps
    tenth = replace(
        step,
        initial_increment=step.time,
        maximum_increment=step.time,
        minimum_increment=0.01 * step.time,
        max_increments=10,
        loads=tuple(replace(load, forces=0.1 * load.forces) for load in step.loads),
    )
    model = replace(built.model, steps=(tenth,))
    solution = calculix.solve(model, timeout=1800.0)
    assert equilibrium_error(model, solution) < 0.005
    distal = np.asarray(built.builder.frame.distal)
    applied = -sum(load.forces.sum(axis=0) for load in tenth.loads) @ distal
    assert applied > 20.0  # a tenth of the grip, pressing the hand proximally
    radius, ulna = (
        sum(f @ distal for name, f in solution.reactions.items() if name.startswith(bone))
        for bone in ("radius", "ulna")
    )
    assert 0.7 * applied < radius + ulna < applied
    assert radius > ulna > 0.0


def test_the_cli_writes_the_three_files(tmp_path, capsys):
    out = tmp_path / "model"
    args = ["model", "wrist", "--load-case", "push-up", "--out", str(out)]
    args += ["--mesh-size", "5", "--implant-mesh-size", "1.2", "--envelope", "0.4"]
    assert main(args) == 0
    written = sorted(p.name for p in out.iterdir() if not p.name.startswith("."))
    assert written == ["model.inp", "model.json", "model.vtu"]
    summary = json.loads((out / "model.json").read_text())
    assert summary["load_case"]["name"] == "push-up"
    assert (
        "lunate-cortical" in summary["vtu_codes"]["part"]
        or "lunate" in summary["vtu_codes"]["part"]
    )
    deck = (out / "model.inp").read_text()
    assert "*ELEMENT, TYPE=C3D15, ELSET=lunate-cartilage-radius" in deck
    # the joints closed by a clearance of 0, or left at the gaps they are meshed with; the
    # side with fewer faces is the slave, and which that is varies with the meshing
    layers = ("lunate-cartilage-radius-top", "radius-cartilage-lunate-top")
    pair = summary["contact_pairs"]["radius-lunate-contact"]
    assert {pair["slave"], pair["master"]} == set(layers)
    closed = f"*CLEARANCE, MASTER={pair['master']}, SLAVE={pair['slave']}"
    assert closed in deck
    assert main([*args, "--joint-gaps", "geometric", "--out", str(tmp_path / "open")]) == 0
    pairs = json.loads((tmp_path / "open" / "model.json").read_text())["contact_pairs"]
    assert pairs["radius-lunate-contact"]["clearance_mm"] is None
    assert pair["clearance_mm"] == 0.0
    open_deck = (tmp_path / "open" / "model.inp").read_text().splitlines()
    assert not [line for line in open_deck if line.startswith("*CLEARANCE") and layers[0] in line]


def test_the_cli_refuses_bad_input_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "model"
    assert main(["model", "wrist", "--load-case", "lift", "--out", str(out)]) == 2
    assert "unknown load case 'lift'" in capsys.readouterr().err
    assert (
        main(["model", "wrist", "--load-case", "push-up", "--out", str(out), "--mesh-size", "9"])
        == 2
    )
    assert "mesh size 9.0 mm is outside" in capsys.readouterr().err
    args = ["model", "wrist", "--load-case", "push-up", "--out", str(out)]
    assert main([*args, "--bone-near-screws-mesh-size", "0.1"]) == 2
    assert "bone near screws mesh size 0.1 mm is outside" in capsys.readouterr().err
    assert main([*args, "--load-scale", "nan"]) == 2
    assert "load scale nan: expected more than 0" in capsys.readouterr().err
    assert main([*args, "--joint-parameter", "scaphotrapezial=glued"]) == 2
    assert "'scaphotrapezial' is 'glued'; expected one of" in capsys.readouterr().err
    refine = ["--mesh-size", "5", "--bone-at-joints-mesh-size", "2.5"]
    assert main([*args, *refine, "--refine-joint", "scaphoid-moon"]) == 2
    err = capsys.readouterr().err
    assert "refined joints ['scaphoid-moon'] are not joints" in err and "Traceback" not in err
    assert not out.exists()
