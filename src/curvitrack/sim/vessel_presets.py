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
- ``dinghy``: a light 3.1 m roll-up inflatable (towed-dinghy class) with two electric trolling
  motors: light, so its sway decays fast (high lateral drag per mass).
- ``usv-5m``: a 4.5 m monohull survey USV (Clarke et al. 1983 derivatives) that holds 3 m/s.
- ``tanker``: KVLCC2 (MMG standard, Yasukawa and Yoshimura 2015) Froude-scaled to a 16 m model:
  heavy, slow, a long sway time constant, steered by a rudder.

The estimation methods are in :mod:`curvitrack.sim.hull_estimates`; docs/simulator.md lists
every number with its source.
"""

from __future__ import annotations

import math
from typing import TypedDict

from pydantic import Field

from curvitrack.configbase import Config
from curvitrack.errors import InputError
from curvitrack.sim.hull_estimates import (
    RHO_SEA,
    ClarkeHull,
    MmgHull,
    cross_flow_sway,
    cross_flow_yaw,
    hoerner_cross_flow_cd,
    soding_surge_added_mass,
    strip_sway_added_mass,
    strip_yaw_added_mass,
)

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
    max_steering_moment: float = Field(
        default=0.0,
        ge=0,
        description="limit of a rudder-like pure yaw moment [N m] that steers besides the "
        "thrusters' differential (the autopilot gives it the yaw moment first, the thrusters the "
        "rest); 0 = none, the thruster pair steers alone",
    )
    hull_length: float | None = Field(
        default=None,
        gt=0,
        description="waterline length L [m]; only the planar wave forces read it (strip "
        "integration along the hull, curvitrack.sim.disturbances); None: no wave forces",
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


def hull_lateral_drag(params: VesselParams) -> float:
    """The hull's linear lateral drag rate Yv / (m + a22) [1/s]: how fast a sideways velocity
    decays at small sway (the reciprocal of the sway time constant). For documentation tables
    only; no predictor reads it."""
    return params.sway_linear / (params.mass + params.added_mass_sway)


def steady_speed(force: float, linear: float, quadratic: float) -> float:
    """Speed [m/s] at which ``linear u + quadratic u^2`` balances a positive ``force`` [N]."""
    if quadratic == 0.0:
        return force / linear
    return (-linear + math.sqrt(linear * linear + 4.0 * quadratic * force)) / (2.0 * quadratic)


class _HullFields(TypedDict):
    """The VesselParams fields of VRX's WAM-V hull and thrusters (shared by the WAM-V presets)."""

    mass: float
    izz: float
    added_mass_surge: float
    added_mass_sway: float
    added_mass_yaw: float
    thruster_lateral_offset: float
    hull_length: float
    max_forward_thrust: float
    max_reverse_thrust: float
    thruster_time_constant: float


class _DampingFields(TypedDict):
    """The VesselParams damping fields (VRX's two sets)."""

    surge_linear: float
    surge_quadratic: float
    sway_linear: float
    sway_quadratic: float
    yaw_linear: float
    yaw_quadratic: float


