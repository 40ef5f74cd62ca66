"""The shipped wrist's prebuilt forearm and joints (`vsurgery_wrist.prebuilt`) against a
fresh synthesis and a fresh joint search: a change to either that is not followed by
``python -m vsurgery_wrist.prebuilt`` fails here."""

from __future__ import annotations

import numpy as np
import pytest
from vsurgery_wrist import prebuilt
from vsurgery_wrist.forearm import ForearmShape, synthesise_forearm
from vsurgery_wrist.shipped import read_carpus

from vsurgery.anatomy.joints import find_joints
from vsurgery.anatomy.model import JointSettings
from vsurgery.geometry.collision import closest_points

REBUILD = "stale prebuilt data: run python -m vsurgery_wrist.prebuilt"


def test_the_shipped_wrist_loads_the_prebuilt_data(shipped_wrist):
    assert any("prebuilt" in note.message for note in shipped_wrist.log)


def test_the_prebuilt_forearm_is_the_default_synthesis(shipped_wrist):
    surfaces, frame, _ = read_carpus()
    fresh, points = synthesise_forearm(surfaces, frame, ForearmShape())
    for name, mesh in fresh.items():
        stored = shipped_wrist.bone(name)
        # The same code on the same inputs gives the same surface; 0.01 mm leaves room for
        # another platform's rounding to move a decimation step.
        assert stored.volume == pytest.approx(mesh.volume, rel=1e-4), REBUILD
        apart = max(
            closest_points(stored.mesh, mesh.vertices).distance.max(),
            closest_points(mesh, stored.vertices).distance.max(),
        )
        assert apart < 0.01, REBUILD
        for key, point in points[name].items():
            np.testing.assert_allclose(
                stored.landmarks.points[key], point, atol=0.01, err_msg=REBUILD
            )


def test_the_prebuilt_joints_are_those_found_anew(shipped_wrist):
    found = find_joints(shipped_wrist.meshes(), region=shipped_wrist.region)  # default settings
    assert [j.name for j in found] == [j.name for j in shipped_wrist.joints], REBUILD
    for fresh, stored in zip(found, shipped_wrist.joints, strict=True):
        for a, b in zip(fresh.surfaces, stored.surfaces, strict=True):
            np.testing.assert_array_equal(a.faces, b.faces, err_msg=REBUILD)
            np.testing.assert_allclose(a.gap, b.gap, atol=1e-9, err_msg=REBUILD)


def test_only_the_default_shape_and_settings_are_prebuilt():
    surfaces, _, _ = read_carpus()
    assert prebuilt.load(surfaces, ForearmShape(), JointSettings()) is not None
    assert prebuilt.load(surfaces, ForearmShape(cartilage_mm=1.0), JointSettings()) is None
    assert prebuilt.load(surfaces, ForearmShape(), JointSettings(max_gap=2.0)) is None
    moved = {**surfaces, "lunate": surfaces["lunate"].copy().apply_translation([0.1, 0, 0])}
    assert prebuilt.load(moved, ForearmShape(), JointSettings()) is None
