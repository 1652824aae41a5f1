"""Configuration of the landing mission (search, follow, land, abort, retry) and its
feasibility check.

Heights are heights of the UAV's landing gear above the deck surface [m] unless a field says
otherwise; speeds are in m/s; times in s. The rules that make the study comparable with the paper
("Chasing and Landing Results") are defaults here and are not meant to be tuned away: success
within 1.0 m of the deck centre and 0.15 m above the deck, abort when the marker is unseen for more
than 0.5 s, a 2 m x 2 m deck with the marker at its centre.

:func:`check_feasible` compares a mission with what the vehicle can do (its MPC constraint set and
its camera), so that an impossible mission is an :class:`~curvitrack.errors.InputError` before the
run and never a surprise during it.
"""

from __future__ import annotations

import math

from pydantic import Field, model_validator

from curvitrack.configbase import Config
from curvitrack.errors import InputError


class MissionConfig(Config):
    """Tunable numbers of :class:`curvitrack.control.mission.LandingMission`."""

    # --- the deck and the success rule (paper; fixed by the study protocol) --------------------
    deck_size: float = Field(
        2.0,
        gt=0.0,
        description="side of the square landing deck, marker at its centre [m]; 2 m x 2 m (paper, "
        "real-world dinghy deck; the study protocol)",
    )
    success_radius: float = Field(
        1.0,
        gt=0.0,
        description="touchdown counts as a success within this horizontal distance of the deck "
        "centre [m] (paper: 1.0 m)",
    )
    success_height: float = Field(
        0.15,
        gt=0.0,
        description="landing gear within this height above the deck counts as touched down [m] "
        "(paper: 0.15 m)",
    )
    abort_timeout: float = Field(
        0.5,
        gt=0.0,
        description="abort a landing when the marker is unseen for longer than this [s] (paper: "
        "0.5 s)",
    )
    # --- the vehicle ----------------------------------------------------------------------------
    gear_height: float = Field(
        0.2,
        ge=0.0,
        description="distance from the UAV's state point (its odometry z) down to the bottom of "
        "the "
        "landing gear [m]; ~0.2 m for a T650 frame with legs (assumption)",
    )
    # --- following and searching ----------------------------------------------------------------
    follow_height: float = Field(
        3.0,
        gt=0.0,
        description="gear height above the deck while following [m]; the deck (2 m) stays "
        "inside the "
        "42 deg FOV footprint (2.3 m) at 3 m (chosen here; the paper gives no number)",
    )
    search_height: float = Field(
        5.0,
        gt=0.0,
        description="gear height above the last known deck height while searching [m] (wider "
        "footprint, still inside the tag's detection range; chosen here)",
    )
    search_speed: float = Field(
        2.0,
        gt=0.0,
        description="speed along the search spiral relative to its moving centre [m/s] (chosen "
        "here)",
    )
    search_spiral_pitch: float = Field(
        2.0,
        gt=0.0,
        description="radial distance between turns of the search spiral [m]; below the 42 deg "
        "footprint "
        "width at the search height so the turns overlap (chosen here)",
    )
    search_max_radius: float = Field(
        10.0,
        gt=0.0,
        description="the search spiral restarts at its centre once it reaches this radius [m] "
        "(chosen here)",
    )
    acquire_max_age: float = Field(
        0.1,
        gt=0.0,
        description="the marker counts as acquired when it was seen within this time [s] (3 frames "
        "at 30 Hz; chosen here)",
    )
    height_tolerance: float = Field(
        0.3,
        gt=0.0,
        description="an abort climb is complete within this distance of the follow height [m] "
        "(chosen here)",
    )
    climb_speed: float = Field(
        1.5,
        gt=0.0,
        description="vertical speed of abort and failure climbs [m/s] (chosen here, below the fast "
        "set's 4 m/s)",
    )
    failure_brake_time: float = Field(
        1.0,
        gt=0.0,
        description="after a predictor or MPC failure, brake and climb for this long before "
        "searching "
        "again [s] (chosen here)",
    )
    # --- landing --------------------------------------------------------------------------------
    min_follow_time: float = Field(
        1.0,
        ge=0.0,
        description="follow this long after (re-)acquiring the marker before a landing may "
        "start [s] "
        "(chosen here)",
    )
    descent_speed: float = Field(
        1.0,
        gt=0.0,
        description="descent speed of the landing profile from the follow height to the gate "
        "height [m/s] "
        "(chosen here)",
    )
    gate_height: float = Field(
        1.0,
        gt=0.0,
        description="gear height above the deck where the UAV waits for the touchdown gate [m]; "
        "inside "
        "the J2 region below h_d = 1.1 m (paper, eq. of f)",
    )
    final_descent_speed: float = Field(
        0.7,
        gt=0.0,
        description="descent speed relative to the deck after the gate opened [m/s] (chosen "
        "here from the stopping distance; why and what was measured: docs/mission.md, "
        "parameter table)",
    )
    touchdown_press: float = Field(
        0.1,
        ge=0.0,
        description="the final-descent reference ends this far below the deck surface so that "
        "the gear "
        "makes firm contact [m] (chosen here)",
    )
    final_commit_height: float = Field(
        0.4,
        gt=0.0,
        description="below this gear height above the deck the final descent is committed: marker "
        "loss and the offset check no longer abort it [m]; the stopping distance v tau + v^2 / "
        "(2 a_z) from final_descent_speed plus the deck's heave (check_feasible; sources and "
        "measurements: docs/mission.md, parameter table)",
    )
    view_margin: float = Field(
        0.3,
        ge=0.0,
        description="while waiting for the gate (descent and hold) the UAV stays high enough that "
        "the deck centre lies this far inside the camera's narrow footprint half width at the "
        "current offset, climbing above the gate height when it lags in a turn [m] (chosen here)",
    )
    gate_offset: float = Field(
        0.3,
        gt=0.0,
        description="the gate opens only when the UAV-deck horizontal offset, now and predicted at "
        "touchdown, is below this [m] (chosen here; well inside the 1.0 m success radius)",
    )
    gate_relative_speed: float = Field(
        0.5,
        gt=0.0,
        description="the gate opens only when the horizontal UAV-deck relative speed is below this "
        "[m/s] (chosen here)",
    )
    gate_marker_age: float = Field(
        0.1,
        gt=0.0,
        description="the gate opens, and the final descent goes on above the commit height, only "
        "while the marker was seen within this time [s] (chosen here: one missed 30 Hz frame plus "
        "the 40 ms latency)",
    )
    final_abort_offset: float = Field(
        0.6,
        gt=0.0,
        description="abort the final descent when the estimated horizontal offset exceeds this [m] "
        "(chosen here; between the gate offset and the success radius)",
    )
    rangefinder_tolerance: float = Field(
        0.3,
        gt=0.0,
        description="abort the final descent when the rangefinder and the predicted deck height "
        "disagree by more than this [m]: the rangefinder is not over the deck (chosen here)",
    )
    # --- retry policy ---------------------------------------------------------------------------
    max_attempts: int = Field(
        10,
        ge=1,
        description="landing attempts of one mission, first one included; after the last abort the "
        "UAV keeps following (chosen here)",
    )

    @model_validator(mode="after")
    def _consistent(self) -> MissionConfig:
        half = self.deck_size / 2.0
        rules = [
            (
                "success_radius",
                self.success_radius <= half,
                f"success_radius {self.success_radius} m must fit in the deck (<= deck_size / 2 "
                f"= {half} m)",
            ),
            (
                "final_abort_offset",
                self.gate_offset < self.final_abort_offset <= self.success_radius,
                f"final_abort_offset {self.final_abort_offset} m must lie in (gate_offset "
                f"{self.gate_offset} m, success_radius {self.success_radius} m]",
            ),
            (
                "gate_height",
                self.success_height < self.gate_height < self.follow_height,
                f"gate_height {self.gate_height} m must lie between success_height "
                f"{self.success_height} m and follow_height {self.follow_height} m",
            ),
            (
                "search_height",
                self.search_height >= self.follow_height,
                f"search_height {self.search_height} m must be >= follow_height "
                f"{self.follow_height} m",
            ),
            (
                "acquire_max_age",
                self.acquire_max_age <= self.abort_timeout,
                f"acquire_max_age {self.acquire_max_age} s must be <= abort_timeout "
                f"{self.abort_timeout} s",
            ),
            (
                "gate_marker_age",
                self.gate_marker_age <= self.abort_timeout,
                f"gate_marker_age {self.gate_marker_age} s must be <= abort_timeout "
                f"{self.abort_timeout} s",
            ),
        ]
        for name, ok, message in rules:
            if not ok:
                raise ValueError(f"{name}: {message}")
        return self

    def is_success(self, offset: float, height: float) -> bool:
        """The paper's success rule: ``offset`` [m] from the deck centre within ``success_radius``
        and the gear ``height`` [m] above the deck within ``success_height``."""
        return offset <= self.success_radius and height <= self.success_height


