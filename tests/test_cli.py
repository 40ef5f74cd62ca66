"""The command line: help, version, plugin listing, exit codes and messages."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from vsurgery import __version__
from vsurgery.cli import build_parser, main


def run_cli(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    """Run ``python -m vsurgery ARGS`` as a user would, capturing its output."""
    return subprocess.run(
        [sys.executable, "-m", "vsurgery", *args], capture_output=True, text=True, env=env
    )


def test_version(capsys):
    with pytest.raises(SystemExit) as exited:
        main(["--version"])
    assert exited.value.code == 0
    assert capsys.readouterr().out.strip() == f"vsurgery {__version__}"


def test_every_subcommand_has_help(capsys):
    parser = build_parser()
    commands = parser._subparsers._group_actions[0].choices
    assert commands, "no subcommands registered"
    for name in commands:
        with pytest.raises(SystemExit) as exited:
            main([name, "--help"])
        assert exited.value.code == 0
        assert f"usage: vsurgery {name}" in capsys.readouterr().out


def test_plugins_lists_each_hook_with_distributions(capsys):
    assert main(["plugins"]) == 0
    out = capsys.readouterr().out
    for hook in (
        "vsurgery_importers",
        "vsurgery_implants",
        "vsurgery_ligament_models",
        "vsurgery_ligament_sets",
        "vsurgery_materials",
        "vsurgery_solvers",
        "vsurgery_reporters",
    ):
        assert hook in out
    assert "wrist-carpal" in out.split("vsurgery_ligament_sets")[1].split("vsurgery_")[0]
    assert "dorsal-spider" in out and "(vsurgery-fca-plates 0.1.0)" in out
    assert "linear-elastic" in out and f"(vsurgery {__version__})" in out


def test_plugins_json_and_block(capsys):
    assert main(["--block", "fca-plates", "plugins", "--json"]) == 0
    listing = json.loads(capsys.readouterr().out)
    names = {row["name"]: row for row in listing["plugins"]}
    assert "dorsal-spider" not in names
    assert names["max-grip"]["distribution"] == "vsurgery-wrist"
    assert listing["failed"] == []


def test_a_blocked_plugin_stays_out_of_a_plan(tmp_path, capsys):
    # The CLI's one registry reaches the plan's anatomy: with the wrist plugin blocked, no
    # importer reads "wrist".
    plan = Path(__file__).parents[1] / "docs" / "plans" / "fca-dorsal.toml"
    assert main(["--block", "wrist", "plan", str(plan), "--out", str(tmp_path / "out")]) == 2
    assert "no importer reads 'wrist'" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_a_broken_plugin_is_listed_as_failed(make_distribution, capsys):
    make_distribution(
        "broken-plugin",
        "0.3",
        {"broken": "broken_cli_mod"},
        {"broken_cli_mod": "raise ImportError('needs libfoo')\n"},
    )
    assert main(["plugins"]) == 0
    out = capsys.readouterr().out
    assert "failed: plugin 'broken' from broken-plugin 0.3: ImportError: needs libfoo" in out


def test_unknown_command_exits_2_with_usage():
    result = run_cli("operate")
    assert result.returncode == 2
    assert "invalid choice: 'operate'" in result.stderr


def test_user_errors_exit_2_in_one_line_without_traceback(make_distribution, tmp_path):
    # A plugin whose hook raises a user-facing error: the CLI must show only the message.
    env = _env_with_site(
        make_distribution,
        "angry_cli_mod",
        """
        from vsurgery import hookimpl
        from vsurgery.plugins.types import ImplantFamily

        @hookimpl
        def vsurgery_implants():
            yield ImplantFamily(name="dorsal-spider", description="a clash", build=None)
        """,
    )
    result = run_cli("plugins", env=env)
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) <= 2
    assert lines[0].startswith("vsurgery: error: two plugins provide the implant 'dorsal-spider'")

    debug = run_cli("--debug", "plugins", env=env)
    assert debug.returncode != 0
    assert "Traceback" in debug.stderr and "PluginError" in debug.stderr


def _env_with_site(make_distribution, module: str, source: str) -> dict[str, str]:
    import os

    info = make_distribution("angry-plates", "1.0", {"angry": module}, {module: source})
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(info.parent), env.get("PYTHONPATH", "")])
    return env


def test_a_library_warning_reaches_the_user_as_one_line(make_distribution):
    env = _env_with_site(
        make_distribution,
        "warning_cli_mod",
        """
        import warnings

        from vsurgery import hookimpl

        @hookimpl
        def vsurgery_implants():
            warnings.warn("invalid value encountered in divide", RuntimeWarning)
            yield from ()
        """,
    )
    result = run_cli("plugins", env=env)
    assert result.returncode == 0
    assert result.stderr == (
        "vsurgery: WARNING: invalid value encountered in divide (RuntimeWarning in "
        "warning_cli_mod.py, line 8; please report it)\n"
    )
    debug = run_cli("--debug", "plugins", env=env)  # as Python shows it, with its source
    assert "RuntimeWarning: invalid value encountered in divide" in debug.stderr
