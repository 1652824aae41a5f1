"""The rendered camera of ``sim-ros --camera render``: the images, their CameraInfo and the tf
tree that a camera driver and a UAV's state estimator would publish (docs/ros.md, "Camera
input").

At each camera frame time t (``sensor_suite.apriltag.rate``, the first clock time at or after
each k / rate) :meth:`SimCamera.poll` renders the image exposed from t - e to t (e =
``camera_chain.render.exposure_time``; :class:`~curvitrack.sim.camera_render.DeckRenderer`,
``camera_chain``) from the UAV's and the deck's true poses at both ends, the start extrapolated
back from the world's current state (the UAV by its velocity and body rates, the deck by the
vessel's velocity, the heave rate and its angle rates: the in-process rendered camera's rule,
:mod:`curvitrack.sim.rendered_apriltag`). The image is stamped at mid-exposure, t - e / 2, and
delivered ``camera_chain.processing_latency`` after t: the read-out and transfer, and the
detection the node then runs (which takes no simulated time in lock-step), so that its poses
come as late as the in-process chain's. Its draws come from the same generator
(``sensor_rng(seed, "camera_render")``).

The tf tree: ``world`` -> :data:`BASE_FRAME` at every clock step from the UAV's state estimate
(the true pose through the localisation error, as the in-process chain sees it), and
:data:`BASE_FRAME` -> :data:`CAMERA_FRAME` (the images' frame_id) once, static, from
``camera_chain.mount``.
"""

from __future__ import annotations

from collections import deque
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from curvitrack.sim.rendered_apriltag import estimated_pose, render_exposure
from curvitrack.sim.sensors import sensor_rng

if TYPE_CHECKING:
    from curvitrack.sim.chase_config import ChaseConfig
    from curvitrack.sim.chase_world import ChaseWorld

#: the UAV's body frame (REP 105) and the camera's optical frame (REP 103) of the tf tree
BASE_FRAME = "base_link"
CAMERA_FRAME = "camera_optical"
#: tolerance on clock comparisons [s]
_TIME_EPS = 1e-9

F64 = NDArray[np.float64]


class SimCamera:
    """The camera frames of one chase over ROS (module docstring). Needs OpenCV
    (``curvitrack[camera]``)."""

    def __init__(self, config: ChaseConfig, seed: int) -> None:
        from curvitrack.sim.camera_render import DeckRenderer
        from curvitrack.sim.sensor_suite import Schedule

        chain = config.camera_chain
        self.intrinsics, self.mount = chain.intrinsics, chain.mount
        self.renderer = DeckRenderer(chain.intrinsics, chain.mount, chain.layout, chain.render)
        self.rng = sensor_rng(seed, "camera_render")
        self.exposure, self.latency = chain.render.exposure_time, chain.processing_latency
        self._schedule = Schedule(config.sensor_suite.apriltag.rate)
        self._in_flight: deque[tuple[float, float, NDArray[np.uint8]]] = deque()
        self.frames = 0

    def poll(self, world: ChaseWorld) -> list[tuple[float, NDArray[np.uint8]]]:
        """Render the frame due at the world's time; return the frames (stamp [s], mono8
        image) delivered by then, oldest first."""
        t = world.t
        if self._schedule.due(t):
            self.frames += 1
            self._in_flight.append((t + self.latency, t - 0.5 * self.exposure, self._render(world)))
        delivered = []
        while self._in_flight and self._in_flight[0][0] <= t + _TIME_EPS:
            _, stamp, image = self._in_flight.popleft()
            delivered.append((stamp, image))
        return delivered

    def _render(self, world: ChaseWorld) -> NDArray[np.uint8]:
        return render_exposure(self.renderer, world, world.deck_truth(), self.exposure, self.rng)

    def mount_pose(self) -> tuple[F64, F64]:
        """The camera's optical frame in the body frame: (t_bc (3,) [m], R_bc (3, 3))."""
        return np.asarray(self.mount.translation, dtype=float), self.mount.rotation()


def estimated_uav_pose(world: ChaseWorld) -> tuple[F64, F64]:
    """The UAV's pose as its state estimate has it now: (position + e_p, R(delta) R_wb), the
    truth when the localisation error is off (:mod:`curvitrack.sim.localisation`)."""
    return estimated_pose(world.uav.position, world.uav.rotation, world.localisation)
