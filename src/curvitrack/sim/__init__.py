"""The simulated world: vessel and waves, paths and guidance, sensors, quadrotor, closed loop.

Nothing in :mod:`curvitrack.prediction` or :mod:`curvitrack.control` imports this package.
``from curvitrack.sim import ChaseConfig, run_chase`` runs one chase (docs/mission.md). The
exports load on first use (:mod:`curvitrack.lazy`): importing one module of the package (e.g.
``sim.waves``, 0.7 s) does not load the closed loop with the MPC's solvers (3.4 s, measured here).
"""

from typing import TYPE_CHECKING

from curvitrack.lazy import lazy_exports

if TYPE_CHECKING:  # the exports' types for type checkers and IDEs (loaded lazily below)
    from curvitrack.sim.chase_config import ChaseConfig as ChaseConfig
    from curvitrack.sim.chase_config import check_chase as check_chase
    from curvitrack.sim.chase_log import ChaseLog as ChaseLog
    from curvitrack.sim.chase_log import ChaseResult as ChaseResult
    from curvitrack.sim.chase_world import ChaseWorld as ChaseWorld
    from curvitrack.sim.chase_world import Contact as Contact
    from curvitrack.sim.closed_loop import run_chase as run_chase
    from curvitrack.sim.sensor_suite import SensorSuite as SensorSuite

#: exported name -> the module that defines it
_EXPORTS = {
    "ChaseConfig": "chase_config",
    "check_chase": "chase_config",
    "ChaseLog": "chase_log",
    "ChaseResult": "chase_log",
    "ChaseWorld": "chase_world",
    "Contact": "chase_world",
    "run_chase": "closed_loop",
    "SensorSuite": "sensor_suite",
}
__all__ = sorted(_EXPORTS)

__getattr__ = lazy_exports(__name__, _EXPORTS)
