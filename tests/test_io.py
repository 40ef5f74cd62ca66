"""Atomic outputs: a failed run changes nothing; a good one replaces the previous run's
folder whole; a bad folder is refused before the work; modes follow the umask."""

from __future__ import annotations

import json
import os
import stat

import numpy as np
import pytest

from vsurgery.errors import InputError
from vsurgery.io import (
    MARKER,
    STAGING,
    OutputFolder,
    atomic_write_text,
    check_output_file,
    remove_stale_staging,
    write_json,
)


def previous_run(out, files: dict[str, str]) -> None:
    """Leave in `out` the folder a run wrote, holding `files` (relative path: text)."""
    with OutputFolder(out) as folder:
        for relative, text in files.items():
            folder.path(relative).write_text(text)


def listing(folder) -> dict[str, str]:
    """Return every file under `folder` (relative path: text), hidden ones included."""
    return {
        str(p.relative_to(folder)): p.read_text() for p in sorted(folder.rglob("*")) if p.is_file()
    }


def test_a_failed_run_leaves_the_folder_as_it_was(tmp_path):
    out = tmp_path / "run"
    previous_run(out, {"results.json": "old"})
    before = listing(out)

    def failing_run():
        with OutputFolder(out) as folder:
            folder.path("results.json").write_text("new, half written")
            raise ZeroDivisionError("the run fails here")

    with pytest.raises(ZeroDivisionError):
        failing_run()
    assert listing(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # no staging left over


def test_a_good_run_replaces_the_previous_runs_folder_whole(tmp_path):
    out = tmp_path / "run"
    previous_run(out, {"results.json": "old", "bones/scaphoid.stl": "excised since"})
    with OutputFolder(out) as folder:
        write_json(folder.path("results.json"), {"peak": np.float64(412.5)})
        folder.path("bones/lunate.stl").write_text("solid lunate")
    assert json.loads((out / "results.json").read_text()) == {"peak": 412.5}
    # Nothing of the previous run stays: the folder is this run's alone.
    assert sorted(listing(out)) == [MARKER, "bones/lunate.stl", "results.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_an_empty_folder_is_filled_and_keeps_its_mode(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    out.chmod(0o750)
    with OutputFolder(out) as folder:
        folder.path("a.txt").write_text("a")
    assert (out / "a.txt").read_text() == "a"
    assert stat.S_IMODE(out.stat().st_mode) == 0o750


def test_a_folder_of_other_files_is_refused_before_the_work(tmp_path):
    out = tmp_path / "thesis"
    out.mkdir()
    (out / "chapter1.tex").write_text("the user's own")
    with pytest.raises(InputError, match=r"holds files vsurgery did not write \(chapter1\.tex\)"):
        OutputFolder(out).__enter__()
    assert listing(out) == {"chapter1.tex": "the user's own"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["thesis"]


def test_a_file_where_a_folder_is_wanted(tmp_path):
    (tmp_path / "out").write_text("x")
    with pytest.raises(InputError, match="exists and is not a folder"):
        OutputFolder(tmp_path / "out").__enter__()
    with pytest.raises(InputError, match=r"out/run: .*/out is a file, not a folder"):
        OutputFolder(tmp_path / "out" / "run").__enter__()
    with pytest.raises(InputError, match="is a folder; give a file name"):
        check_output_file(tmp_path, "--png")
    with pytest.raises(InputError, match="is a file, not a folder"):
        check_output_file(tmp_path / "out" / "a.png", "--png")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_the_parents_made_for_a_failed_run_go_with_it(tmp_path):
    with pytest.raises(ZeroDivisionError), OutputFolder(tmp_path / "a" / "b" / "run"):
        raise ZeroDivisionError
    assert list(tmp_path.iterdir()) == []
    with OutputFolder(tmp_path / "a" / "b" / "run") as folder:
        folder.path("x").write_text("x")
    assert (tmp_path / "a" / "b" / "run" / "x").is_file()


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes in a read-only folder")
def test_a_read_only_parent_is_refused_before_the_work(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    try:
        with pytest.raises(InputError, match=r"cannot write in .*locked.*ermission denied"):
            OutputFolder(locked / "run").__enter__()
    finally:
        locked.chmod(0o755)


def test_files_and_folders_follow_the_umask(tmp_path):
    previous = os.umask(0o027)
    try:
        with OutputFolder(tmp_path / "run") as folder:
            write_json(folder.path("construct.json"), {})  # through a temporary file
            folder.path("bones/lunate.stl").write_bytes(b"solid")  # written in place
        atomic_write_text(tmp_path / "picture.png", "x")
    finally:
        os.umask(previous)
    modes = {
        p.name: stat.S_IMODE(p.stat().st_mode)
        for p in [tmp_path / "run", *(tmp_path / "run").rglob("*"), tmp_path / "picture.png"]
    }
    assert modes == {
        "run": 0o750,
        "bones": 0o750,
        "construct.json": 0o640,
        "lunate.stl": 0o640,
        MARKER: 0o640,
        "picture.png": 0o640,
    }


def test_stale_staging_of_a_killed_run_is_removed_by_the_next(tmp_path):
    # A killed run leaves its staging folder, with no process holding its lock; a running
    # one holds it, and its staging stays.
    stale = tmp_path / f".run{STAGING}killed"
    (stale / "bones").mkdir(parents=True)
    (stale / "bones" / "lunate.stl").write_text("half written")
    with OutputFolder(tmp_path / "run"):  # the next run in the same parent
        assert not stale.exists()
        [running] = [p for p in tmp_path.iterdir() if STAGING in p.name]
        assert remove_stale_staging(tmp_path) == []  # another run's, in progress: kept
        assert running.is_dir()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_a_run_writes_only_inside_its_folder(tmp_path):
    with OutputFolder(tmp_path / "run") as folder:
        for outside in ("../escape.txt", "/tmp/escape.txt", MARKER):
            with pytest.raises(ValueError, match="not a path inside the output folder"):
                folder.path(outside)


def test_json_of_numpy_and_non_finite(tmp_path):
    path = write_json(tmp_path / "a.json", {"u": np.arange(3), "bad": float("nan"), "t": (1, 2)})
    assert json.loads(path.read_text()) == {"u": [0, 1, 2], "bad": None, "t": [1, 2]}
    atomic_write_text(path, "replaced")
    assert path.read_text() == "replaced"


def test_a_folder_an_earlier_vsurgery_wrote_is_replaced_too(tmp_path):
    # Written before folders were marked: recognised by the record vsurgery wrote into it.
    out = tmp_path / "fca"
    out.mkdir()
    (out / "construct.json").write_text('{"vsurgery": "0.1.0", "plan": {}}\n')
    (out / "construct.png").write_bytes(b"\x89PNG")
    with OutputFolder(out) as folder:
        folder.path("construct.json").write_text("{}")
    assert sorted(listing(out)) == [MARKER, "construct.json"]
    # A construct.json of the user's own is not enough.
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "construct.json").write_text('{"notes": "mine"}')
    with pytest.raises(InputError, match="holds files vsurgery did not write"):
        OutputFolder(tmp_path / "mine").__enter__()


def test_the_working_folder_is_not_an_output_folder(tmp_path, monkeypatch):
    # Swapping it out would leave the user's shell in a deleted folder.
    monkeypatch.chdir(tmp_path)
    for target in (".", tmp_path.parent):
        with pytest.raises(InputError, match="holds the working folder; give a folder inside"):
            OutputFolder(target).__enter__()
