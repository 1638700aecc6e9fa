"""The names of the retargeting methods (light: the command line lists them without loading MuJoCo)."""

METHODS = ("3d", "planar")  # `pepper_sim.retarget.frontal.planar_to_joints(method=...)`
DEFAULT_METHOD = "3d"  # the picture in 3D; "planar" keeps the arms in the frontal plane
