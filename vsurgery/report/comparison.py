"""What a study's results say: the side-by-side tables and the verdict, from numbers alone.

`comparison_rows` gives one row per solved run of the baseline (construct x load case) with
the implant's peak von Mises stress (raw and filtered), the load shares and the checks;
`verdict` writes the paragraph that answers the surgeon's question: under each load case,
which construct's implant carries the lower filtered peak, by how much, whether the
ranking holds in every variation of the study, whether the hot spot (the mean over the
implant's most stressed volume, which does not grow with the implant's mesh as the peak
does) ranks the constructs the same way, and, where the bones were meshed coarsely, that
the ranking says little.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

#: The construct that is the anatomy without surgery.
HEALTHY = "healthy"
#: The variation that changes nothing.
BASELINE = "baseline"
#: Bones meshed coarser than this (mm) leave the implant's stresses to the mesh: at 5 mm,
#: two meshings of the radial construct under the grip (fTetWild's differ from run to
#: run) gave implant peaks of 63 and 151 MPa and hot spots of 25 and 53 MPa: the bone's
#: elements there are twice the screws' diameter (docs/evaluation.md).
COARSE_BONES_MM = 2.5


def solved(results: Mapping[str, Any], variation: str | None = BASELINE) -> list[dict]:
    """Return the solved runs (of `variation`; None: of every variation)."""
    return [
        r
        for r in results["runs"]
        if r["status"] == "solved" and (variation is None or r["variation"] == variation)
    ]


def failed(results: Mapping[str, Any]) -> list[dict]:
    """Return the runs that failed, with their errors."""
    return [r for r in results["runs"] if r["status"] != "solved"]


def peak(run: Mapping[str, Any], which: str = "filtered") -> float | None:
    """Return the run's implant peak von Mises stress, MPa (None without an implant)."""
    implant = run["metrics"].get("implant")
    return None if implant is None else float(implant["peak_von_mises_MPa"][which])


def hot_spot(run: Mapping[str, Any]) -> float | None:
    """Return the run's implant hot-spot stress, MPa: the mean von Mises over its most
    stressed volume (`vsurgery.report.evaluation.hot_spot`; None without an implant, or
    for a run evaluated before it was read)."""
    implant = run["metrics"].get("implant")
    spot = None if implant is None else implant.get("hot_spot")
    return None if spot is None else float(spot["implant_MPa"])


