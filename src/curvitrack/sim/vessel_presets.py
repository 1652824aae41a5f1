"""Vessel parameter sets for the 3-DOF manoeuvring model (:mod:`curvitrack.sim.vessel`).

Each preset is a :class:`VesselParams`: the numbers of one vessel with their units and sources.
Sign convention: damping and added-mass values are stored as positive magnitudes (Fossen's
hydrodynamic derivatives are negative: ``Xu = -surge_linear`` etc.). Thrusters sit at
``+-thruster_lateral_offset`` from the centreline (body y, left positive) and push along body x.

Presets (:data:`VESSEL_PRESETS`):

- ``wamv``: WAM-V as in the current VRX (osrf/vrx, ``wamv_gazebo_dynamics_plugin.xacro``):
  m 180 kg, Izz 446 kg m^2, xU 100, xUU 150, yV 100, yVV 100, nR 800, nRR 800, added mass 0,
  thrusters 250 N forward / 100 N reverse; Coriolis applied (the physical default).
- ``wamv-gazebo11``: the Gazebo-11 VRX set (xU 51.3, xUU 72.4, yV 40, yVV 0, nR 400, nRR 0),
  Coriolis applied.
- ``otter``: Maritime Robotics Otter after Fossen's PythonVehicleSimulator (``otter.py``).
- ``fast``: a WAM-V hull (current VRX damping) with thrusters strong enough to hold 5 m/s in
  turns, for the paper's high-speed chase.
"""

from __future__ import annotations

import math

from pydantic import Field

from curvitrack.configbase import Config
from curvitrack.errors import InputError

#: Gravity [m/s^2], used only to convert Fossen's bollard pulls given in kgf.
_G = 9.81


class VesselParams(Config):
    """Parameters of one surface vessel (SI units, body frame x forward, y left, z up)."""

    name: str = Field(description="preset name, for messages and logs")
    mass: float = Field(gt=0, description="rigid-body mass m [kg]")
    izz: float = Field(gt=0, description="yaw moment of inertia about the body origin Izz [kg m^2]")
    added_mass_surge: float = Field(ge=0, description="surge added mass -Xudot [kg]")
    added_mass_sway: float = Field(ge=0, description="sway added mass -Yvdot [kg]")
    added_mass_yaw: float = Field(ge=0, description="yaw added inertia -Nrdot [kg m^2]")
    surge_linear: float = Field(ge=0, description="linear surge damping -Xu [N s/m]")
    surge_quadratic: float = Field(ge=0, description="quadratic surge damping -Xuu [N s^2/m^2]")
    sway_linear: float = Field(ge=0, description="linear sway damping -Yv [N s/m]")
    sway_quadratic: float = Field(ge=0, description="quadratic sway damping -Yvv [N s^2/m^2]")
    yaw_linear: float = Field(ge=0, description="linear yaw damping -Nr [N m s]")
    yaw_quadratic: float = Field(ge=0, description="quadratic yaw damping -Nrr [N m s^2]")
    apply_added_mass_coriolis: bool = Field(
        default=True,
        description="apply the added-mass Coriolis/centripetal forces C_A(nu) nu and the Munk "
        "moment (physics); False reproduces VRX's Gazebo-11 dynamics plugin, which computes C_A "
        "but never applies it (osrf/vrx#441, PR #466). The rigid-body Coriolis C_RB is always "
        "applied: in Gazebo the physics engine integrates the rigid body in the world frame. With "
        "VRX's zero added mass the switch changes nothing; it matters for hulls with added mass",
    )
    munk_moment: bool = Field(
        default=True,
        description="keep the added-mass Munk moment (Xudot - Yvdot) u v in yaw (only with "
        "apply_added_mass_coriolis); Fossen's Otter model drops it because it is not balanced by "
        "nonlinear damping there",
    )
    thruster_lateral_offset: float = Field(
        gt=0, description="lateral distance of each thruster from the centreline [m]"
    )
    max_forward_thrust: float = Field(gt=0, description="max forward force of one thruster [N]")
    max_reverse_thrust: float = Field(
        gt=0, description="max reverse force of one thruster (magnitude) [N]"
    )
    thruster_time_constant: float = Field(
        ge=0, description="first-order lag of the applied thrust behind the command [s]; 0 = none"
    )
    deck_length: float = Field(
        default=2.0, gt=0, description="landing deck length along body x [m] (paper: 2 m x 2 m)"
    )
    deck_width: float = Field(
        default=2.0,
        gt=0,
        description="landing deck width along body y [m]; marker at the deck centre = body origin",
    )

    def max_straight_speed(self) -> float:
        """Steady surge speed [m/s] at full forward thrust on both thrusters, straight ahead.

        Solves the surge balance 2 F_max = Xu u + Xuu u^2 (Fossen 3-DOF model with v = r = 0).
        """
        return steady_speed(2.0 * self.max_forward_thrust, self.surge_linear, self.surge_quadratic)

    def surge_drag(self, speed: float) -> float:
        """Surge damping force [N] at surge speed ``speed`` [m/s]: Xu u + Xuu |u| u."""
        return self.surge_linear * speed + self.surge_quadratic * abs(speed) * speed


def steady_speed(force: float, linear: float, quadratic: float) -> float:
    """Speed [m/s] at which ``linear u + quadratic u^2`` balances a positive ``force`` [N]."""
    if quadratic == 0.0:
        return force / linear
    return (-linear + math.sqrt(linear * linear + 4.0 * quadratic * force)) / (2.0 * quadratic)


