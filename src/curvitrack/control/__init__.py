"""UAV control: triple-integrator model, landing MPC, mission and the autopilot that runs them
(no dependency on curvitrack.sim: it runs on real vehicles)."""

# landing_cost is both a submodule and a function: imported here, the function keeps the name
from curvitrack.control.landing_cost import LandingCostConfig as LandingCostConfig
from curvitrack.control.landing_cost import landing_cost as landing_cost
from curvitrack.control.landing_cost import landing_weight as landing_weight
from curvitrack.lazy import lazy_exports

#: exported name -> the module that defines it (loaded on first use, curvitrack.lazy)
_EXPORTS = {
    "AXES": "uav_model",
    "Autopilot": "autopilot",
    "AutopilotConfig": "autopilot_config",
    "AutopilotSettings": "autopilot_config",
    "AxisLimits": "constraints",
    "AxisWeights": "mpc_config",
    "Command": "autopilot",
    "ConstraintSet": "constraints",
    "DeckForecast": "mission",
    "InputChangeWeights": "mpc_config",
    "LandingMPC": "mpc",
    "LandingMission": "mission",
    "MPCConfig": "mpc_config",
    "MPCResult": "mpc",
    "MRS_CONSTRAINT_SETS": "constraints",
    "MissionConfig": "mission_config",
    "MissionInputs": "mission",
    "Mode": "mission",
    "STATE_NAMES": "uav_model",
    "SoftConstraintConfig": "mpc_config",
    "StateWeights": "mpc_config",
    "TripleIntegratorModel": "uav_model",
    "UavState": "uav_model",
    "VehicleLimits": "mission_config",
    "HeightProfile": "mission_references",
    "axis_matrices": "uav_model",
    "constraint_set": "constraints",
    "track_deck": "mission_references",
}
__all__ = sorted([*_EXPORTS, "LandingCostConfig", "landing_cost", "landing_weight"])
__getattr__ = lazy_exports(__name__, _EXPORTS)
