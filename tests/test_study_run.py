"""A coarse study run end to end: killed in the middle and resumed, read from the cache on
a re-run, a failing run reported beside the others, and the report's numbers and pictures
checked against physics (equilibrium, load shares that sum to 100%, implant peaks).

One wrist is solved (the dorsal construct under max grip at the demo mesh). That solve
takes about 15 minutes on 2 cores today (11 increments, 52 Newton iterations, most of the
time in SuperLU factorisations: docs/evaluation.md), the suite's whole budget: the
module runs when VSURGERY_STUDY_TESTS=1
(`VSURGERY_STUDY_TESTS=1 ./run.sh test tests/test_study_run.py`). The whole fca study is
the README's main command."""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import meshio
import numpy as np
import pytest

from vsurgery.cli import main
from vsurgery.report.viewer import MAX_TRIANGLES

pytestmark = pytest.mark.skipif(
    os.environ.get("VSURGERY_STUDY_TESTS") != "1",
    reason="a wrist solve of 15 minutes: set VSURGERY_STUDY_TESTS=1 to run it",
)

STUDIES = Path(__file__).parents[1] / "plugins" / "wrist" / "vsurgery_wrist" / "studies" / "fca"

STUDY = """\
name = "mini"
title = "A coarse study: the dorsal plate under max grip"
anatomy = "wrist"
constructs = ["fca-dorsal.toml"]
load_cases = ["max-grip"]
reporters = ["results-json", "markdown", "html"]

[[variations]]
name = "impossible-cortex"   # Poisson's ratio 0.6: refused when the model is built
tissue = "cortical"
constant = "nu"
factor = 2.0
"""


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """The study folder, and a cache of its own that shares the session's meshes."""
    root = tmp_path_factory.mktemp("study")
    (root / "study.toml").write_text(STUDY)
    shutil.copy(STUDIES / "fca-dorsal.toml", root / "fca-dorsal.toml")
    cache = root / "cache"
    cache.mkdir()
    shared = Path(os.environ["VSURGERY_CACHE_DIR"])
    for entry in shared.glob("tetmesh-*"):
        (cache / entry.name).symlink_to(entry)
    return root, cache


def finished_runs(cache: Path) -> list[Path]:
    return [p for p in (cache / "study-runs").glob("*") if (p / "run.json").is_file()]


@pytest.fixture(scope="module")
def resumed(study):
    """Run the study in a subprocess, SIGKILL it while it solves its run, then run it
    again in-process; return (results.json, output folder, the killed run's leftovers)."""
    root, cache = study
    env = dict(os.environ, VSURGERY_CACHE_DIR=str(cache))
    killed_out = root / "killed"
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "vsurgery",
            "run",
            str(root / "study.toml"),
            "--out",
            str(killed_out),
        ],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    # the run's model is written before its solve starts
    deadline = time.monotonic() + 600
    while process.poll() is None and time.monotonic() < deadline:
        if list((cache / "study-runs").glob("*.partial-*/model.json")):
            break
        time.sleep(0.5)
    assert process.poll() is None, process.stderr.read().decode()
    process.send_signal(signal.SIGKILL)
    process.wait()
    leftovers = list((cache / "study-runs").glob("*.partial-*"))
    assert leftovers and not finished_runs(cache)  # killed half-way: nothing finished
    assert not killed_out.exists()  # and nothing published
    out = root / "out"
    old = os.environ["VSURGERY_CACHE_DIR"]
    os.environ["VSURGERY_CACHE_DIR"] = str(cache)
    try:
        assert main(["run", str(root / "study.toml"), "--out", str(out)]) == 0
    finally:
        os.environ["VSURGERY_CACHE_DIR"] = old
    return json.loads((out / "results.json").read_text()), out, leftovers


def test_the_killed_study_resumes_and_leaves_nothing_half_written(resumed, study):
    results, _, leftovers = resumed
    runs = {r["id"]: r for r in results["runs"]}
    assert set(runs) == {
        "dorsal-spider--max-grip--baseline",
        "dorsal-spider--max-grip--impossible-cortex",
    }
    assert not runs["dorsal-spider--max-grip--baseline"]["cached"]
    _, cache = study
    assert not any(p.exists() for p in leftovers)  # the killed run's folder is cleaned
    assert len(finished_runs(cache)) == 1


