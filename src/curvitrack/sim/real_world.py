"""The paper's three real-world scenarios as presets: ``land-board``, ``towed-dinghy``, ``usv-5m``.

Each preset gives a ground truth (:class:`~curvitrack.sim.trajectory.VesselTrajectory`) from
:func:`simulate_real_world`; the sensors are simulated on it as on any run. docs/simulator.md
("Real-world scenarios") lists every number with its source.

- ``land-board``: a 2 m x 2 m board with the marker, dragged over the ground by a running person
  at up to 5 m/s (:class:`LandBoardConfig`). The runner changes speed and direction like a
  person: every few seconds a new target speed and turn rate are drawn, approached with the
  acceleration limited to +-3 m/s^2 and the turn rate to +-1.5 rad/s. The board is pulled along
  the runner's track but yawed against it: its heading differs from its direction of travel by a
  deliberate side slip of up to 30 deg, itself drawn per segment and approached smoothly. No
  waves: z = roll = pitch = 0.
- ``towed-dinghy``: the ``dinghy`` hull (:mod:`curvitrack.sim.vessel_presets`, thrusters off)
  towed behind a paddle-driven boat at up to 2 m/s (:class:`TowConfig`). The tow boat follows a
  path kinematically at the commanded speed with a paddler's stroke surge; the dinghy hangs on an
  elastic line with damping that pulls only when taut, at the dinghy's bow: the 3-DOF model
  (:mod:`curvitrack.sim.vessel`) with the line's force and moment as a body-frame disturbance, so
  the dinghy lags, swings out in turns and yaws into the line. The waves move its deck.
- ``usv-5m``: the ``usv-5m`` preset on the ``random`` manoeuvre (operator-like turns and speed
  changes, :mod:`curvitrack.sim.manoeuvres`) at up to 3 m/s.

A speed above what a scenario allows is an :class:`~curvitrack.errors.InputError` naming it.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from pydantic import Field

from curvitrack.configbase import Config, require_finite
from curvitrack.errors import InputError
from curvitrack.geometry import wrap_to_pi
from curvitrack.sim.disturbances import Disturbances
from curvitrack.sim.paths import ScenarioGeometry, scenario_path
from curvitrack.sim.trajectory import VesselTrajectory
from curvitrack.sim.vessel import CALM, VesselModel, VesselState
from curvitrack.sim.vessel_presets import vessel_preset
from curvitrack.sim.waves import WaveField
from curvitrack.sim.waves import sea_state as sea_state_config
from curvitrack.sim.world import VesselSimConfig, _trajectory


class LandBoardConfig(Config):
    """The land board dragged by a runner (issue 12's numbers; docs/simulator.md)."""

    max_speed: float = Field(5.0, gt=0.0, description="the runner's top speed [m/s] (issue 12)")
    min_speed_fraction: float = Field(
        0.3, ge=0.0, le=1.0, description="lowest target speed as a fraction of the run's speed"
    )
    max_acceleration: float = Field(
        3.0, gt=0.0, description="speed changes up to +-3 m/s^2 (issue 12)"
    )
    max_turn_rate: float = Field(1.5, gt=0.0, description="turn rate up to +-1.5 rad/s (issue 12)")
    turn_rate_change: float = Field(
        3.0, gt=0.0, description="how fast the runner changes the turn rate [rad/s^2] (our choice)"
    )
    max_slip_deg: float = Field(
        30.0, ge=0.0, le=90.0, description="heading minus direction of travel, up to [deg]"
    )
    slip_tau: float = Field(
        1.0, gt=0.0, description="time constant of the slip's approach to its target [s]"
    )
    segment: tuple[float, float] = Field(
        (2.0, 6.0), description="a target is held for a uniform time in this range [s]"
    )
    straight_probability: float = Field(
        0.3, ge=0.0, le=1.0, description="chance that a segment's target turn rate is 0"
    )


class TowConfig(Config):
    """The dinghy on its tow line behind a paddle boat (our choices; docs/simulator.md)."""

    max_speed: float = Field(2.0, gt=0.0, description="the tow boat's top speed [m/s] (issue 12)")
    line_length: float = Field(6.0, gt=0.0, description="unstretched tow line [m]")
    stiffness: float = Field(
        400.0, gt=0.0, description="line stiffness [N/m]: an elastic (bungee-type) tow line"
    )
    damping_ratio: float = Field(
        0.5, ge=0.0, description="line damping as a fraction of critical with the dinghy's mass"
    )
    stroke_period: float = Field(
        1.5, gt=0.0, description="the paddler's stroke period [s] (about 40 strokes a minute)"
    )
    stroke_surge: float = Field(
        0.15, ge=0.0, lt=1.0, description="speed oscillation of the strokes, fraction of speed"
    )
    geometry_scale: float = Field(
        1.0, gt=0.0, description="scale of the tow boat's figure-8 path (R = 10 m at 1)"
    )


class RealWorldConfig(Config):
    """The three presets' settings."""

    land_board: LandBoardConfig = Field(default_factory=LandBoardConfig)
    tow: TowConfig = Field(default_factory=TowConfig)
    usv_max_speed: float = Field(
        3.0, gt=0.0, description="usv-5m: the speed the 4-5 m USV runs at, up to [m/s] (issue 12)"
    )
    vessel_sim: VesselSimConfig = Field(
        default_factory=VesselSimConfig, description="step size and the disturbances on the hulls"
    )


#: scenario name -> (default speed [m/s], the body carrying the marker, one line)
REAL_WORLD_SCENARIOS: dict[str, tuple[float, str, str]] = {
    "land-board": (
        5.0,
        "board",
        "a board dragged over the ground by a running person, side-slipping",
    ),
    "towed-dinghy": (2.0, "dinghy", "the dinghy hull on an elastic tow line behind a paddle boat"),
    "usv-5m": (3.0, "usv-5m", "the 4.5 m survey USV on operator-like random turns"),
}


def _limit(name: str, speed: float, limit: float, reason: str) -> float:
    speed = require_finite("speed", speed, positive=True)
    if speed > limit + 1e-12:
        raise InputError(
            f"speed {speed:g} m/s is more than scenario {name!r} can hold: {reason} up to "
            f"{limit:g} m/s"
        )
    return speed


def simulate_real_world(
    name: str,
    speed: float | None,
    duration: float,
    seed: int,
    sea_state: str = "vrx-task",
    config: RealWorldConfig | None = None,
) -> VesselTrajectory:
    """The ground truth of scenario ``name`` at ``speed`` [m/s] (None: its default) for
    ``duration`` [s], seeded by ``seed``; ``sea_state`` moves the decks on water (the land board
    has none), ``config.vessel_sim.disturbances`` pushes the hulls on water.

    Raises:
        InputError: an unknown name (listing the valid ones), a bad speed or duration, a speed
            the scenario cannot hold.
    """
    if name not in REAL_WORLD_SCENARIOS:
        raise InputError(
            f"unknown real-world scenario {name!r}; valid: {', '.join(REAL_WORLD_SCENARIOS)}"
        )
    config = config or RealWorldConfig()
    speed = REAL_WORLD_SCENARIOS[name][0] if speed is None else speed
    duration = require_finite("duration", duration, positive=True)
    if name == "land-board":
        board = config.land_board
        speed = _limit(name, speed, board.max_speed, "a person drags the board at")
        return land_board_run(board, speed, duration, seed, config.vessel_sim.dt)
    if name == "towed-dinghy":
        speed = _limit(name, speed, config.tow.max_speed, "the paddle boat tows at")
        return towed_dinghy_run(config, speed, duration, seed, sea_state)
    speed = _limit(name, speed, config.usv_max_speed, "the 4-5 m USV runs at")
    from curvitrack.sim.manoeuvres import manoeuvre_run
    from curvitrack.sim.world import simulate_on_path

    params = vessel_preset("usv-5m")
    run = manoeuvre_run("random", params, speed, duration, seed, sim_config=config.vessel_sim)
    return simulate_on_path(
        params, run.path, run.speed, duration, seed, sea_state, config=run.config
    )


def land_board_run(
    config: LandBoardConfig, speed: float, duration: float, seed: int, dt: float
) -> VesselTrajectory:
    """The land board's truth (module docstring): ``speed`` is the run's top speed [m/s]."""
    rng = np.random.default_rng([int(seed), 0x4C414E44])  # "LAND"
    steps = round(duration / dt)
    t = np.arange(steps + 1) * dt
    x = y = course = 0.0
    u, rate, slip = speed * 0.5 * (1.0 + config.min_speed_fraction), 0.0, 0.0
    target_u = target_rate = target_slip = 0.0
    next_change = 0.0
    max_slip = math.radians(config.max_slip_deg)
    rows = np.empty((steps + 1, 5))  # x, y, course, speed, slip
    for k in range(steps + 1):
        if t[k] >= next_change:
            lo, hi = config.segment
            next_change = t[k] + rng.uniform(lo, hi)
            target_u = speed * rng.uniform(config.min_speed_fraction, 1.0)
            straight = rng.random() < config.straight_probability
            target_rate = 0.0 if straight else rng.uniform(-1.0, 1.0) * config.max_turn_rate
            target_slip = rng.uniform(-max_slip, max_slip)
        rows[k] = (x, y, course, u, slip)
        du = min(max(target_u - u, -config.max_acceleration * dt), config.max_acceleration * dt)
        dr = min(
            max(target_rate - rate, -config.turn_rate_change * dt), config.turn_rate_change * dt
        )
        x += u * math.cos(course) * dt
        y += u * math.sin(course) * dt
        course += rate * dt
        u += du
        rate += dr
        slip += (target_slip - slip) * (1.0 - math.exp(-dt / config.slip_tau))
    x, y, course, u, slip = rows.T
    heading = course + slip
    vx, vy = u * np.cos(course), u * np.sin(course)
    zero = np.zeros_like(t)
    return VesselTrajectory(
        t=t,
        x=x,
        y=y,
        z=zero,
        roll=zero,
        pitch=zero,
        heading=np.asarray(wrap_to_pi(heading), dtype=float),
        vx=vx,
        vy=vy,
        vz=zero,
        heading_rate=np.gradient(heading, t),
        surge=u * np.cos(slip),
        sway=-u * np.sin(slip),
        thrust_left=zero,
        thrust_right=zero,
    )


def tow_force(
    config: TowConfig, m11: float, bow: float, state: VesselState, tow_x: float, tow_y: float,
    tow_vx: float, tow_vy: float,
) -> tuple[float, float, float]:  # fmt: skip
    """Body-frame X, Y [N] and yaw moment N [N m] of the tow line on the dinghy, the line from
    the dinghy's bow (``bow`` [m] ahead of its origin) to the tow boat's stern at (tow_x, tow_y)
    moving at (tow_vx, tow_vy): tension k (d - L0) + c d_dot when taut, nothing when slack, with
    c = 2 zeta sqrt(k m11)."""
    c, s = math.cos(state.heading), math.sin(state.heading)
    r = state.yaw_rate
    bx, by = state.x + bow * c, state.y + bow * s
    # the bow's world velocity: the hull's plus r x (bow offset)
    vx = state.surge * c - state.sway * s - r * bow * s
    vy = state.surge * s + state.sway * c + r * bow * c
    dx, dy = tow_x - bx, tow_y - by
    d = math.hypot(dx, dy)
    if d <= config.line_length or d == 0.0:
        return 0.0, 0.0, 0.0
    ex, ey = dx / d, dy / d
    rate = (tow_vx - vx) * ex + (tow_vy - vy) * ey
    damping = 2.0 * config.damping_ratio * math.sqrt(config.stiffness * m11)
    tension = max(0.0, config.stiffness * (d - config.line_length) + damping * rate)
    fx, fy = tension * ex, tension * ey
    fu, fv = c * fx + s * fy, -s * fx + c * fy
    return fu, fv, bow * fv


def towed_dinghy_run(
    config: RealWorldConfig, speed: float, duration: float, seed: int, sea_state: str
) -> VesselTrajectory:
    """The towed dinghy's truth (module docstring); ``speed`` is the tow boat's mean speed."""
    tow = config.tow
    sim = config.vessel_sim
    params = vessel_preset("dinghy")
    model = VesselModel(params)
    waves = WaveField(sea_state_config(sea_state), int(seed))
    path = scenario_path("figure8", ScenarioGeometry().scaled(tow.geometry_scale))
    pushes = (
        Disturbances(sim.disturbances, params, waves, seed) if sim.disturbances.active else None
    )
    m11 = params.mass + params.added_mass_surge
    bow = 0.5 * params.hull_length
    phase = np.random.default_rng([int(seed), 0x544F57]).uniform(0.0, 2.0 * math.pi)  # "TOW"
    omega = 2.0 * math.pi / tow.stroke_period

    def boat(t: float) -> tuple[float, float, float, float]:
        """The tow boat's stern position and velocity at t: arc length s(t) with strokes."""
        s = speed * t + tow.stroke_surge * speed / omega * (
            math.sin(omega * t + phase) - math.sin(phase)
        )
        v = speed * (1.0 + tow.stroke_surge * math.cos(omega * t + phase))
        px, py, heading, _ = path.sample(s)
        return px, py, v * math.cos(heading), v * math.sin(heading)

    # start in line behind the boat, at its speed, the line just taut
    px, py, heading0, _ = path.sample(0.0)
    back = tow.line_length + bow
    state = VesselState(
        px - back * math.cos(heading0), py - back * math.sin(heading0), heading0, speed
    )
    steps = round(duration / sim.dt)
    rows = [state]
    dt = sim.dt
    for k in range(steps):
        t = k * dt
        line = tow_force(tow, m11, bow, state, *boat(t))
        if pushes is None:
            push = (*line, 0.0, 0.0)
        else:
            fx, fy, fn, cx, cy = pushes.sample_state(t, dt, state)
            push = (line[0] + fx, line[1] + fy, line[2] + fn, cx, cy)
        state = model.step(state, (0.0, 0.0), dt, push if any(push) else CALM)
        rows.append(state)
    flat = np.fromiter(itertools.chain.from_iterable(rows), dtype=float, count=len(rows) * 8)
    return _trajectory(np.arange(steps + 1) * dt, flat.reshape(len(rows), 8), waves)
