"""The names of the retargeting methods (light: the command line lists them without loading MuJoCo)."""

METHODS = ("3d", "planar")  # `pepper_sim.retarget.frontal.planar_to_joints(method=...)`; 3d is the default
