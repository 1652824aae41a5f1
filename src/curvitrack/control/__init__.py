"""UAV control: triple-integrator model, landing MPC, mission (no dependency on curvitrack.sim)."""

from curvitrack.control.constraints import (
    MRS_CONSTRAINT_SETS,
    AxisLimits,
    ConstraintSet,
    constraint_set,
)
from curvitrack.control.landing_cost import LandingCostConfig, landing_cost, landing_weight
from curvitrack.control.mpc import LandingMPC, MPCResult, reference_from_prediction, unwrap_headings
from curvitrack.control.mpc_config import (
    AxisWeights,
    InputChangeWeights,
    MPCConfig,
    SoftConstraintConfig,
    StateWeights,
)
from curvitrack.control.uav_model import AXES, STATE_NAMES, TripleIntegratorModel, axis_matrices

__all__ = [
    "AXES",
    "MRS_CONSTRAINT_SETS",
    "STATE_NAMES",
    "AxisLimits",
    "AxisWeights",
    "ConstraintSet",
    "InputChangeWeights",
    "LandingCostConfig",
    "LandingMPC",
    "MPCConfig",
    "MPCResult",
    "SoftConstraintConfig",
    "StateWeights",
    "TripleIntegratorModel",
    "axis_matrices",
    "constraint_set",
    "landing_cost",
    "landing_weight",
    "reference_from_prediction",
    "unwrap_headings",
]
