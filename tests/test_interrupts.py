"""Ctrl-C, SIGTERM and SIGKILL in the middle of a ``vsurgery plan`` run leave nothing
partial: the output folder stays as the previous run left it, no staging folder outlives
the next run, and an interrupt that library code swallows still stops the run."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from vsurgery.io import STAGING, OutputFolder

PLAN = Path(__file__).parents[1] / "docs" / "plans" / "fca-dorsal.toml"


def previous_run(out: Path) -> None:
    """Leave in `out` what an earlier run wrote."""
    with OutputFolder(out) as folder:
        folder.path("construct.json").write_text('{"run": "previous"}\n')
        folder.path("bones/lunate.stl").write_text("solid previous\nendsolid previous\n")


def tree(root: Path) -> dict[str, str]:
    """Return every path under `root` with its content (folders: "")."""
    return {
        str(p.relative_to(root)): p.read_text() if p.is_file() else ""
        for p in sorted(root.rglob("*"))
    }


def staging(root: Path) -> list[Path]:
    return [p for p in root.iterdir() if STAGING in p.name]


def start_plan(out: Path) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "vsurgery", "plan", str(PLAN), "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_until(run: subprocess.Popen, ready, what: str, limit_s: float = 120.0) -> None:
    """Wait until `ready()` holds while `run` still runs, or fail saying `what`."""
    start = time.monotonic()
    while not ready():
        assert run.poll() is None, f"the run ended before {what}: {run.communicate()}"
        assert time.monotonic() - start < limit_s, f"no {what} in {limit_s} s"
        time.sleep(0.01)


def interrupt_at(tmp_path: Path, when: str, signum: int) -> subprocess.Popen:
    """Start a plan run into a folder an earlier run wrote, and send it `signum` `when`:
    ``loading`` the anatomy (just after the run opened its output), ``operating`` (the
    steps, 3 s in), or ``writing`` (the first file of its output is written)."""
    out = tmp_path / "fca"
    run = start_plan(out)
    wait_until(run, lambda: staging(tmp_path), "the run opened its output")
    [folder] = staging(tmp_path)
    if when == "writing":
        wait_until(run, lambda: (folder / "bones").exists(), "the run wrote its first file")
    else:
        end = time.monotonic() + (0.5 if when == "loading" else 3.0)
        wait_until(run, lambda: time.monotonic() > end, f"the moment of {when}")
    run.send_signal(signum)
    return run


@pytest.mark.parametrize(
    ("when", "signum", "status"),
    [
        ("loading", signal.SIGINT, 130),
        ("operating", signal.SIGINT, 130),
        ("writing", signal.SIGINT, 130),
        ("operating", signal.SIGTERM, 143),
    ],
)
def test_an_interrupted_plan_writes_nothing(tmp_path, when, signum, status):
    previous_run(tmp_path / "fca")
    before = tree(tmp_path)
    run = interrupt_at(tmp_path, when, signum)
    _, err = run.communicate(timeout=60)
    assert run.returncode == status
    assert err == "vsurgery: interrupted; nothing was written\n"  # no traceback
    assert tree(tmp_path) == before  # the previous output whole, no staging left


def test_a_killed_plan_leaves_the_previous_output_and_the_next_run_cleans_up(tmp_path):
    previous_run(tmp_path / "fca")
    before = tree(tmp_path)
    run = interrupt_at(tmp_path, "operating", signal.SIGKILL)
    run.communicate(timeout=60)
    assert run.returncode == -signal.SIGKILL
    assert {k: v for k, v in tree(tmp_path).items() if STAGING not in k} == before
    assert len(staging(tmp_path)) == 1  # a kill leaves no chance to clean up
    # The next run into the same folder removes it, even one that fails at once.
    again = subprocess.run(
        [sys.executable, "-m", "vsurgery", "plan", "no-such-plan.toml", "--out", "fca"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert again.returncode == 2
    assert tree(tmp_path) == before


SWALLOWING_RUN = """
import os, signal, sys, threading, time
from pathlib import Path

