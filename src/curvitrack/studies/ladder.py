"""The ladder of conditions in the studies (docs/simulator.md, "Ladder of conditions").

A rung (:func:`curvitrack.sim.conditions.conditions`) fixes the waves, the disturbances on the
hull and the UAV's localisation error. This module turns a rung into the prediction study's
:class:`~curvitrack.studies.prediction_cases.CaseSettings` fields and the chase study's
:class:`~curvitrack.studies.chase_study.ChaseStudyConfig` fields (one place for both the CLI and
``reproduce``), and reports the prediction study over the rungs: Table I per rung beside the
paper's, and the figure of each method's 1 s mean error against the rung.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from curvitrack.io.markdown import markdown_table
from curvitrack.sim.conditions import Conditions
from curvitrack.studies.chase_study import ChaseStudyConfig
from curvitrack.studies.prediction_study import PAPER_TABLE, StudyResult

#: the rungs in order of difficulty (sim/conditions.py)
RUNGS = ("ideal", "vrx", "rough")


def prediction_values(rung: Conditions) -> dict[str, Any]:
    """The :class:`CaseSettings` fields a rung sets: waves, hull disturbances, UAV error."""
    return {
        "sea_state": rung.sea_state,
        "disturbances": rung.disturbances.model_dump(),
        "localisation": rung.localisation.model_dump(),
    }


def chase_values(rung: Conditions) -> dict[str, Any]:
    """The :class:`ChaseStudyConfig` fields a rung sets: its waves, the disturbances of the
    vessel's run and the UAV's localisation error."""
    return {
        "chase": {
            "sea_state": rung.sea_state,
            "vessel_sim": {"disturbances": rung.disturbances.model_dump()},
            "localisation": rung.localisation.model_dump(),
        },
    }


def chase_rung(config: ChaseStudyConfig) -> str:
    """The name of the rung whose waves, hull disturbances and UAV error ``config`` has, or
    "custom" if it matches none (for the reports' headings)."""
    from curvitrack.sim.conditions import conditions

    chase = config.chase
    world = (chase.sea_state, chase.vessel_sim.disturbances, chase.localisation)
    for name in RUNGS:
        rung = conditions(name)
        if world == (rung.sea_state, rung.disturbances, rung.localisation):
            return name
    return "custom"


def ladder_table_markdown(results: Mapping[str, StudyResult]) -> str:
    """Table I on each rung: mean / max / std [m] per method and horizon, the paper's beside."""
    header = (
        "conditions",
        "horizon",
        "method",
        "mean [m]",
        "max [m]",
        "std [m]",
        "paper mean / max / std",
    )
    rows = []
    for rung, result in results.items():
        for horizon, per_method in result.stats.items():
            for method, s in per_method.items():
                paper = PAPER_TABLE.get(method, {}).get(horizon)
                cited = " / ".join(f"{v:.2f}" for v in paper) if paper else "-"
                rows.append(
                    (
                        f"`{rung}`",
                        f"{horizon:g} s",
                        method,
                        f"{s.mean:.3f}",
                        f"{s.max:.3f}",
                        f"{s.std:.3f}",
                        cited,
                    )
                )
    return markdown_table(header, rows) + "\n"


def write_ladder_figure(
    path: Path, results: Mapping[str, StudyResult], horizon: float = 1.0
) -> Path:
    """Each method's mean xy error ``horizon`` seconds ahead against the rung (log scale), the
    paper's Table I means as dashed lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from curvitrack.plotting import save_figure

    rungs = list(results)
    methods = list(next(iter(results.values())).stats[horizon])
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for method in methods:
        means = [results[r].stats[horizon][method].mean for r in rungs]
        (line,) = ax.plot(rungs, means, marker="o", label=method)
        paper = PAPER_TABLE.get(method, {}).get(horizon)
        if paper:
            ax.axhline(paper[0], color=line.get_color(), ls="--", lw=0.8)
    ax.set_yscale("log")
    ax.set_xlabel("conditions (docs/simulator.md)")
    ax.set_ylabel(f"mean xy error {horizon:g} s ahead [m]")
    ax.set_title("prediction error against the ladder (dashed: the paper's Table I)")
    ax.legend(fontsize=8)
    return save_figure(fig, path, dpi=120)
