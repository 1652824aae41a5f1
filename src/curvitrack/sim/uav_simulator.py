"""The simulated UAV: :class:`~curvitrack.sim.quadrotor.Quadrotor` plant driven by the MRS-like
:class:`~curvitrack.sim.inner_loop.InnerLoop`, each at its own rate (the ``mrs`` vehicle
interface; a :class:`~curvitrack.sim.vehicle.SimulatedVehicle`).

The closed loop (MPC at 20-50 Hz) calls :meth:`UAVSimulator.command` with a world-frame velocity
and heading-rate reference, then :meth:`UAVSimulator.advance` to the next MPC time; it reads
:meth:`UAVSimulator.mpc_state` (the MPC's 12-state vector, paper eq. for the UAV model) or
:attr:`UAVSimulator.state`. One :meth:`~UAVSimulator.advance` is one call of the compiled loop
:func:`~curvitrack.sim.uav_kernels.advance_uav` (plant steps and inner-loop updates).
"""

from __future__ import annotations

from numpy.typing import ArrayLike

from curvitrack.control.constraints import ConstraintSet
from curvitrack.control.plan import PlanSample
from curvitrack.errors import InputError
from curvitrack.sim.inner_loop import FullStateReference, InnerLoop
from curvitrack.sim.plant_vehicle import PlantVehicle
from curvitrack.sim.quadrotor import Quadrotor
from curvitrack.sim.quadrotor_config import UAVSimConfig
from curvitrack.sim.uav_kernels import advance_uav
from curvitrack.sim.vehicle import VehicleStart


class UAVSimulator(PlantVehicle):
    """Plant + inner loop, stepped at ``config.plant_dt``; controller at ``config.controller.rate``.

    Args:
        config: plant, tracker and controller configs (defaults: T650 class, 3.6 kg).
        limits: the constraint set of the reference tracker (default: the MRS 'fast' set).
        start: where it starts (level at hover thrust; default at rest at the origin).
    """

    def __init__(
        self,
        config: UAVSimConfig | None = None,
        limits: ConstraintSet | None = None,
        start: VehicleStart | None = None,
    ) -> None:
        self.config = config or UAVSimConfig()
        at = start or VehicleStart()
        self.quadrotor = Quadrotor(self.config.quadrotor, at.position, at.heading, at.velocity)
        self.inner_loop = InnerLoop(self.config, limits)

    def command(
        self,
        t: float,
        velocity: ArrayLike,
        heading_rate: float,
        reference: PlanSample | None = None,
    ) -> None:
        """The MPC's reference at ``t`` [s]: world velocity [m/s] (3,), heading rate [rad/s];
        the plan's full-state sample ``reference`` is not used (the tracker makes its own)."""
        self.inner_loop.set_reference(t, velocity, heading_rate)

    def advance(self, until_t: float) -> None:
        """Step plant and inner loop until simulated time ``until_t`` [s] (a last shorter step
        lands on it exactly).

        Raises:
            InputError: if ``until_t`` is not finite or lies before the current time, or if the
                inner loop's rotor commands stop being finite (the plant stops before that step).
        """
        until_t = self.checked_until(until_t)
        quad, loop = self.quadrotor, self.inner_loop
        if not advance_uav(
            quad.array, quad.record, loop.array, loop.tracker.array, loop.record,
            self.config.plant_dt, until_t,
        ):  # fmt: skip
            raise InputError(f"the inner loop's rotor commands are not finite at t = {quad.time} s")

    @property
    def reference(self) -> FullStateReference:
        """The tracker's current full-state reference."""
        return self.inner_loop.reference