class VehicleLimits(Config):
    """What the vehicle can do, as the mission needs to know it (from the MPC constraint set
    and the camera).

    No defaults: the caller builds it from the vehicle's own configs (the MPC's constraint set,
    e.g. MRS "fast": horizontal 8 m/s and 4 m/s^2, vertical 4 m/s; the camera's field of view and
    the marker's detection range), so each number keeps its one source.
    """

    max_horizontal_speed: float = Field(gt=0.0, description="horizontal speed bound [m/s]")
    max_horizontal_acceleration: float = Field(
        gt=0.0, description="horizontal acceleration bound [m/s^2]"
    )
    max_vertical_speed: float = Field(gt=0.0, description="vertical speed bound [m/s]")
    max_vertical_acceleration: float = Field(
        gt=0.0, description="vertical acceleration bound [m/s^2]"
    )
    camera_fov_x_deg: float = Field(
        gt=0.0, lt=180.0, description="camera field of view, wide side [deg]"
    )
    camera_fov_y_deg: float = Field(
        gt=0.0, lt=180.0, description="camera field of view, narrow side [deg]"
    )
    camera_range: float = Field(
        gt=0.0, description="largest camera-to-marker distance with detections [m]"
    )
    camera_height: float = Field(
        ge=0.0, description="height of the camera above the bottom of the landing gear [m]"
    )
    vertical_response_time: float = Field(
        ge=0.0,
        le=5.0,
        description="time constant of the vehicle's vertical velocity response to its velocity "
        "command [s] (a first-order lag: 1 / the velocity gain of its velocity loop; "
        "`curvitrack identify-vehicle` fits it from a step log); while the vehicle lags by it, a "
        "stop from v takes v * this longer than v^2 / (2 a_z)",
    )
    horizontal_response_time: float | None = Field(
        None,
        ge=0.0,
        le=5.0,
        description="time constant of the vehicle's horizontal velocity response to its velocity "
        "command [s] (first-order lag; PX4's default horizontal velocity gain MPC_XY_VEL_P_ACC "
        "1.8 1/s gives ~0.55 s, docs/mission.md 'Vehicle interfaces'); None: the same as "
        "vertical_response_time",
    )
    command_delay: float = Field(
        0.0,
        ge=0.0,
        le=1.0,
        description="pure delay between a command leaving the autopilot and the vehicle acting "
        "on it [s] (transport and the vehicle's own setpoint handling; identify-vehicle fits it), "
        "of the horizontal axes and the heading, and of the vertical one unless "
        "vertical_command_delay is given",
    )
    vertical_command_delay: float | None = Field(
        None,
        ge=0.0,
        le=1.0,
        description="the vertical axis' delay [s] where it differs from command_delay (a "
        "multicopter's thrust answers before its tilt: identify-vehicle fits each axis; "
        "docs/mission.md 'Vehicle interfaces'); None: command_delay",
    )

    @property
    def vertical_delay(self) -> float:
        """The vertical axis' command delay [s] (``vertical_command_delay``, else
        ``command_delay``)."""
        if self.vertical_command_delay is None:
            return self.command_delay
        return self.vertical_command_delay

    @property
    def horizontal_lag(self) -> float:
        """The horizontal response time [s] (``horizontal_response_time``, else the vertical)."""
        if self.horizontal_response_time is None:
            return self.vertical_response_time
        return self.horizontal_response_time


