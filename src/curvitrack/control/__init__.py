"""UAV control: triple-integrator model, landing MPC, mission (no dependency on curvitrack.sim)."""
