"""The vessel's ground-truth trajectory, as the simulator records it.

All arrays are sampled at the same times ``t``. Positions, velocities and the deck's vertical
motion are in the world frame (ENU); ``surge``/``sway`` are body-frame velocities (x forward,
y left). ``z``, ``roll`` and ``pitch`` are the deck's wave-induced motion at the deck centre.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import NDArray

from curvitrack.io.poselog import PoseLog

#: Columns that ``truth.csv`` carries beyond the pose columns.
TRUTH_EXTRA_COLUMNS = ("vx", "vy", "vz", "heading_rate", "roll", "pitch", "surge", "sway")


@dataclass
class VesselTrajectory:
    """Ground truth of one simulated vessel run (SI units, world frame ENU, heading CCW from east).

    Attributes:
        t: time [s].
        x, y, z: deck-centre position [m]; z is the heave about the mean water level.
        roll, pitch, heading: attitude [rad] (heading wrapped to [-pi, pi)).
        vx, vy, vz: world-frame velocity [m/s].
        heading_rate: yaw rate [rad/s].
        surge, sway: body-frame velocity [m/s].
        thrust_left, thrust_right: applied thruster forces [N].
    """

    t: NDArray[np.float64]
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    z: NDArray[np.float64]
    roll: NDArray[np.float64]
    pitch: NDArray[np.float64]
    heading: NDArray[np.float64]
    vx: NDArray[np.float64]
    vy: NDArray[np.float64]
    vz: NDArray[np.float64]
    heading_rate: NDArray[np.float64]
    surge: NDArray[np.float64]
    sway: NDArray[np.float64]
    thrust_left: NDArray[np.float64]
    thrust_right: NDArray[np.float64]

    def __len__(self) -> int:
        return len(self.t)

    def to_pose_log(self) -> PoseLog:
        """The truth as a pose log with the extra columns of ``truth.csv``."""
        return PoseLog(
            t=self.t,
            x=self.x,
            y=self.y,
            z=self.z,
            heading=self.heading,
            extras={name: getattr(self, name) for name in TRUTH_EXTRA_COLUMNS},
        )

    def select(self, mask: NDArray[np.bool_] | NDArray[np.int_]) -> VesselTrajectory:
        """Samples chosen by a mask or index array."""
        return VesselTrajectory(**{f.name: getattr(self, f.name)[mask] for f in fields(self)})