_VRX_WAMV_HULL = dict(
    mass=180.0,  # VRX wamv_base.urdf.xacro
    izz=446.0,  # VRX wamv_base.urdf.xacro
    added_mass_surge=0.0,  # VRX sets xDotU = yDotV = nDotR = 0
    added_mass_sway=0.0,
    added_mass_yaw=0.0,
    thruster_lateral_offset=1.027,  # VRX wamv thrusters at y = +-1.027 m
    max_forward_thrust=250.0,  # VRX wamv_gazebo_thruster_config: maxForceFwd
    max_reverse_thrust=100.0,  # VRX: maxForceRev
    thruster_time_constant=0.0,  # VRX thrust plugin applies the command without lag
)
_VRX_NEW_DAMPING = dict(
    surge_linear=100.0,
    surge_quadratic=150.0,
    sway_linear=100.0,
    sway_quadratic=100.0,
    yaw_linear=800.0,
    yaw_quadratic=800.0,
)
_VRX_GAZEBO11_DAMPING = dict(
    surge_linear=51.3,
    surge_quadratic=72.4,
    sway_linear=40.0,
    sway_quadratic=0.0,
    yaw_linear=400.0,
    yaw_quadratic=0.0,
)

# Otter (Fossen, PythonVehicleSimulator otter.py): hull 55 kg + payload 25 kg; radius of gyration in
# yaw 0.25 L = 0.5 m about the CG, CG 0.1375 m ahead of the origin after adding the payload, so
# Izz about the origin = 55 * 0.5^2 + 55 * 0.1375^2 + 80 * 0.1375^2 = 16.3 kg m^2 (the hull's
# yaw inertia about its CG, 14.8 kg m^2, is what the added-mass rule uses). Thrusters at +-0.395 m
# with bollard pulls of 24.4 kgf forward and 13.6 kgf reverse for both together (half each).
_OTTER_HULL_MASS = 55.0
_OTTER_MASS = _OTTER_HULL_MASS + 25.0
_OTTER_IZZ_CG = 14.79
_OTTER_IZZ = 16.30
_OTTER_M22 = _OTTER_MASS + 1.5 * _OTTER_HULL_MASS
_OTTER_M66 = _OTTER_IZZ + 1.7 * _OTTER_IZZ_CG
_OTTER_UMAX = 6.0 * 0.5144  # Fossen: max speed 6 kn, used to set Xu

VESSEL_PRESETS: dict[str, VesselParams] = {
    "wamv": VesselParams(name="wamv", **_VRX_WAMV_HULL, **_VRX_NEW_DAMPING),
    "wamv-gazebo11": VesselParams(
        name="wamv-gazebo11",
        **_VRX_WAMV_HULL,
        **_VRX_GAZEBO11_DAMPING,
        apply_added_mass_coriolis=False,  # as VRX's Gazebo-11 plugin runs (osrf/vrx#441)
    ),
    "otter": VesselParams(
        name="otter",
        mass=_OTTER_MASS,
        izz=_OTTER_IZZ,
        added_mass_surge=0.1 * _OTTER_HULL_MASS,  # Xudot = -0.1 m (Fossen)
        added_mass_sway=1.5 * _OTTER_HULL_MASS,  # Yvdot = -1.5 m
        added_mass_yaw=1.7 * _OTTER_IZZ_CG,  # Nrdot = -1.7 Izz
        surge_linear=24.4 * _G / _OTTER_UMAX,  # Xu = -24.4 g / Umax (Fossen)
        surge_quadratic=0.0,
        sway_linear=_OTTER_M22 / 1.0,  # Yv = -M22 / (1 s)
        # Cross-flow drag estimate (ours): 0.5 rho Cd (2 L T) with Cd = 1.0, L = 2 m and the
        # draft T = 0.195 m of Fossen's displacement; otter.py integrates Hoerner's Cd instead.
        sway_quadratic=0.5 * 1025.0 * 1.0 * 2.0 * 2.0 * 0.195,
        yaw_linear=_OTTER_M66 / 1.0,  # Nr = -M66 / (1 s)
        yaw_quadratic=10.0 * _OTTER_M66,  # otter.py: nonlinear yaw damping 10 |Nr| |r| r
        munk_moment=False,  # otter.py neglects the Munk moment
        thruster_lateral_offset=0.395,
        max_forward_thrust=0.5 * 24.4 * _G,
        max_reverse_thrust=0.5 * 13.6 * _G,
        thruster_time_constant=1.0,  # otter.py: propeller time constant T_n = 1 s (on shaft speed)
    ),
    # A WAM-V hull with the current VRX damping needs 100 u + 150 u^2 = 4250 N to hold 5 m/s, so two
    # thrusters of 2.7 kN (VRX's forward/reverse ratio 2.5 kept) reach 5.68 m/s straight: 5.1 m/s
    # after the 10 % turning margin of the runs, with 1150 N left at 5 m/s for the surge loss and
    # the differential thrust of turns; a 2 m x 2 m deck fits the 2.4 m beam.
    "fast": VesselParams(
        name="fast",
        **{**_VRX_WAMV_HULL, "max_forward_thrust": 2700.0, "max_reverse_thrust": 1080.0},
        **_VRX_NEW_DAMPING,
    ),
}


def vessel_preset(name: str) -> VesselParams:
    """The preset called ``name``; :class:`InputError` listing the valid names otherwise."""
    try:
        return VESSEL_PRESETS[name]
    except (KeyError, TypeError):
        raise InputError(
            f"unknown vessel {name!r}; valid vessels: {', '.join(VESSEL_PRESETS)}"
        ) from None