def comparison_rows(results: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Return one row per baseline run: construct, load case, peaks, where the filtered
    peak is, what the filter dropped, load shares, equilibrium."""
    rows = []
    for run in solved(results):
        m = run["metrics"]
        implant = m.get("implant")
        rows.append(
            {
                "construct": run["construct"],
                "load_case": run["load_case"],
                "peak_raw_MPa": peak(run, "raw"),
                "peak_filtered_MPa": peak(run, "filtered"),
                "hot_spot_MPa": hot_spot(run),
                "peak_at": None
                if implant is None
                else f"{implant['peak']['filtered']['part']}, {implant['peak']['filtered']['at']}",
                "dropped": None
                if implant is None
                else (
                    implant["filter"]["elements_dropped"],
                    implant["filter"]["share_dropped"],
                ),
                "load_share": m["load_share"],
                "literature": {
                    k: v["literature_percent"] for k, v in m["load_share_detail"].items()
                },
                "checks": {k: v["passed"] for k, v in m["load_share_detail"].items()},
                "equilibrium_error": m["equilibrium_error"],
                "increments": m["solver"]["increments"],
            }
        )
    return rows


def rankings(
    results: Mapping[str, Any],
    variation: str = BASELINE,
    measure: Callable[[Mapping[str, Any]], float | None] = peak,
) -> dict[str, list]:
    """Return, per load case, the implant constructs ordered by `measure` (the filtered
    peak; `hot_spot`), lowest first, as (construct, MPa)."""
    ranked: dict[str, list] = {}
    for run in solved(results, variation):
        value = measure(run)
        if run["construct"] == HEALTHY or value is None:
            continue
        ranked.setdefault(run["load_case"], []).append((run["construct"], value))
    return {case: sorted(v, key=lambda item: item[1]) for case, v in ranked.items()}


def verdict(results: Mapping[str, Any]) -> list[str]:
    """Return the verdict's sentences (see the module)."""
    sentences = []
    base = rankings(results)
    variations = [v["name"] for v in results["study"]["variations"]]
    for case, ranked in sorted(base.items()):
        if len(ranked) < 2:
            sentences.append(
                f"Under {case}, only {ranked[0][0] if ranked else 'no construct'} was solved: "
                "no comparison."
            )
            continue
        (best, low), (second, high) = ranked[0], ranked[1]
        share = (high - low) / high if high > 0 else 0.0
        sentence = (
            f"Under {case}, the {best} construct's implant carries the lower peak von Mises "
            f"stress after the artefact filter: {low:.0f} MPa against {high:.0f} MPa for the "
            f"{second} construct, {share:.0%} lower."
        )
        spots = rankings(results, measure=hot_spot).get(case, [])
        if len(spots) >= 2:
            (cool, a), (hot, b) = spots[0], spots[1]
            volume = next(
                r["metrics"]["implant"]["hot_spot"]["volume_mm3"]
                for r in solved(results)
                if r["load_case"] == case and hot_spot(r) is not None
            )
            sentence += (
                f" By the hot spot (the mean over the implant's most stressed {volume:g} "
                "mm^3, which, unlike the peak, does not grow as the implant's mesh is "
                "refined), "
                + (
                    f"the {cool} construct is lower too: {a:.0f} against {b:.0f} MPa."
                    if cool == best
                    else f"the order is the other way round: the {cool} construct's is "
                    f"{a:.0f} MPa against {b:.0f} MPa for the {hot} construct, so the peaks' "
                    "ranking is not one the mesh can be trusted with."
                )
            )
        held, tried = [], []
        for name in variations:
            other = rankings(results, name).get(case)
            if other and len(other) >= 2:
                tried.append(name)
                if other[0][0] == best:
                    held.append(name)
        if tried:
            if len(held) == len(tried):
                sentence += f" The ranking holds in every variation ({', '.join(tried)})."
            else:
                lost = [n for n in tried if n not in held]
                sentence += f" The ranking changes in {', '.join(lost)}."
        sentences.append(sentence)
    bones = results["study"].get("mesh", {}).get("mesh_size")
    ranked_any = any(len(ranked) >= 2 for ranked in base.values())
    if ranked_any and bones is not None and bones > COARSE_BONES_MM:
        sentences.append(
            f"The bones were meshed at {bones:g} mm, coarser than {COARSE_BONES_MM:g} mm: "
            "there the implant's stresses follow the mesh more than the construct (at 5 mm "
            "two meshings of one construct gave implant peaks of 63 and 151 MPa), so these "
            "rankings do not yet say which construct is better; the load shares moved by "
            "up to 2 points."
        )
    healthy = [r for r in solved(results) if r["construct"] == HEALTHY]
    for run in healthy:
        checks = run["metrics"]["load_share_detail"]
        verdicts = [
            f"{group} {'within' if c['passed'] else 'outside'} 10 points of the literature"
            for group, c in checks.items()
            if c["passed"] is not None
        ]
        if verdicts:
            sentences.append(
                f"The healthy wrist under {run['load_case']}: load shares "
                + ", ".join(verdicts)
                + "."
            )
    if failed(results):
        sentences.append(
            f"{len(failed(results))} run(s) failed and are left out: "
            + "; ".join(f"{r['id']} ({r['error']})" for r in failed(results))
        )
    return sentences


def share_text(shares: Mapping[str, Mapping[str, float]]) -> str:
    """Return load shares as ``radius 78 / ulna 22; ...`` (percent)."""
    return "; ".join(
        " / ".join(f"{k} {v:.0f}" for k, v in group.items()) for group in shares.values()
    )
