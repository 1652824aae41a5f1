"""The camera study's numbers, report and figures (:mod:`curvitrack.studies.camera_study`)."""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from curvitrack.io.files import write_text
from curvitrack.io.markdown import markdown_table
from curvitrack.studies.camera_statistics import ChainStatistics, chain_statistics, refit_model

if TYPE_CHECKING:
    from curvitrack.studies.camera_study import CameraStudyRuns

#: the refit must match the rendered chain within this relative difference (the study's goal)
MATCH_TOLERANCE = 0.25


def _edges(runs: CameraStudyRuns) -> np.ndarray:
    config = runs.config
    top = max(config.ranges) + 2.0 * config.range_window + config.bin_width
    return np.arange(0.0, top, config.bin_width)


def refit_of(runs: CameraStudyRuns) -> dict[str, Any]:
    """The noise model's ``apriltag`` fields refitted to the "render" range flights' frames."""
    chase = runs.runs[0].study.chase
    return refit_model(
        runs.frames("render", "flight"), _edges(runs), runs.config.outlier_heading,
        chase.camera_chain.intrinsics, chase.sensor_suite.apriltag.camera.max_range,
    )  # fmt: skip


def statistics(runs: CameraStudyRuns) -> dict[str, ChainStatistics]:
    """Each mode's :class:`ChainStatistics` over the range flights."""
    c = runs.config
    modes = dict.fromkeys(r.mode for r in runs.runs)
    return {
        mode: chain_statistics(runs.frames(mode, "flight"), c.ranges, c.range_window,
                               c.outlier_heading)
        for mode in modes
    }  # fmt: skip


def _relative(a: float, b: float) -> float:
    if not (math.isfinite(a) and math.isfinite(b)) or b == 0.0:
        return math.nan
    return abs(a - b) / abs(b)


def match_rows(stats: dict[str, ChainStatistics]) -> list[tuple[str, float, float, float, float]]:
    """(quantity, model, render, refit, |refit - render| / render) of the goal's quantities."""
    model, render, refit = stats["model"], stats["render"], stats.get("model-refit")
    rows = []
    for r, value in render.position_error_m.items():
        fitted = refit.position_error_m[r] if refit else math.nan
        rows.append((f"median position error at {r:g} m [m]", model.position_error_m[r], value,
                     fitted, _relative(fitted, value)))  # fmt: skip
    for name, attribute in (("detection rate in view", "detection_rate_in_view"),
                            ("outlier rate", "outlier_rate")):  # fmt: skip
        value = getattr(render, attribute)
        fitted = getattr(refit, attribute) if refit else math.nan
        rows.append((name, getattr(model, attribute), value, fitted, _relative(fitted, value)))
    return rows


def _f(value: float, digits: int = 4) -> str:
    return "-" if not math.isfinite(value) else f"{value:.{digits}f}"


#: bins of the error breakdowns: the UAV's horizontal speed [m/s] and its tilt [deg]
SPEED_EDGES = (0.0, 2.0, 3.0, 3.5, 4.0, 4.5, 8.0)
TILT_EDGES = (0.0, 3.0, 6.0, 10.0, 15.0, 45.0)


def breakdown_rows(runs: CameraStudyRuns, column: str, edges: tuple[float, ...]) -> list[list[str]]:
    """Per mode: the median position error [mm] of the range flights' frames at the first
    compared range (+- the window) in each bin of ``column`` ("uav_speed" or "tilt_deg")."""
    c = runs.config
    centre = c.ranges[0]
    rows = []
    for mode in dict.fromkeys(r.mode for r in runs.runs):
        frames = runs.frames(mode, "flight")
        near = np.abs(frames.range - centre) <= c.range_window
        values = getattr(frames, column)
        cells = [mode]
        for low, high in itertools.pairwise(edges):
            inside = near & (values >= low) & (values < high) & np.isfinite(frames.position_error)
            cells.append(
                f"{1e3 * float(np.median(frames.position_error[inside])):.2f} ({int(inside.sum())})"
                if inside.sum() >= 5 else "-"
            )  # fmt: skip
        rows.append(cells)
    return rows


def _bins(edges: tuple[float, ...], unit: str) -> list[str]:
    return [f"{low:g}-{high:g} {unit}" for low, high in itertools.pairwise(edges)]


def _list(values: tuple[float, ...]) -> str:
    return ", ".join(f"{v:g}" for v in values)


