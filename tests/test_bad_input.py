"""The bad-input corpus: every input in tests/bad_input/ run through the command line as a
user would, each exiting 2 with its expected message in one line, no traceback, and
nothing written (tests/bad_input/README.md says how a case is written)."""

from __future__ import annotations

import hashlib
import os
import shutil
import stat
import subprocess
import sys
import tempfile
import tomllib
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

CORPUS = Path(__file__).parent / "bad_input"
NOBODY = ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups"]
CASES = [
    (folder.name, case)
    for folder in sorted(CORPUS.iterdir())
    if (folder / "cases.toml").is_file()
    for case in tomllib.loads((folder / "cases.toml").read_text(encoding="utf-8"))["case"]
]


def snapshot(root: Path) -> dict[str, tuple]:
    """Return every path under `root` with its kind, mode and content digest."""
    found = {}
    for path in sorted(root.rglob("*")):
        info = path.lstat()
        digest = hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else ""
        found[str(path.relative_to(root))] = (stat.S_IFMT(info.st_mode), info.st_mode, digest)
    return found


def run_case(folder: str, case: dict) -> dict:
    """Run one case in a fresh copy of its class folder; return what happened."""
    work = Path(tempfile.mkdtemp(prefix="vsurgery-bad-input-"))
    try:
        os.chmod(work, 0o755)  # another user may have to enter it (a read-only case)
        shutil.copytree(CORPUS / folder, work / folder)
        here = work / folder
        for made in case.get("folders", []):
            (here / made).mkdir(parents=True)
        command = [sys.executable, "-m", "vsurgery", *case["args"]]
        if case.get("out", "out") is not False:
            command += ["--out", case.get("out", "out")]
        for locked in case.get("read_only", []):
            os.chmod(here / locked, 0o555)
        if case.get("read_only") and os.geteuid() == 0:
            if shutil.which("setpriv") is None:
                return {"skip": "root writes anywhere, and setpriv is not here to run as nobody"}
            command = NOBODY + command  # root would write in a read-only folder
        before = snapshot(work)
        result = subprocess.run(command, cwd=here, capture_output=True, text=True, timeout=300)
        return {
            "status": result.returncode,
            "stdout": result.stdout,
            "stderr": result.stderr,
            "changed": sorted(set(before.items()) ^ set(snapshot(work).items())),
        }
    finally:
        for path in work.rglob("*"):
            if path.is_dir():
                os.chmod(path, 0o755)
        shutil.rmtree(work)


@pytest.fixture(scope="module")
def outcomes() -> dict[tuple[str, str], dict]:
    """Every case's outcome, run two at a time (each is a process of its own)."""
    with ThreadPoolExecutor(max_workers=2) as pool:
        runs = {(f, c["name"]): pool.submit(run_case, f, c) for f, c in CASES}
        return {key: run.result() for key, run in runs.items()}


def test_the_corpus_holds_a_folder_for_each_class_of_the_issue():
    # Classes 4 (interrupts: tests/test_interrupts.py) and 6 (decks: the deck reader's own
    # tests) are faults of another kind; every other class has inputs here.
    classes = sorted({folder for folder, _ in CASES})
    assert classes == ["1-user-errors", "2-silently-wrong", "3-output", "5-messages"]
    names = [(folder, case["name"]) for folder, case in CASES]
    assert len(names) == len(set(names)), "two cases share a name"


@pytest.mark.parametrize(("folder", "case"), CASES, ids=[f"{f}/{c['name']}" for f, c in CASES])
def test_a_bad_input_exits_2_with_its_message_and_writes_nothing(outcomes, folder, case):
    outcome = outcomes[(folder, case["name"])]
    if "skip" in outcome:
        pytest.skip(outcome["skip"])
    assert "Traceback" not in outcome["stderr"]
    assert outcome["stderr"] == f"vsurgery: error: {case['expect']}\n"
    assert outcome["status"] == 2
    assert outcome["stdout"] == ""
    assert outcome["changed"] == [], "the run wrote or changed files"
