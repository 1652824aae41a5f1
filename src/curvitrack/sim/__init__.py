"""The simulated world: vessel and waves, paths and guidance, sensors, quadrotor, closed loop.

Nothing in :mod:`curvitrack.prediction` or :mod:`curvitrack.control` imports this package.
"""