def landing_rows(runs: CameraStudyRuns) -> list[list[str]]:
    """Per speed and method: the landings in "model" and "render" mode."""
    rows = []
    for speed in runs.config.speeds:
        for method in runs.config.methods:
            cells = [f"{speed:g} m/s", method]
            for mode in ("model", "render"):
                won, total, counts = runs.landings(mode, method, speed)
                other = ", ".join(f"{k} {v}" for k, v in counts.items() if k != "success")
                cells.append(f"{won}/{total}" + (f" ({other})" if other else ""))
            rows.append(cells)
    return rows


def report_markdown(runs: CameraStudyRuns) -> str:
    """``camera.md``."""
    stats = statistics(runs)
    c = runs.config
    lines = [
        "# The noise model against the rendered camera (`curvitrack study camera`)", "",
        f"The `{c.rung}` rung; range flights at gear heights {_list(c.follow_heights)} m "
        f"({c.flights} per height and speed, {c.flight_duration:g} s), chase attempts "
        f"({c.attempts} per method, speed and mode) at {_list(c.speeds)} m/s; "
        f"{runs.wall:.0f} s of wall time. Definitions: `curvitrack.studies.camera_statistics`.", "",
        "## The goal's quantities (range flights)", "",
        markdown_table(
            ["quantity", "model (default)", "render", "model refitted", "refit vs render"],
            [[q, _f(m), _f(r), _f(f), "-" if not math.isfinite(d) else
              f"{100 * d:.0f} %" + (" (met)" if d <= MATCH_TOLERANCE else " (**not met**)")]
             for q, m, r, f, d in match_rows(stats)],
        ),
        "", "## Every mode (range flights)", "",
        markdown_table(
            ["mode", "frames", "in view", "detected in view", "outliers",
             *[f"position / heading error at {r:g} m" for r in c.ranges],
             "dropout bursts: count, median / p95 / max [frames]"],
            [[mode, s.frames, s.in_view, _f(s.detection_rate_in_view, 3), _f(s.outlier_rate, 4),
              *[f"{_f(s.position_error_m[r])} m / {_f(s.heading_error_deg[r], 2)} deg"
                for r in c.ranges],
              f"{s.bursts}, {s.burst_median_frames:g} / {s.burst_p95_frames:g} / "
              f"{s.burst_max_frames}"]
             for mode, s in stats.items()],
        ),
        "", f"## Position error against the UAV's speed and tilt (range flights, {c.ranges[0]:g} "
        f"+- {c.range_window:g} m; median [mm] (frames))", "",
        markdown_table(["mode", *_bins(SPEED_EDGES, "m/s")],
                       breakdown_rows(runs, "uav_speed", SPEED_EDGES)),
        "",
        markdown_table(["mode", *_bins(TILT_EDGES, "deg")],
                       breakdown_rows(runs, "tilt_deg", TILT_EDGES)),
        "", "## The refitted model (`refit.toml`, a study config: `study chase --config "
        "refit.toml`)",
        "",
        "```toml", refit_toml(runs.refit).rstrip(), "```",
        "", "## Landings: the chase attempts in both modes", "",
        markdown_table(["speed", "method", "model", "render"], landing_rows(runs)),
        "", "![error against range](error_vs_range.png)", "",
        "![an example frame](example_frame.png)", "",
    ]  # fmt: skip
    return "\n".join(lines)


#: where the refitted noise model goes in a study config (ChaseStudyConfig.chase)
REFIT_TABLE = "chase.sensor_suite.apriltag"


def refit_toml(refit: dict[str, Any]) -> str:
    """The refitted fields as a study config's ``[chase.sensor_suite.apriltag]`` TOML table (and
    its ``[chase.sensor_suite.apriltag.camera]``): ``study chase --config refit.toml`` flies the
    refitted noise model."""
    flat = [f"{k} = {v!r}" for k, v in refit.items() if not isinstance(v, dict)]
    nested = [(k, v) for k, v in refit.items() if isinstance(v, dict)]
    text = f"[{REFIT_TABLE}]\n" + "\n".join(flat) + "\n"
    for name, table in nested:
        rows = "\n".join(f"{k} = {v!r}" for k, v in table.items())
        text += f"\n[{REFIT_TABLE}.{name}]\n" + rows
        text += "\n"
    return text


