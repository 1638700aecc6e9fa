"""The robot model: joint tables, URDF to MJCF, geometry and servos (imports `pepper_sim.files`)."""