from vsurgery.interrupts import Interrupted, run_interruptibly
from vsurgery.io import OutputFolder


def busy(seconds):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        sum(range(1000))


def work():
    with OutputFolder(sys.argv[1]) as out:
        out.path("first.txt").write_text("written before the interrupt")
        threading.Timer(0.2, os.kill, (os.getpid(), signal.SIGINT)).start()
        try:  # as trimesh's fallbacks do: catch everything, then go on another way
            busy(3.0)
        except BaseException:
            print("swallowed", flush=True)
        busy(20.0)
        out.path("second.txt").write_text("written after")


start = time.monotonic()
try:
    run_interruptibly(work)
except Interrupted as stopped:
    print(f"stopped by {stopped.signal} after {time.monotonic() - start:.2f} s")
"""


def test_an_interrupt_that_library_code_swallows_still_stops_the_run(tmp_path):
    result = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(SWALLOWING_RUN), str(tmp_path / "out")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    swallowed, stopped = result.stdout.splitlines()
    assert swallowed == "swallowed"
    assert stopped.startswith(f"stopped by {int(signal.SIGINT)} after ")
    # Stopped by the repeated interrupt soon after the one swallowed, not 20 s later.
    assert float(stopped.split()[-2]) < 2.0, result.stdout
    assert list(tmp_path.iterdir()) == []


#: A run that swallows its SIGTERM and returns while the watchdog interrupts it again
#: every 10 us, many times over; prints how many did not end in `Interrupted` with the
#: handlers restored.
RACING_RUNS = """\
import os, signal
from vsurgery import interrupts
interrupts.REPEAT_S = 1e-5

def work():
    try:
        os.kill(os.getpid(), signal.SIGTERM)
        for _ in range(100_000):
            pass
    except KeyboardInterrupt:
        pass
    return 1

before = signal.getsignal(signal.SIGTERM)
bad = 0
for _ in range(5000):
    try:
        interrupts.run_interruptibly(work)
        bad += 1
    except interrupts.Interrupted as stopped:
        bad += stopped.signal != signal.SIGTERM or signal.getsignal(signal.SIGTERM) is not before
    except KeyboardInterrupt:
        bad += 1
print(bad)
"""


def test_a_repeated_interrupt_in_the_clean_up_leaves_it_whole():
    # Before the clean-up ignored them, a re-interrupt landing in it (in Event.set or
    # Thread.join) ended 2 to 14 of these 5000 runs with a bare KeyboardInterrupt or the
    # handlers left in place (so a SIGTERM could exit 130, not 143).
    result = subprocess.run(
        [sys.executable, "-c", RACING_RUNS], capture_output=True, text=True, timeout=120
    )
    assert result.stdout.strip() == "0", result.stdout + result.stderr


#: A module run with ``python -m`` (as ``python -m vsurgery``) whose interrupt leaves code
#: run by `eval`, as one does that comes while a module being imported makes a namedtuple.
INTERRUPTED_IN_EVAL = """\
import os, signal, sys
from vsurgery.interrupts import Interrupted, run_interruptibly

def work():
    eval("os.kill(os.getpid(), signal.SIGINT) or sum(range(10**7))")

try:
    run_interruptibly(work)
except Interrupted as stopped:
    sys.exit(128 + stopped.signal)
"""


def test_an_interrupt_caught_from_eval_still_exits_with_the_signals_status(tmp_path):
    # CPython 3.11 marks such an interrupt as uncaught, and ``python -m`` then killed itself
    # with SIGINT after `main` returned 130: 1 in 40 interrupted plan runs exited -2.
    (tmp_path / "interrupted_in_eval.py").write_text(INTERRUPTED_IN_EVAL)
    result = subprocess.run(
        [sys.executable, "-m", "interrupted_in_eval"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert (result.returncode, result.stderr) == (130, "")