def as_json(runs: CameraStudyRuns) -> dict[str, Any]:
    """``camera.json``: each mode's statistics, the goal's rows, the refit and the landings."""
    stats = statistics(runs)
    landings: dict[str, Any] = {}
    for mode in ("model", "render"):
        for speed in runs.config.speeds:
            for method in runs.config.methods:
                won, total, counts = runs.landings(mode, method, speed)
                landings.setdefault(mode, {}).setdefault(f"{speed:g}", {})[method] = {
                    "landings": won, "attempts": total, "outcomes": counts}  # fmt: skip
    return {
        "modes": {mode: s.as_json() for mode, s in stats.items()},
        "match": [
            {"quantity": q, "model": m, "render": r, "refit": f, "relative": d}
            for q, m, r, f, d in match_rows(stats)
        ],
        "refit": runs.refit,
        "landings": landings,
        "wall_s": runs.wall,
    }


def write_error_figure(path: Path, runs: CameraStudyRuns) -> Path:
    """Median position and heading error against range, per mode (the range flights' detected
    frames: the camera's errors alone, as in the report's tables)."""
    from curvitrack.plotting import new_figure, save_figure
    from curvitrack.studies.camera_statistics import binned_medians

    edges = _edges(runs)
    figure, (left, right) = new_figure(2, width=5.0, height=3.8)
    for mode in dict.fromkeys(r.mode for r in runs.runs):
        frames = runs.frames(mode, "flight")
        centres, position = binned_medians(frames.position_error, frames.range, edges)
        _, heading = binned_medians(np.degrees(np.abs(frames.heading_error)), frames.range, edges)
        left.plot(centres, 100.0 * position, marker="o", label=mode)
        right.plot(centres, heading, marker="o", label=mode)
    left.set(xlabel="camera-deck range [m]", ylabel="median position error [cm]")
    right.set(xlabel="camera-deck range [m]", ylabel="median |heading error| [deg]")
    for axis in (left, right):
        axis.grid(alpha=0.3)
        axis.legend()
    return save_figure(figure, path, dpi=120)


def write_example_frame(path: Path, runs: CameraStudyRuns) -> Path:
    """A rendered frame at ~3 m over the moving deck with the detected tags' outlines."""
    import cv2

    from curvitrack.geometry import rotation_zyx
    from curvitrack.perception.detector import APRILTAG_PIXEL_OFFSET, AprilTagDetector
    from curvitrack.plotting import new_figure, save_figure
    from curvitrack.sim.camera_render import DeckPose, DeckRenderer, UavPose

    chain = runs.runs[0].study.chase.camera_chain
    renderer = DeckRenderer(chain.intrinsics, chain.mount, chain.layout, chain.render)
    speed, exposure = max(runs.config.speeds), chain.render.exposure_time
    uav = [UavPose(np.array([0.3 + speed * s, -0.2, 3.1]), rotation_zyx(0.03, 0.08, 0.1))
           for s in (0.0, exposure)]  # fmt: skip
    deck = [DeckPose(np.array([speed * s, 0.0, 0.0]), rotation_zyx(0.02, 0.0, 0.15))
            for s in (0.0, exposure)]  # fmt: skip
    image = renderer.render(uav[0], uav[1], deck[0], deck[1], np.random.default_rng(0))
    detector = AprilTagDetector(chain.detector, chain.layout)
    colour = cv2.cvtColor(image, cv2.COLOR_GRAY2RGB)
    for found in detector.raw_detections(image):
        corners = np.asarray(found.corners) - APRILTAG_PIXEL_OFFSET
        cv2.polylines(colour, [corners.astype(np.int32)], True, (255, 40, 40), 3)
        corner = (int(corners[:, 0].min()), int(corners[:, 1].min()) - 8)
        cv2.putText(colour, f"id {found.tag_id}", corner, cv2.FONT_HERSHEY_SIMPLEX, 1.0,
                    (255, 40, 40), 2)  # fmt: skip
    figure, (axis,) = new_figure(1, width=8.0, height=6.0)
    axis.imshow(colour)
    axis.set_title(f"rendered frame, UAV 3.1 m above the deck at {speed:g} m/s; detections drawn")
    axis.axis("off")
    return save_figure(figure, path, dpi=100)


def write_outputs(out_dir: str | Path, runs: CameraStudyRuns) -> dict[str, Path]:
    """``camera.md``, ``camera.json``, ``refit.toml`` and the two figures in ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {
        "report": out / "camera.md", "json": out / "camera.json", "refit": out / "refit.toml",
    }  # fmt: skip
    write_text(paths["report"], report_markdown(runs) + "\n")
    write_text(paths["json"], json.dumps(as_json(runs), indent=2) + "\n")
    write_text(paths["refit"], refit_toml(runs.refit))
    paths["errors"] = write_error_figure(out / "error_vs_range.png", runs)
    paths["example"] = write_example_frame(out / "example_frame.png", runs)
    return paths
