"""Figures of the chase study: the turn-distance histogram (paper Fig. 5) and an example run
(paper Fig. 4). Headless PNGs through :mod:`curvitrack.plotting`."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.ticker import FormatStrFormatter

from curvitrack.control.mission_types import EventKind
from curvitrack.plotting import new_figure, save_figure

if TYPE_CHECKING:
    from curvitrack.studies.chase_study import ChaseStudyResult

#: histogram bin width of the horizontal UAV-deck distance [m] and the smallest axis range [m]
#: (the axis reaches the 99th percentile; larger values count in the last bin).
BIN_WIDTH = 0.05
MIN_RANGE = 1.5


def _bin_edges(samples: list[np.ndarray]) -> np.ndarray:
    pooled = np.concatenate(samples) if samples else np.zeros(0)
    top = MIN_RANGE if pooled.size == 0 else max(MIN_RANGE, float(np.quantile(pooled, 0.99)))
    return np.arange(0.0, np.ceil(top / BIN_WIDTH) * BIN_WIDTH + 1e-9, BIN_WIDTH)


def write_histogram(path: str | Path, result) -> Path:
    """Share of turn ticks per distance bin, one bar series per method, with the 0.5 m and
    1.0 m marks and each method's median (paper Fig. 5)."""
    fig, (ax,) = new_figure(width=7.0, height=4.2)
    methods = list(result.summaries)
    pooled = {m: np.concatenate([r.turn_distances for r in result.records[m]]) for m in methods}
    edges = _bin_edges(list(pooled.values()))
    width = BIN_WIDTH / max(1, len(methods))
    for k, method in enumerate(methods):
        distances = pooled[method]
        if distances.size == 0:
            continue
        counts, _ = np.histogram(np.minimum(distances, edges[-1] - 1e-9), edges)
        share = counts / distances.size
        s = result.summaries[method]
        bars = ax.bar(
            edges[:-1] + k * width,
            share,
            width=width,
            align="edge",
            label=f"{method}: median {s.median_turn_distance:.2f} m, "
            f"{100 * s.within_1_0:.0f} % within 1.0 m",
        )
        ax.axvline(s.median_turn_distance, color=bars.patches[0].get_facecolor(), ls="--", lw=1)
    for mark in (0.5, 1.0):
        ax.axvline(mark, color="0.4", lw=0.8, ls=":")
    c = result.config
    ax.set_xlabel("horizontal UAV-deck distance while following in turns [m]")
    ax.set_ylabel("share of control ticks")
    ax.set_title(
        f"triangle, {c.chase.vessel} at {c.chase.speed:g} m/s, "
        f"|yaw rate| > {c.turn_rate_threshold:g} rad/s"
    )
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return save_figure(fig, path)


#: the mission events marked on an attempt's paths, and their marker styles
_EVENT_STYLES = {EventKind.LANDING_STARTED: "gv", EventKind.ABORT: "rx", EventKind.LOST: "m."}


def draw_attempt_paths(ax, run, title: str) -> None:
    """The deck's and the UAV's xy paths of one attempt's run, with the landing request, aborts
    and the touchdown or crash marked."""
    ax.plot(run.deck[:, 0], run.deck[:, 1], "-", color="0.3", lw=1.5, label="USV deck")
    ax.plot(run.uav[:, 0], run.uav[:, 1], "-", lw=1.0, label="UAV")
    for event in run.events:
        style = _EVENT_STYLES.get(event.kind)
        if style is not None:
            k = min(int(np.searchsorted(run.t, event.t)), len(run.t) - 1)
            ax.plot(run.uav[k, 0], run.uav[k, 1], style, ms=7, label=str(event.kind))
    if run.contact is not None:
        marker = "g*" if run.contact.success else "r*"
        ax.plot(run.uav[-1, 0], run.uav[-1, 1], marker, ms=14, label=run.contact.kind)
    handles, labels = ax.get_legend_handles_labels()
    unique = dict(zip(labels, handles, strict=True))
    ax.legend(unique.values(), unique.keys(), fontsize=7, loc="best")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.set_xlabel("x east [m]")
    ax.set_ylabel("y north [m]")
    ax.set_title(title)


def write_example_figure(path: str | Path, result) -> Path:
    """xy paths of the deck and the UAV in one example attempt per method, with the landing
    request, aborts and the touchdown or crash marked (paper Fig. 4)."""
    methods = [m for m in result.summaries if m in result.examples]
    fig, axes = new_figure(max(1, len(methods)), width=5.5, height=5.2)
    for ax, method in zip(axes, methods, strict=False):
        run = result.examples[method]
        record = next(r for r in result.records[method] if r.seed == run.seed)
        title = f"{method}, attempt {record.index} (seed {record.seed}): {record.outcome}"
        draw_attempt_paths(ax, run, title)
    return save_figure(fig, path)


def write_speed_figure(path: str | Path, studies: list[tuple[float, ChaseStudyResult]]) -> Path:
    """Chase studies at several vessel speeds [m/s]: median turn distance (bars: quartiles) and
    landing success (bars: 95 % Wilson interval) of each method against the speed."""
    fig, (tracking, landing) = new_figure(2, width=5.2, height=4.2)
    speeds = np.array([speed for speed, _ in studies])
    methods = list(dict.fromkeys(m for _, result in studies for m in result.summaries))
    step = 0.03 * (np.ptp(speeds) or 1.0)
    for k, method in enumerate(methods):
        shift = (k - (len(methods) - 1) / 2.0) * step
        rows = [(v, r) for v, r in studies if method in r.summaries]
        x = np.array([v for v, _ in rows]) + shift
        quartiles = []
        for _, result in rows:
            pooled = np.concatenate([a.turn_distances for a in result.records[method]])
            empty = np.full(3, np.nan)
            quartiles.append(np.quantile(pooled, [0.25, 0.5, 0.75]) if pooled.size else empty)
        q = np.array(quartiles)
        tracking.errorbar(x, q[:, 1], yerr=[q[:, 1] - q[:, 0], q[:, 2] - q[:, 1]], fmt="o-",
                          capsize=3, label=method)  # fmt: skip
        summaries = [r.summaries[method] for _, r in rows]
        rate = np.array([100 * s.counts["success"] / s.attempts for s in summaries])
        low = np.array([100 * s.success_interval[0] for s in summaries])
        high = np.array([100 * s.success_interval[1] for s in summaries])
        landing.errorbar(x, rate, yerr=[rate - low, high - rate], fmt="o-", capsize=3,
                         label=method)  # fmt: skip
    tracking.axhline(0.5, color="0.4", lw=0.8, ls=":")
    tracking.set_yscale("log")  # 0.25 vs 0.37 m and a lost deck metres away on one axis
    for axis in (tracking.yaxis.set_major_formatter, tracking.yaxis.set_minor_formatter):
        axis(FormatStrFormatter("%.2g"))
    tracking.set_ylabel("median UAV-deck distance in turns [m]")
    tracking.set_title("tracking in turns (bars: quartiles)")
    landing.set_ylabel("successful first landings [%]")
    landing.set_ylim(-5, 105)
    landing.set_title("landing (bars: 95 % Wilson interval)")
    for ax in (tracking, landing):
        ax.set_xlabel("vessel speed [m/s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    return save_figure(fig, path)
