"""curvitrack: predict a fast, turning USV from pose alone, chase it with an MPC and land on it.

Implements Gupta et al., "CurviTrack: Curvilinear Trajectory Tracking for High-speed Chase of a
USV", IEEE RA-L 2025 (doi 10.1109/LRA.2025.3546079).

Layers (data flow): ``sim`` (world: vessel, waves, sensors, quadrotor) -> ``prediction`` (USV
motion predictors) -> ``control`` (MPC, mission) -> ``sim``. ``prediction`` and ``control`` never
import ``sim``: they run on real vehicles.
"""

__version__ = "0.1.0"