def test_a_failing_run_is_reported_and_the_others_go_on(resumed):
    results, out, _ = resumed
    [bad] = [r for r in results["runs"] if r["status"] == "failed"]
    assert bad["variation"] == "impossible-cortex" and "0.6" in bad["error"]
    assert "impossible-cortex" in (out / "report.md").read_text()


def test_the_solved_run_is_in_equilibrium_with_shares_that_sum_to_100(resumed):
    results, out, _ = resumed
    [run] = [r for r in results["runs"] if r["status"] == "solved"]
    metrics = run["metrics"]
    assert metrics["equilibrium_error"] < 0.005
    assert metrics["solver"]["converged"]
    assert set(metrics["load_share"]) == {"radius_ulna", "carpus"}
    for group, shares in metrics["load_share"].items():
        assert sum(shares.values()) == pytest.approx(100.0, abs=1e-6), group
    assert set(metrics["load_share"]["carpus"]) == {"scaphoid-springs", "radiolunate", "TFCC"}
    peaks = metrics["implant"]["peak_von_mises_MPa"]
    assert 0 < peaks["filtered"] <= peaks["raw"]
    # the solution in ParaView's format, with von Mises at the nodes
    mesh = meshio.read(out / run["files"]["solution.vtu"])
    assert len(mesh.points) == run["nodes"]


def test_an_unchanged_rerun_reads_every_run_from_the_cache(resumed, study):
    root, cache = study
    out = root / "again"
    old = os.environ["VSURGERY_CACHE_DIR"]
    os.environ["VSURGERY_CACHE_DIR"] = str(cache)
    try:
        started = time.monotonic()
        assert main(["run", str(root / "study.toml"), "--out", str(out)]) == 0
        seconds = time.monotonic() - started
    finally:
        os.environ["VSURGERY_CACHE_DIR"] = old
    results = json.loads((out / "results.json").read_text())
    solved = [r for r in results["runs"] if r["status"] == "solved"]
    assert all(r["cached"] for r in solved)
    first, _, _ = resumed
    same = {r["id"]: r["metrics"] for r in first["runs"] if r["status"] == "solved"}
    assert {r["id"]: r["metrics"] for r in solved} == same
    assert seconds < 120  # no meshing, no solving: plans and the report only


def test_the_report_shows_tables_figures_and_the_3d_views(resumed):
    _, out, _ = resumed
    md = (out / "report.md").read_text()
    assert "## Verdict" in md and "dorsal-spider" in md and "| construct |" in md
    for name in ("peaks", "load-shares", "von-mises-dorsal-spider-max-grip"):
        assert (out / "figures" / f"{name}.png").stat().st_size > 5000
    page = (out / "report.html").read_text()
    assert "http://" not in page and "https://" not in page  # nothing from the network
    assert page.count('class="vsurgery-view"') == 1  # the one construct with an implant
    assert "data:image/png;base64," in page


CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.mark.skipif(CHROMIUM is None, reason="Debian's chromium is not installed")
def test_headless_chromium_draws_the_3d_view(resumed, tmp_path):
    _, out, _ = resumed
    dom = subprocess.run(
        [
            CHROMIUM,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            f"--user-data-dir={tmp_path}",
            "--dump-dom",
            (out / "report.html").resolve().as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    ).stdout
    drawn = [int(v) for v in re.findall(r'data-drawn="(\d+)"', dom)]
    implant = np.load(out / "runs" / "dorsal-spider--max-grip--baseline" / "implant.npz")
    assert drawn == [min(len(implant["triangles"]), MAX_TRIANGLES)]


def test_the_study_file_is_what_results_json_says(resumed):
    results, _, _ = resumed
    study = results["study"]
    assert study["name"] == "mini" and study["resolution"] == "demo"
    assert study["mesh"]["mesh_size"] == 5.0
    assert results["schema_version"] == 1
    assert set(results["plugins"]) >= {"vsurgery", "vsurgery-wrist", "vsurgery-fca-plates"}