def stopping_distance(speed: float, vehicle: VehicleLimits) -> float:
    """Distance [m] the vehicle sinks while it stops a descent at ``speed`` [m/s]: its velocity
    lags the reference by ``vertical_response_time`` and the reference decelerates at the
    vertical acceleration bound, d = v tau + v^2 / (2 a_z)."""
    return speed * vehicle.vertical_response_time + speed**2 / (
        2.0 * vehicle.max_vertical_acceleration
    )


def footprint_half_width(height: float, fov_deg: float) -> float:
    """Half width [m] of a downward camera's ground footprint at ``height`` [m] for a FOV [deg]."""
    return height * math.tan(math.radians(fov_deg) / 2.0)


def height_to_see(offset: float, margin: float, fov_deg: float) -> float:
    """Camera height [m] at which a point ``offset`` [m] off the camera's nadir lies ``margin`` [m]
    inside the footprint half width of a FOV [deg] (inverse of :func:`footprint_half_width`)."""
    return (offset + margin) / math.tan(math.radians(fov_deg) / 2.0)


def check_feasible(mission: MissionConfig, vehicle: VehicleLimits) -> None:
    """Raise :class:`InputError` naming each mission field the vehicle cannot fly or see.

    Speeds must lie within the constraint set; the marker must be inside the camera's range from
    the follow and search heights (straight below, the camera's best case); at the gate height the
    gate offset must lie inside the narrow half of the footprint, else the gate could only open
    with the marker out of view.
    """
    problems = []
    for name in ("search_speed",):
        value = getattr(mission, name)
        if value > vehicle.max_horizontal_speed:
            problems.append(
                f"{name}: {value} m/s exceeds the vehicle's horizontal speed bound "
                f"{vehicle.max_horizontal_speed} m/s"
            )
    for name in ("descent_speed", "final_descent_speed", "climb_speed"):
        value = getattr(mission, name)
        if value > vehicle.max_vertical_speed:
            problems.append(
                f"{name}: {value} m/s exceeds the vehicle's vertical speed bound "
                f"{vehicle.max_vertical_speed} m/s"
            )
    for name in ("follow_height", "search_height"):
        distance = getattr(mission, name) + vehicle.camera_height
        if distance > vehicle.camera_range:
            problems.append(
                f"{name}: the camera ({distance:.2f} m above the deck) cannot see the marker "
                f"beyond its range {vehicle.camera_range} m"
            )
    stopping = stopping_distance(mission.final_descent_speed, vehicle)
    if mission.final_commit_height < stopping:
        problems.append(
            f"final_commit_height: {mission.final_commit_height} m is below the "
            f"{stopping:.2f} m the vehicle needs to stop from final_descent_speed "
            f"{mission.final_descent_speed} m/s (at {vehicle.max_vertical_acceleration} m/s^2, "
            f"responding in {vehicle.vertical_response_time} s): an abort there would still "
            "touch down, off the deck if it drifts"
        )
    if mission.final_commit_height >= mission.gate_height:
        problems.append(
            f"final_commit_height: {mission.final_commit_height} m must be below gate_height "
            f"{mission.gate_height} m"
        )
    narrow = min(vehicle.camera_fov_x_deg, vehicle.camera_fov_y_deg)
    half = footprint_half_width(mission.gate_height + vehicle.camera_height, narrow)
    if mission.gate_offset > half:
        problems.append(
            f"gate_offset: {mission.gate_offset} m lies outside the camera footprint at the "
            f"gate height (half width {half:.2f} m for a {narrow} deg field of view)"
        )
    if problems:
        raise InputError(
            "mission config is not feasible for this vehicle:\n  " + "\n  ".join(problems)
        )
