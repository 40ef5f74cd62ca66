"""The cache of slow results: an entry is computed once, and where two processes compute it
at once, both go on with the one stored first."""

from __future__ import annotations

import numpy as np
import pytest

from vsurgery.cache import cache_path, cached_arrays
from vsurgery.io import create_once


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("VSURGERY_CACHE_DIR", str(tmp_path))
    return tmp_path


def test_create_once_keeps_the_first_file_and_leaves_no_temporary_one(tmp_path):
    path = tmp_path / "sub" / "entry.npz"
    assert create_once(path, b"first")
    assert not create_once(path, b"second")
    assert path.read_bytes() == b"first"
    assert [p.name for p in path.parent.iterdir()] == ["entry.npz"]


def test_an_entry_is_computed_once(cache):
    calls = []

    def compute():
        calls.append(1)
        return {"x": np.arange(3.0)}

    first = cached_arrays("part", "k1", compute)
    again = cached_arrays("part", "k1", compute)
    assert len(calls) == 1
    np.testing.assert_array_equal(first["x"], again["x"])


def test_an_entry_another_process_stored_first_is_the_one_returned(cache):
    # Two processes mesh one bone at once, and the mesher is not deterministic: the one
    # that finishes second gets the first's mesh, as every later reader will.
    theirs = {"nodes": np.ones((4, 3))}

    def compute():
        assert cached_arrays("tetmesh", "k2", lambda: theirs) is theirs  # the other process
        return {"nodes": np.zeros((5, 3))}

    ours = cached_arrays("tetmesh", "k2", compute)
    np.testing.assert_array_equal(ours["nodes"], theirs["nodes"])
    with np.load(cache_path("tetmesh", "k2")) as stored:
        np.testing.assert_array_equal(stored["nodes"], theirs["nodes"])


def test_a_damaged_entry_is_computed_again_and_replaced(cache):
    path = cache_path("joints", "k3")
    path.write_bytes(b"not a zip file")
    result = cached_arrays("joints", "k3", lambda: {"x": np.array([7.0])})
    assert result["x"][0] == 7.0
    with np.load(path) as stored:
        assert stored["x"][0] == 7.0
