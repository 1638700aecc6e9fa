"""The synthetic demonstrator: a rendered stick figure performs the classes of `pepper_sim/specs` (and of a
user's spec folder), and the angles are read back from its pixels (see `demonstrator.Demonstrator`)."""

from pepper_sim.demonstrator.demonstrator import Demonstrator, Take, takes_to_motions
from pepper_sim.demonstrator.spec import ClassSpec, SpecError, load_spec, load_specs

__all__ = ["ClassSpec", "Demonstrator", "SpecError", "Take", "load_spec", "load_specs", "takes_to_motions"]
