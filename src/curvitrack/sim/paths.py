"""Paths for the vessel to follow: one :class:`Path` type and the scenario factories.

A path is a dense polyline in the world frame (ENU, metres) with arc length, tangent heading
(continuous, CCW from +x) and signed curvature (1/m, positive turning left) at every point.
Every factory builds it from straight lines and circular arcs, so curvature is piecewise constant
and exact. Scenarios (:data:`SCENARIOS`), sized by :class:`ScenarioGeometry`:

- ``figure8``: two circles of radius R joined by their crossing inner tangents; each turn sweeps
  pi + 2 asin(R / d) (d = half the distance between the centres), 8.4 s at 5 m/s for the
  defaults, so every turn outlasts the paper's 2 s prediction window.
- ``triangle``: three 120 deg turns of radius R joined by straights of the turn's arc length
  (2 pi R / 3), so at constant speed straight time equals turning time (paper, Fig. 6).
- ``lawnmower``: parallel sweep legs joined by alternating 180 deg turns, closed by a return leg.

All three are closed loops, so a run may last any duration. Users give their own paths with
:func:`waypoints_path` (straight legs between points, circular fillets at the corners).

Open manoeuvres for the vessel family (:mod:`curvitrack.sim.manoeuvres` sizes them to a run and
adds their speed schedules), each built to a requested length:

- :func:`zigzag`: legs at +-angle to the base course (east), joined by circular fillets.
- :func:`spiral`: left turns whose radius shrinks from a start to an end radius over the length
  (short arcs of constant curvature, the curvature linear in arc length).
- :func:`random_turns`: seeded straights and turns of random length, radius, angle and direction.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike
from pydantic import Field

from curvitrack.configbase import Config
from curvitrack.errors import InputError
from curvitrack.geometry import angle_difference


class ScenarioGeometry(Config):
    """Sizes of the scenario paths. Turn radii are chosen so that every preset can follow them at
    its reachable speed (see docs/simulator.md for the measured speed table)."""

    spacing: float = Field(default=0.25, gt=0, description="distance between path points [m]")
    figure8_radius: float = Field(default=10.0, gt=0, description="figure-8 turn radius R [m]")
    figure8_centre_offset: float = Field(
        default=20.0,
        gt=0,
        description="figure-8 distance from the crossing to each circle centre d [m] (> R)",
    )
    triangle_radius: float = Field(
        default=10.0, gt=0, description="triangle corner turn radius [m]"
    )
    lawnmower_leg: float = Field(default=60.0, gt=0, description="lawnmower sweep leg length [m]")
    lawnmower_radius: float = Field(
        default=10.0, gt=0, description="lawnmower U-turn radius [m] (leg spacing 2 R)"
    )
    lawnmower_legs: int = Field(default=4, ge=2, description="number of sweep legs (even, >= 2)")
    zigzag_leg: float = Field(
        default=30.0, gt=0, description="zigzag distance between corners [m] (our choice)"
    )
    zigzag_angle: float = Field(
        default=25.0,
        gt=0,
        lt=90,
        description="zigzag leg heading off the base course [deg] (our choice within "
        "20-30 deg: each corner turns 2 x 25 = 50 deg)",
    )
    zigzag_radius: float = Field(default=10.0, gt=0, description="zigzag fillet radius [m]")
    spiral_start_radius: float = Field(
        default=30.0, gt=0, description="spiral turn radius at the start [m] (our choice: 3 R)"
    )
    spiral_end_radius: float = Field(
        default=10.0, gt=0, description="spiral turn radius at the end [m] (the tightest, R)"
    )
    spiral_piece: float = Field(
        default=2.0, gt=0, description="arc length of each constant-curvature spiral piece [m]"
    )
    random_radius: tuple[float, float] = Field(
        default=(10.0, 30.0), description="random turns: radius range [m] (R to 3 R, our choice)"
    )
    random_turn_angle: tuple[float, float] = Field(
        default=(45.0, 180.0), description="random turns: heading change range [deg] (our choice)"
    )
    random_straight: tuple[float, float] = Field(
        default=(10.0, 40.0), description="random turns: straight length range [m] (our choice)"
    )

    def tightest_radius(self) -> float:
        """The smallest turn radius of any scenario or manoeuvre [m]."""
        return min(
            self.figure8_radius,
            self.triangle_radius,
            self.lawnmower_radius,
            self.zigzag_radius,
            self.spiral_end_radius,
            self.random_radius[0],
        )

    def scaled(self, factor: float) -> ScenarioGeometry:
        """Every length (not the point spacing, angles or counts) times ``factor`` [-]."""
        if not (math.isfinite(factor) and factor > 0.0):
            raise InputError(f"geometry scale must be > 0 and finite, got {factor}")
        update = {}
        for name in _GEOMETRY_LENGTHS:
            value = getattr(self, name)
            update[name] = (
                tuple(factor * v for v in value) if isinstance(value, tuple) else factor * value
            )
        return self.model_copy(update=update)


#: the ScenarioGeometry fields that are lengths [m] (scaled by :meth:`ScenarioGeometry.scaled`)
_GEOMETRY_LENGTHS = (
    "figure8_radius",
    "figure8_centre_offset",
    "triangle_radius",
    "lawnmower_leg",
    "lawnmower_radius",
    "zigzag_leg",
    "zigzag_radius",
    "spiral_start_radius",
    "spiral_end_radius",
    "spiral_piece",
    "random_radius",
    "random_straight",
)


class PathLocation(NamedTuple):
    """Where a point lies relative to a path.

    Attributes:
        segment: segment index (the segment from point ``segment`` to ``segment + 1``; not
            ``index``, which would shadow the tuple's ``index`` method).
        s: arc length of the closest point [m].
        cross_track: signed distance from the path [m], positive left of the path direction.
        heading: path tangent heading at the closest point [rad] (continuous).
        curvature: path curvature of that segment [1/m].
    """

    segment: int
    s: float
    cross_track: float
    heading: float
    curvature: float


class Path:
    """A dense polyline with arc length, tangent heading and curvature (see the module docstring).

    For a closed path the last point repeats the first and arc lengths wrap modulo :attr:`length`.
    ``curvature[i]`` belongs to the segment from point i to i + 1.
    """

    def __init__(
        self,
        x: ArrayLike,
        y: ArrayLike,
        heading: ArrayLike,
        curvature: ArrayLike,
        closed: bool,
        name: str = "path",
    ) -> None:
        self.x = np.asarray(x, dtype=float)
        self.y = np.asarray(y, dtype=float)
        self.heading = np.asarray(heading, dtype=float)
        self.curvature = np.asarray(curvature, dtype=float)
        self.closed = bool(closed)
        self.name = name
        n = len(self.x)
        if n < 2 or any(len(a) != n for a in (self.y, self.heading, self.curvature)):
            raise InputError(
                "path needs >= 2 points with x, y, heading and curvature of equal length"
            )
        if not all(np.all(np.isfinite(a)) for a in (self.x, self.y, self.heading, self.curvature)):
            raise InputError("path points, headings and curvatures must be finite")
        steps = np.hypot(np.diff(self.x), np.diff(self.y))
        if np.any(steps <= 0.0):
            raise InputError(
                f"path has repeated points at index {int(np.flatnonzero(steps <= 0)[0]) + 1}"
            )
        self.s = np.concatenate(([0.0], np.cumsum(steps)))
        self.length = float(self.s[-1])
        #: heading gained over one lap [rad] (2 pi for a counter-clockwise loop, 0 for a figure-8)
        self.turn_per_lap = float(self.heading[-1] - self.heading[0])
        # plain lists for the per-step lookups (numpy scalar access is slow in a loop)
        self._x, self._y, self._s = self.x.tolist(), self.y.tolist(), self.s.tolist()
        self._h, self._k = self.heading.tolist(), self.curvature.tolist()

    def __len__(self) -> int:
        return len(self.x)

    def sample(self, s: float) -> tuple[float, float, float, float]:
        """(x, y, heading, curvature) at arc length ``s`` [m]; wraps if closed, clamps if open."""
        s = s % self.length if self.closed else min(max(s, 0.0), self.length)
        i = min(bisect.bisect_right(self._s, s) - 1, len(self._s) - 2)
        f = (s - self._s[i]) / (self._s[i + 1] - self._s[i])
        return (
            self._x[i] + f * (self._x[i + 1] - self._x[i]),
            self._y[i] + f * (self._y[i + 1] - self._y[i]),
            self._h[i] + f * (self._h[i + 1] - self._h[i]),
            self._k[i],
        )

    def starting_at(self, s: float) -> Path:
        """The same path started at the point nearest to arc length ``s`` [m] (wrapped if
        closed: the loop is rolled round, headings kept continuous; cut if open)."""
        s = s % self.length if self.closed else min(max(s, 0.0), self.length)
        i = min(int(np.argmin(np.abs(self.s - s))), len(self) - 2)
        if not self.closed:
            return Path(
                self.x[i:], self.y[i:], self.heading[i:], self.curvature[i:], False, self.name
            )
        last = len(self) - 1  # the closing point repeats point 0
        x = np.concatenate((self.x[i:last], self.x[: i + 1]))
        y = np.concatenate((self.y[i:last], self.y[: i + 1]))
        heading = np.concatenate((self.heading[i:last], self.heading[: i + 1] + self.turn_per_lap))
        segments = np.concatenate((self.curvature[i:last], self.curvature[:i]))
        return Path(x, y, heading, np.append(segments, segments[-1]), True, self.name)

    def locate(self, x: float, y: float, hint: int | None = None) -> PathLocation:
        """Closest point of the path to (x, y) [m].

        With ``hint`` (the previous segment index) the search walks along the path from there,
        which keeps a vessel on its own branch where a path crosses itself (figure-8); without
        it the globally nearest point starts the walk.
        """
        last = len(self._x) - 2  # index of the last segment
        if hint is None:
            i = int(np.argmin((self.x - x) ** 2 + (self.y - y) ** 2))
            i = min(i, last)
        else:
            i = min(max(int(hint), 0), last)
        px, py = self._x, self._y
        moved = 0
        for _ in range(len(px)):
            dx, dy = px[i + 1] - px[i], py[i + 1] - py[i]
            f = ((x - px[i]) * dx + (y - py[i]) * dy) / (dx * dx + dy * dy)
            if f > 1.0 and moved >= 0 and (i < last or self.closed):
                i, moved = (i + 1 if i < last else 0), 1
            elif f < 0.0 and moved <= 0 and (i > 0 or self.closed):
                i, moved = (i - 1 if i > 0 else last), -1
            else:
                break
        f = min(max(f, 0.0), 1.0)
        seg = math.hypot(dx, dy)
        # distance to the segment's line: beyond the end of an open path this keeps the vessel
        # on the extension of the last leg
        cross = (dx * (y - py[i]) - dy * (x - px[i])) / seg
        heading = self._h[i] + f * (self._h[i + 1] - self._h[i])
        return PathLocation(i, self._s[i] + f * seg, cross, heading, self._k[i])


class _Turtle:
    """Builds a path from lines and arcs, sampled every ``spacing`` metres."""

    def __init__(self, x: float, y: float, heading: float, spacing: float) -> None:
        self.spacing = spacing
        self.xs, self.ys, self.hs = [x], [y], [heading]
        self.ks: list[float] = []

    def line(self, length: float) -> None:
        if length <= 0.0:
            return
        n = max(1, math.ceil(length / self.spacing))
        x0, y0, h = self.xs[-1], self.ys[-1], self.hs[-1]
        for j in range(1, n + 1):
            d = length * j / n
            self._add(x0 + d * math.cos(h), y0 + d * math.sin(h), h, 0.0)

    def arc(self, radius: float, angle: float) -> None:
        """Turn by ``angle`` [rad] (positive left) on a circle of ``radius`` [m]."""
        if angle == 0.0:
            return
        n = max(1, math.ceil(radius * abs(angle) / self.spacing))
        x0, y0, h0 = self.xs[-1], self.ys[-1], self.hs[-1]
        side = math.copysign(1.0, angle)
        cx, cy = x0 - side * radius * math.sin(h0), y0 + side * radius * math.cos(h0)
        for j in range(1, n + 1):
            h = h0 + angle * j / n
            self._add(
                cx + side * radius * math.sin(h), cy - side * radius * math.cos(h), h, side / radius
            )

    def _add(self, x: float, y: float, heading: float, curvature: float) -> None:
        self.xs.append(x)
        self.ys.append(y)
        self.hs.append(heading)
        self.ks.append(curvature)

    def path(self, closed: bool, name: str) -> Path:
        if closed:  # remove the drift of the summed steps: end exactly on the start point
            self.xs[-1], self.ys[-1] = self.xs[0], self.ys[0]
        return Path(self.xs, self.ys, self.hs, [*self.ks, self.ks[-1]], closed=closed, name=name)


def figure8(radius: float, centre_offset: float, spacing: float) -> Path:
    """Figure-8 through the origin: circles of ``radius`` [m] centred at (+-centre_offset, 0).

    Starts at the crossing heading -asin(R/d) (south of east), turns left around the east circle,
    crosses, turns right around the west circle. Each turn sweeps pi + 2 asin(R/d).
    """
    if not centre_offset > radius:
        raise InputError(
            f"figure8: centre_offset ({centre_offset} m) must exceed radius ({radius} m)"
        )
    alpha = math.asin(radius / centre_offset)
    leg = math.sqrt(centre_offset**2 - radius**2)
    turtle = _Turtle(0.0, 0.0, -alpha, spacing)
    turtle.line(leg)
    turtle.arc(radius, math.pi + 2.0 * alpha)
    turtle.line(2.0 * leg)
    turtle.arc(radius, -(math.pi + 2.0 * alpha))
    turtle.line(leg)
    return turtle.path(closed=True, name="figure8")


def triangle(radius: float, spacing: float) -> Path:
    """Rounded equilateral triangle, counter-clockwise: 120 deg turns of ``radius`` [m], straights
    as long as one turn's arc (2 pi R / 3), so straight and turning times are equal."""
    turn = 2.0 * math.pi / 3.0
    turtle = _Turtle(0.0, 0.0, 0.0, spacing)
    for _ in range(3):
        turtle.line(radius * turn)
        turtle.arc(radius, turn)
    return turtle.path(closed=True, name="triangle")


def lawnmower(leg_length: float, turn_radius: float, legs: int, spacing: float) -> Path:
    """Sweep of ``legs`` (even) legs along x, ``2 turn_radius`` apart, joined by alternating
    180 deg turns, then two 90 deg turns and a return leg back to the start (a closed loop)."""
    if legs < 2 or legs % 2:
        raise InputError(f"lawnmower: legs must be an even number >= 2, got {legs}")
    turtle = _Turtle(0.0, 0.0, 0.0, spacing)
    turtle.line(leg_length)
    for k in range(1, legs):
        turtle.arc(turn_radius, math.pi if k % 2 else -math.pi)
        turtle.line(leg_length)
    turtle.arc(turn_radius, 0.5 * math.pi)
    turtle.line((legs - 2) * 2.0 * turn_radius)
    turtle.arc(turn_radius, 0.5 * math.pi)
    return turtle.path(closed=True, name="lawnmower")


def waypoints_path(
    points: ArrayLike, turn_radius: float, *, closed: bool = False, spacing: float = 0.25
) -> Path:
    """A path through ``points`` ((N, 2) world xy [m]): straight legs with circular fillets of
    ``turn_radius`` [m] at the corners (the path cuts each corner, it does not pass through it).

    A closed path also rounds the corner at the first point and starts just after it.
    Raises :class:`InputError` for fewer than 2 points, non-finite values, repeated consecutive
    points, a reversal (180 deg corner), or a leg too short for its fillets.
    """
    try:
        pts = np.asarray(points, dtype=float)
    except (TypeError, ValueError):
        raise InputError("waypoints: points must be an (N, 2) array of numbers") from None
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise InputError(f"waypoints: points must have shape (N, 2), got {pts.shape}")
    if len(pts) < 2 + int(closed):
        raise InputError(f"waypoints: need at least {2 + int(closed)} points, got {len(pts)}")
    if not np.all(np.isfinite(pts)):
        raise InputError(
            f"waypoints: point {int(np.flatnonzero(~np.all(np.isfinite(pts), axis=1))[0])} "
            "is not finite"
        )
    if not (math.isfinite(turn_radius) and turn_radius > 0):
        raise InputError(f"waypoints: turn_radius must be > 0 and finite, got {turn_radius}")
    ring = np.vstack([pts, pts[:1]]) if closed else pts
    legs = np.diff(ring, axis=0)
    lengths = np.hypot(legs[:, 0], legs[:, 1])
    if np.any(lengths == 0.0):
        bad = int(np.flatnonzero(lengths == 0.0)[0])
        raise InputError(f"waypoints: point {(bad + 1) % len(pts)} repeats point {bad}")
    headings = np.arctan2(legs[:, 1], legs[:, 0])
    m = len(legs)
    # corner j sits at the start of leg j (corners 1..m-1 open; 0..m-1 closed)
    turns = np.zeros(m)
    corner_ids = range(m) if closed else range(1, m)
    for j in corner_ids:
        turns[j] = float(angle_difference(headings[j], headings[j - 1]))
        if abs(abs(turns[j]) - math.pi) < 1e-9:
            raise InputError(
                f"waypoints: the path reverses at point {j % len(pts)}; "
                "a 180 deg corner cannot be rounded"
            )
    cut = turn_radius * np.tan(0.5 * np.abs(turns))  # tangent length of each fillet
    for j in range(m):
        need = cut[j] + cut[(j + 1) % m] * (closed or j + 1 < m)
        if need > lengths[j] + 1e-9:
            raise InputError(
                f"waypoints: leg {j} (point {j} to {(j + 1) % len(pts)}, {lengths[j]:.2f} m) "
                "is too short "
                f"for turns of radius {turn_radius} m (needs {need:.2f} m)"
            )
    start = ring[0] + cut[0] * legs[0] / lengths[0]
    turtle = _Turtle(float(start[0]), float(start[1]), float(headings[0]), spacing)
    for j in range(m):
        following = cut[(j + 1) % m] if (closed or j + 1 < m) else 0.0
        turtle.line(float(lengths[j] - cut[j] - following))
        if closed or j + 1 < m:
            turtle.arc(turn_radius, float(turns[(j + 1) % m]))
    return turtle.path(closed=closed, name="waypoints")


def _check_length(name: str, length: float) -> float:
    if not (math.isfinite(length) and length > 0.0):
        raise InputError(f"{name}: length must be > 0 and finite, got {length}")
    return float(length)


def zigzag(length: float, leg: float, angle_deg: float, radius: float, spacing: float) -> Path:
    """Open zigzag of at least ``length`` [m] from the origin along +x: corners ``leg`` [m] apart,
    legs alternately at +``angle_deg`` and -``angle_deg`` to the x axis, circular fillets of
    ``radius`` [m] (first leg to the left)."""
    length = _check_length("zigzag", length)
    angle = math.radians(angle_deg)
    count = math.ceil(length / leg) + 2  # the fillets cut corners: one leg more than needed
    points = [(0.0, 0.0)]
    for k in range(count):
        heading = angle if k % 2 == 0 else -angle
        x, y = points[-1]
        points.append((x + leg * math.cos(heading), y + leg * math.sin(heading)))
    path = waypoints_path(points, radius, spacing=spacing)
    path.name = "zigzag"
    return path


def spiral(
    length: float,
    tighten_length: float,
    start_radius: float,
    end_radius: float,
    piece: float,
    spacing: float,
) -> Path:
    """Open left-turning spiral of ``length`` [m] from the origin heading east: over the first
    ``tighten_length`` [m] the curvature grows linearly in arc length from 1 / ``start_radius``
    to 1 / ``end_radius`` [1/m], in arcs of constant curvature of about ``piece`` [m] each; the
    rest is one arc of ``end_radius``."""
    length = _check_length("spiral", length)
    tighten_length = min(_check_length("spiral", tighten_length), length)
    if not end_radius <= start_radius:
        raise InputError(
            f"spiral: end_radius ({end_radius} m) must not exceed start_radius ({start_radius} m)"
        )
    count = max(1, math.ceil(tighten_length / piece))
    turtle = _Turtle(0.0, 0.0, 0.0, spacing)
    k0, k1 = 1.0 / start_radius, 1.0 / end_radius
    for i in range(count):
        curvature = k0 + (k1 - k0) * (i + 0.5) / count
        turtle.arc(1.0 / curvature, curvature * tighten_length / count)
    turtle.arc(end_radius, (length - tighten_length) / end_radius)
    return turtle.path(closed=False, name="spiral")


def random_turns(
    length: float,
    seed: int,
    radius: tuple[float, float],
    turn_angle_deg: tuple[float, float],
    straight: tuple[float, float],
    spacing: float,
) -> Path:
    """Open path of at least ``length`` [m] from the origin heading east: turns and straights
    in turn, drawn uniformly from the ranges (``radius`` [m], ``turn_angle_deg`` [deg],
    ``straight`` [m]) with a random direction each; it starts with a turn (so that even a short
    run of a large hull turns) and ends on a straight. The same seed gives the same path."""
    length = _check_length("random", length)
    ranges = {"radius": radius, "turn angle": turn_angle_deg, "straight": straight}
    for name, (lo, hi) in ranges.items():
        if not 0.0 < lo <= hi:
            raise InputError(f"random: {name} range needs 0 < low <= high, got ({lo}, {hi})")
    rng = np.random.default_rng(seed)
    turtle = _Turtle(0.0, 0.0, 0.0, spacing)
    covered = 0.0
    while covered < length:
        turn_radius = rng.uniform(*radius)
        turn = math.radians(rng.uniform(*turn_angle_deg)) * (1.0 if rng.random() < 0.5 else -1.0)
        leg = rng.uniform(*straight)
        turtle.arc(turn_radius, turn)
        turtle.line(leg)
        covered += leg + turn_radius * abs(turn)
    return turtle.path(closed=False, name="random")


#: Scenario name -> path factory taking the geometry config.
SCENARIOS: dict[str, Callable[[ScenarioGeometry], Path]] = {
    "figure8": lambda g: figure8(g.figure8_radius, g.figure8_centre_offset, g.spacing),
    "triangle": lambda g: triangle(g.triangle_radius, g.spacing),
    "lawnmower": lambda g: lawnmower(
        g.lawnmower_leg, g.lawnmower_radius, g.lawnmower_legs, g.spacing
    ),
}


def scenario_path(name: str, geometry: ScenarioGeometry | None = None) -> Path:
    """The path of scenario ``name``; :class:`InputError` listing the valid names otherwise."""
    if name not in SCENARIOS:
        raise InputError(f"unknown scenario {name!r}; valid scenarios: {', '.join(SCENARIOS)}")
    return SCENARIOS[name](geometry or ScenarioGeometry())
