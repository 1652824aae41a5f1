"""Velocity, acceleration and jerk limits of the UAV: the MRS UAV System constraint sets.

Source: ctu-mrs/mrs_uav_managers, ``config/public/constraint_manager/constraints.yaml`` (sets
``slow``, ``medium``, ``fast``). MRS distinguishes ascending and descending vertical limits; they
are equal in all three sets, so one vertical limit is kept. MRS bounds the *norm* of the horizontal
speed; the MPC applies the horizontal values per axis (x and y separately, a box), so the
horizontal speed may reach sqrt(2) times the value diagonally: pass a tighter user set if the
inner loop enforces the norm.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from pydantic import Field

from curvitrack.configbase import Config


class AxisLimits(Config):
    """Symmetric bounds ``|v| <= speed``, ``|a| <= acceleration``, ``|j| <= jerk`` of one axis."""

    speed: float = Field(gt=0.0, description="speed bound [m/s] (heading: [rad/s])")
    acceleration: float = Field(
        gt=0.0, description="acceleration bound [m/s^2] (heading: [rad/s^2])"
    )
    jerk: float = Field(gt=0.0, description="jerk bound [m/s^3] (heading: [rad/s^3])")


class ConstraintSet(Config):
    """Limits for the horizontal axes (x and y, each), the vertical axis and the heading."""

    horizontal: AxisLimits = Field(description="x and y axis limits (applied per axis)")
    vertical: AxisLimits = Field(description="z axis limits")
    heading: AxisLimits = Field(description="heading limits [rad/s, rad/s^2, rad/s^3]")

    def per_axis(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``(speed, acceleration, jerk)`` bounds, each (4,) in axis order x, y, z, heading."""
        limits = (self.horizontal, self.horizontal, self.vertical, self.heading)
        return (
            np.array([lim.speed for lim in limits]),
            np.array([lim.acceleration for lim in limits]),
            np.array([lim.jerk for lim in limits]),
        )


def _limits(speed: float, acceleration: float, jerk: float) -> AxisLimits:
    return AxisLimits(speed=speed, acceleration=acceleration, jerk=jerk)


#: The MRS constraint sets (mrs_uav_managers constraints.yaml), by name.
MRS_CONSTRAINT_SETS: dict[str, ConstraintSet] = {
    "slow": ConstraintSet(
        horizontal=_limits(1.0, 1.0, 20.0),
        vertical=_limits(1.0, 1.0, 20.0),
        heading=_limits(0.5, 1.0, 10.0),
    ),
    "medium": ConstraintSet(
        horizontal=_limits(4.0, 2.0, 40.0),
        vertical=_limits(2.0, 1.0, 40.0),
        heading=_limits(1.0, 1.0, 20.0),
    ),
    "fast": ConstraintSet(
        horizontal=_limits(8.0, 4.0, 60.0),
        vertical=_limits(4.0, 2.0, 60.0),
        heading=_limits(2.0, 2.0, 40.0),
    ),
}


def constraint_set(name: str) -> ConstraintSet:
    """The MRS constraint set called ``name``; a ValueError lists the valid names."""
    try:
        return MRS_CONSTRAINT_SETS[name]
    except KeyError:
        valid = ", ".join(sorted(MRS_CONSTRAINT_SETS))
        raise ValueError(f"unknown constraint set {name!r}; valid names: {valid}") from None
