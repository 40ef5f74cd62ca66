"""``vsurgery solve``: a hand-written deck through each solver, the same files each time."""

import json
import shutil
from pathlib import Path

import meshio
import numpy as np
import pytest
from test_cli import run_cli

from vsurgery.cli import main

DATA = Path(__file__).parent / "data"


@pytest.mark.parametrize("solver", ["embedded", "calculix"])
def test_solve_writes_vtu_and_json_keyed_by_deck_numbers(tmp_path, capsys, solver):
    if solver == "calculix" and shutil.which("ccx") is None:
        pytest.skip("ccx is not installed")
    out = tmp_path / "out"
    assert main(["solve", str(DATA / "bar-c3d8.inp"), "--solver", solver, "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert f"solved by {solver}" in captured.out
    if solver == "embedded":  # one line an increment as it converges; no Newton detail
        assert "vsurgery: step 'step-1' increment 1: t = 1 s" in captured.err
        assert "iteration 1:" not in captured.err
    record = json.loads((out / "solution.json").read_text())
    # bar in tension (the deck's comment): u_x = 0.1 mm at the tip, sigma_xx = 10 MPa
    assert sorted(record["node_print"]["TIP"]["U"]) == ["21", "22", "23", "24"]
    np.testing.assert_allclose(
        record["node_print"]["TIP"]["U"]["23"], [0.1, -0.003, -0.003], atol=1e-6
    )
    np.testing.assert_allclose(
        sum(np.array(v) for v in record["node_print"]["LEFT"]["RF"].values()),
        [-10, 0, 0],
        atol=1e-6,
    )
    stresses = record["element_print"]["MIDDLE"]["S"]
    assert sorted(stresses) == ["2", "3", "4"]
    np.testing.assert_allclose(np.array(stresses["3"])[:, 0], 10.0, rtol=1e-6)
    assert record["solver"] == solver and record["log"]
    mesh = meshio.read(out / "solution.vtu")
    assert mesh.point_data["node_id"].tolist() == list(range(1, 25))
    assert mesh.cell_data["element_id"][0].tolist() == [1, 2, 3, 4, 5]
    np.testing.assert_allclose(mesh.point_data["von_mises"], 10.0, rtol=1e-4)


def test_an_unsupported_keyword_is_a_two_line_error(tmp_path):
    deck = tmp_path / "bad.inp"
    deck.write_text((DATA / "bar-c3d8.inp").read_text().replace("*STATIC", "*FREQUENCY"))
    done = run_cli("solve", str(deck), "--out", str(tmp_path / "out"))
    assert done.returncode == 2
    assert "keyword *FREQUENCY is not supported" in done.stderr
    assert f"{deck}:" in done.stderr and "Traceback" not in done.stderr
    assert not (tmp_path / "out").exists()


def test_an_unknown_solver_lists_the_known_ones(tmp_path):
    done = run_cli(
        "solve", str(DATA / "bar-c3d8.inp"), "--solver", "abaqus", "--out", str(tmp_path / "out")
    )
    assert done.returncode == 2
    assert "unknown solver 'abaqus'" in done.stderr and "calculix" in done.stderr


def test_a_deck_beyond_the_size_limit_is_refused_unless_raised(tmp_path):
    # bar-c3d8.inp has 24 nodes (lines 6 to 29) and 5 elements: a limit of 10 nodes stops
    # the reader at the 11th node's line; raised, the deck solves
    deck = DATA / "bar-c3d8.inp"
    done = run_cli("solve", str(deck), "--max-nodes", "10", "--out", str(tmp_path / "out"))
    assert done.returncode == 2 and not (tmp_path / "out").exists()
    assert done.stderr == (
        f"vsurgery: error: {deck}:16: the deck defines more than 10 nodes, the reader's limit "
        "(far beyond a model solved here); if it is meant, raise the limit (vsurgery solve "
        "--max-nodes N, read_deck(max_nodes=N)), or solve it with ccx itself\n"
    )
    done = run_cli("solve", str(deck), "--max-elements", "4", "--out", str(tmp_path / "out"))
    assert done.returncode == 2 and f"{deck}:35: the deck defines more than 4 elements" in (
        done.stderr
    )
    done = run_cli("solve", str(deck), "--max-nodes", "24", "--out", str(tmp_path / "out"))
    assert done.returncode == 0