_VRX_WAMV_HULL = _HullFields(
    mass=180.0,  # VRX wamv_base.urdf.xacro
    izz=446.0,  # VRX wamv_base.urdf.xacro
    added_mass_surge=0.0,  # VRX sets xDotU = yDotV = nDotR = 0
    added_mass_sway=0.0,
    added_mass_yaw=0.0,
    thruster_lateral_offset=1.027,  # VRX wamv thrusters at y = +-1.027 m
    hull_length=4.88,  # WAM-V 16: 16 ft pontoons (Marine Advanced Research, VRX's hull)
    max_forward_thrust=250.0,  # VRX wamv_gazebo_thruster_config: maxForceFwd
    max_reverse_thrust=100.0,  # VRX: maxForceRev
    thruster_time_constant=0.0,  # VRX thrust plugin applies the command without lag
)
_VRX_NEW_DAMPING = _DampingFields(
    surge_linear=100.0,
    surge_quadratic=150.0,
    sway_linear=100.0,
    sway_quadratic=100.0,
    yaw_linear=800.0,
    yaw_quadratic=800.0,
)
_VRX_GAZEBO11_DAMPING = _DampingFields(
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


# --- dinghy: a 3.1 m roll-up inflatable with two trolling motors ----------------------------------
# Hull: Avon Rover Lite 310 class, 3.10 m long (10 ft 2 in), 42.6 kg (94 lb, manufacturer's figure
# quoted in the inflatableboatzoom review, 2008); beam 1.5 m (roll-ups of this length: 1.45-1.6 m).
# Payload 25 kg (two motors, battery, landing deck; Fossen's Otter carries the same 25 kg).
# Immersed depth 0.12 m (our estimate: inflatable keel and tube bottoms under that load).
_DINGHY_LENGTH = 3.10
_DINGHY_BEAM = 1.5
_DINGHY_DEPTH = 0.12
_DINGHY_MASS = 42.6 + 25.0
_DINGHY_CD = hoerner_cross_flow_cd(_DINGHY_BEAM, _DINGHY_DEPTH)
_DINGHY_M22 = _DINGHY_MASS + strip_sway_added_mass(_DINGHY_LENGTH, _DINGHY_DEPTH)
_DINGHY_IZZ = _DINGHY_MASS * (0.25 * _DINGHY_LENGTH) ** 2  # yaw gyration 0.25 L (as Otter)
_DINGHY_M66 = _DINGHY_IZZ + strip_yaw_added_mass(_DINGHY_LENGTH, _DINGHY_DEPTH)
# Two Minn Kota Endura C2 30 trolling motors: 30 lbf = 133.4 N each (manufacturer's rating).
_DINGHY_THRUST = 30.0 * 4.448
# Top speed = displacement hull speed 1.34 sqrt(L / ft) kn (the naval-architecture rule of thumb):
# 2.2 m/s for 3.1 m, so Xu = 2 F / Umax as Fossen sets the Otter's surge damping.
_DINGHY_UMAX = 1.34 * math.sqrt(_DINGHY_LENGTH / 0.3048) * 0.5144
# Sway time constant 0.5 s (our choice: half the Otter's 1 s of Fossen's otter.py, for the
# high-drag towed dinghy of the paper's real-world tests); yaw time constant 1 s as the Otter's.
_DINGHY_SWAY_TIME = 0.5
_DINGHY_YAW_TIME = 1.0

# --- usv-5m: a 4.5 m survey monohull --------------------------------------------------------------
# Main particulars (our choice, the 4-5 m survey-USV class): 4.5 m x 1.8 m, draft 0.25 m,
# Cb 0.45 (0.93 t). Linear derivatives by Clarke et al. (1983) at 3 m/s, the speed it must hold.
_USV5 = ClarkeHull(length=4.5, beam=1.8, draft=0.25, block_coefficient=0.45, reference_speed=3.0)
_USV5_MASS = RHO_SEA * _USV5.volume
_USV5_CD = hoerner_cross_flow_cd(_USV5.beam, _USV5.draft)
# Propulsion (our design, as for ``fast``): two 1 kN outboards at +-B/3 and a top speed of
# 4.5 m/s, with Xu = 2 F / Umax as Fossen sets the Otter's; it holds 3 m/s in 15 m turns.
_USV5_THRUST = 1000.0
_USV5_UMAX = 4.5

# --- tanker: KVLCC2 at 1/20 -----------------------------------------------------------------------
# Yasukawa and Yoshimura (2015), Tables 1-4 (KVLCC2 full scale): L 320 m, B 58 m, d 20.8 m,
# displacement 312 600 m^3, m_x' 0.022, m_y' 0.223, J_z' 0.011, R_0' 0.022, Y_v' -0.315,
# N_r' -0.049, radius of gyration 0.25 L, f_alpha 2.747, x_R' -0.5, a_H 0.312, x_H' -0.464;
# rudder area 112.5 m^2 (0.0539 m^2 on their 7 m model); service speed 15.5 kn (SIMMAN 2008).
_KVLCC2 = MmgHull(
    length=320.0,
    beam=58.0,
    draft=20.8,
    volume=312600.0,
    service_speed=15.5 * 0.5144,
    added_mass_surge=0.022,
    added_mass_sway=0.223,
    added_mass_yaw=0.011,
    resistance=0.022,
    sway_damping=0.315,
    yaw_damping=0.049,
    yaw_gyration=0.25,
    rudder_area=112.5,
    rudder_lift_slope=2.747,
    rudder_max_angle=35.0,
    rudder_position=0.5,
    hull_rudder_factor=0.312,
    hull_rudder_position=0.464,
)
# Scale 1/20 (our choice): 16 m x 2.9 m, 40 t, the 2 m deck fits its beam, service speed 1.78 m/s.
_TANKER = _KVLCC2.model(1.0 / 20.0)
_TANKER_CD = hoerner_cross_flow_cd(_TANKER.beam, _TANKER.draft)
_TANKER_A11, _TANKER_A22, _TANKER_A66 = _TANKER.added_masses()
# Twin screws at +-B/4 (our choice) whose full thrust balances the resistance at 1.1 x the service
# speed (our choice: a 10 % reserve above service speed); VRX's forward/reverse ratio 2.5.
_TANKER_THRUST = 0.5 * _TANKER.surge_quadratic() * (1.1 * _TANKER.service_speed) ** 2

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
        hull_length=2.0,  # Fossen otter.py: L = 2.0 m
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
        **(_VRX_WAMV_HULL | {"max_forward_thrust": 2700.0, "max_reverse_thrust": 1080.0}),
        **_VRX_NEW_DAMPING,
    ),
    "dinghy": VesselParams(
        name="dinghy",
        hull_length=_DINGHY_LENGTH,
        mass=_DINGHY_MASS,
        izz=_DINGHY_IZZ,
        added_mass_surge=soding_surge_added_mass(_DINGHY_MASS / RHO_SEA, _DINGHY_LENGTH),
        added_mass_sway=_DINGHY_M22 - _DINGHY_MASS,
        added_mass_yaw=_DINGHY_M66 - _DINGHY_IZZ,
        surge_linear=2.0 * _DINGHY_THRUST / _DINGHY_UMAX,
        surge_quadratic=0.0,
        sway_linear=_DINGHY_M22 / _DINGHY_SWAY_TIME,
        sway_quadratic=cross_flow_sway(_DINGHY_LENGTH, _DINGHY_DEPTH, _DINGHY_CD),
        yaw_linear=_DINGHY_M66 / _DINGHY_YAW_TIME,
        yaw_quadratic=cross_flow_yaw(_DINGHY_LENGTH, _DINGHY_DEPTH, _DINGHY_CD),
        munk_moment=False,  # no Nv in our model to balance it (as Fossen's otter.py)
        thruster_lateral_offset=0.45,  # two motors on the 1.1 m transom (our choice)
        max_forward_thrust=_DINGHY_THRUST,
        max_reverse_thrust=0.4 * _DINGHY_THRUST,  # VRX's reverse/forward ratio
        thruster_time_constant=1.0,  # electric drive, as Fossen's Otter propellers
    ),
    "usv-5m": VesselParams(
        name="usv-5m",
        hull_length=_USV5.length,
        mass=_USV5_MASS,
        izz=_USV5_MASS * (0.25 * _USV5.length) ** 2,  # yaw gyration 0.25 L (Fossen, small craft)
        added_mass_surge=soding_surge_added_mass(_USV5.volume, _USV5.length),
        added_mass_sway=_USV5.sway_added_mass(),
        added_mass_yaw=_USV5.yaw_added_mass(),
        surge_linear=2.0 * _USV5_THRUST / _USV5_UMAX,
        surge_quadratic=0.0,
        sway_linear=_USV5.sway_damping(),
        sway_quadratic=cross_flow_sway(_USV5.length, _USV5.draft, _USV5_CD),
        yaw_linear=_USV5.yaw_damping(),
        yaw_quadratic=cross_flow_yaw(_USV5.length, _USV5.draft, _USV5_CD),
        munk_moment=False,  # no Nv in our model to balance it (as Fossen's otter.py)
        thruster_lateral_offset=0.6,  # outboards at +-B/3 (our choice)
        max_forward_thrust=_USV5_THRUST,
        max_reverse_thrust=0.4 * _USV5_THRUST,  # VRX's reverse/forward ratio
        thruster_time_constant=1.0,  # electric drive, as Fossen's Otter propellers
    ),
    "tanker": VesselParams(
        name="tanker",
        hull_length=_TANKER.length,
        mass=_TANKER.mass(),
        izz=_TANKER.izz(),
        added_mass_surge=_TANKER_A11,
        added_mass_sway=_TANKER_A22,
        added_mass_yaw=_TANKER_A66,
        surge_linear=0.0,  # MMG: X_0 = -R_0' 0.5 rho L d U^2, purely quadratic
        surge_quadratic=_TANKER.surge_quadratic(),
        sway_linear=_TANKER.sway_linear(),
        sway_quadratic=cross_flow_sway(_TANKER.length, _TANKER.draft, _TANKER_CD),
        yaw_linear=_TANKER.yaw_linear(),
        yaw_quadratic=cross_flow_yaw(_TANKER.length, _TANKER.draft, _TANKER_CD),
        munk_moment=False,  # MMG's measured hull moment N_H already contains it
        thruster_lateral_offset=0.25 * _TANKER.beam,
        max_forward_thrust=_TANKER_THRUST,
        max_reverse_thrust=0.4 * _TANKER_THRUST,  # VRX's reverse/forward ratio
        thruster_time_constant=1.0,  # our choice: as the Otter's propellers
        max_steering_moment=_TANKER.rudder_moment(),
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
