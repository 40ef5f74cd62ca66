"""What the core's reporters write: ``results-json``, ``markdown`` and ``html``.

Each reporter (registered by `vsurgery.report.reporters`) writes files from what
results.json holds (`vsurgery.study.runner.run_study`) into the study's output folder,
where the runs' files are under ``runs/ID/``. The report says which wrist and which
resolution it used, which artefact filter it applied and what that dropped, shows the
construct x load case tables, the figures (`vsurgery.report.figures`) and the verdict
(`vsurgery.report.comparison.verdict`); the HTML is one self-contained file (figures
inline, an interactive 3-D view of each implant by `vsurgery.report.viewer`, no network).
"""

from __future__ import annotations

import base64
import html
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from vsurgery.io import atomic_write_text, write_json
from vsurgery.report.comparison import comparison_rows, failed, peak, share_text, solved, verdict
from vsurgery.report.figures import draw_figures


def write_results_json(results: Mapping[str, Any], out_dir: Path) -> list[Path]:
    """Write ``results.json``: every number of the study (docs/study.md)."""
    return [write_json(out_dir / "results.json", results)]


def _number(value: float | None, digits: int = 0) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def _table(results: Mapping[str, Any]) -> tuple[list[str], list[list[str]]]:
    head = [
        "construct",
        "load case",
        "implant peak raw (MPa)",
        "filtered (MPa)",
        "filtered peak at",
        "hot spot (MPa)",
        "dropped by the filter",
        "load shares (%)",
        "literature (%)",
        "equilibrium error",
    ]
    rows = []
    for row in comparison_rows(results):
        dropped = row["dropped"]
        literature = {k: v for k, v in row["literature"].items() if v}
        rows.append(
            [
                row["construct"],
                row["load_case"],
                _number(row["peak_raw_MPa"]),
                _number(row["peak_filtered_MPa"]),
                row["peak_at"] or "-",
                _number(row["hot_spot_MPa"]),
                "-" if dropped is None else f"{dropped[0]} elements ({dropped[1]:.2%})",
                share_text(row["load_share"]),
                share_text(literature) or "-",
                f"{row['equilibrium_error']:.2%}",
            ]
        )
    return head, rows


def _sensitivity_rows(results: Mapping[str, Any]) -> list[list[str]]:
    rows = []
    for run in solved(results, None):
        if run["variation"] == "baseline" or peak(run) is None:
            continue
        base = next(
            (
                peak(r)
                for r in solved(results)
                if (r["construct"], r["load_case"]) == (run["construct"], run["load_case"])
            ),
            None,
        )
        change = "-" if not base else f"{(peak(run) - base) / base:+.1%}"
        rows.append(
            [run["construct"], run["load_case"], run["variation"], _number(peak(run)), change]
        )
    return rows


def _about(results: Mapping[str, Any]) -> list[str]:
    study = results["study"]
    mesh = study["mesh"]
    rule = study["artefact_filter"] or {"rule": "interface", "threshold_MPa": 500.0}
    filter_text = {
        "interface": f"elements above {rule.get('threshold_MPa', 500.0):g} MPa touching the "
        "bonded plate-screw interface are left out of the filtered peak",
        "percentile": f"elements above the {rule.get('percentile', 99.0):g}th percentile of "
        "the implant's element stresses are left out of the filtered peak",
        "none": "no elements are left out",
    }[rule.get("rule", "interface")]
    return [
        f"Anatomy: {study['anatomy']}. Resolution: {study['resolution']} (bones at "
        f"{mesh['mesh_size']:g} mm, implants at {mesh['implant_mesh_size']:g} mm). Solver: "
        f"{study['solver']}. vsurgery {results['vsurgery']}; plugins "
        + ", ".join(f"{k} {v}" for k, v in results["plugins"].items())
        + ".",
        f"Artefact filter: {rule.get('rule', 'interface')}: {filter_text}.",
        f"{len(results['runs'])} runs, {len(failed(results))} failed; "
        f"{sum(1 for r in results['runs'] if r.get('cached'))} read from the cache.",
    ]


def write_markdown(results: Mapping[str, Any], out_dir: Path) -> list[Path]:
    """Write ``report.md`` beside the figures it shows."""
    figures = draw_figures(results, out_dir)
    study = results["study"]
    lines = [f"# {study['title'] or study['name']}", ""]
    lines += [*_about(results), ""]
    lines += ["## Verdict", "", " ".join(verdict(results)), ""]
    head, rows = _table(results)
    lines += ["## Constructs under each load case", ""]
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    sensitivity = _sensitivity_rows(results)
    if sensitivity:
        lines += ["", "## Sensitivity", ""]
        lines += [
            "| construct | load case | variation | filtered peak (MPa) | change |",
            "|---|---|---|---|---|",
        ]
        lines += ["| " + " | ".join(r) + " |" for r in sensitivity]
    lines += ["", "## Figures", ""]
    for name, path in figures.items():
        lines += [f"![{name}]({path.relative_to(out_dir).as_posix()})", ""]
    for run in failed(results):
        lines += [f"- run {run['id']} failed: {run['error']}"]
    path = out_dir / "report.md"
    atomic_write_text(path, "\n".join(lines) + "\n")
    return [path, *figures.values()]


def _inline_png(path: Path) -> str:
    return "data:image/png;base64," + base64.b64encode(path.read_bytes()).decode()


def write_html(results: Mapping[str, Any], out_dir: Path) -> list[Path]:
    """Write ``report.html``: one file, figures and 3-D views inline, no network."""
    from vsurgery.report.viewer import viewer_section

    figures = draw_figures(results, out_dir)
    study = results["study"]
    esc = html.escape
    title = esc(study["title"] or study["name"])
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{title}</title>",
        "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em}"
        "table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #bbb;"
        "padding:3px 6px;text-align:left}img{max-width:100%}canvas{border:1px solid #ccc}"
        "</style></head><body>",
        f"<h1>{title}</h1>",
    ]
    parts += [f"<p>{esc(p)}</p>" for p in _about(results)]
    parts += ["<h2>Verdict</h2>", f"<p>{esc(' '.join(verdict(results)))}</p>"]
    head, rows = _table(results)
    parts.append("<h2>Constructs under each load case</h2><table><tr>")
    parts += [f"<th>{esc(h)}</th>" for h in head]
    parts.append("</tr>")
    parts += ["<tr>" + "".join(f"<td>{esc(c)}</td>" for c in r) + "</tr>" for r in rows]
    parts.append("</table>")
    sensitivity = _sensitivity_rows(results)
    if sensitivity:
        parts.append(
            "<h2>Sensitivity</h2><table><tr><th>construct</th><th>load case</th>"
            "<th>variation</th><th>filtered peak (MPa)</th><th>change</th></tr>"
        )
        parts += ["<tr>" + "".join(f"<td>{esc(c)}</td>" for c in r) + "</tr>" for r in sensitivity]
        parts.append("</table>")
    parts.append("<h2>Figures</h2>")
    for name, path in figures.items():
        parts.append(f'<figure><img alt="{esc(name)}" src="{_inline_png(path)}"></figure>')
    parts.append(viewer_section(results, out_dir))
    if failed(results):
        parts.append("<h2>Failed runs</h2><ul>")
        parts += [f"<li>{esc(r['id'])}: {esc(r['error'])}</li>" for r in failed(results)]
        parts.append("</ul>")
    parts.append("</body></html>")
    path = out_dir / "report.html"
    atomic_write_text(path, "\n".join(parts) + "\n")
    return [path]
