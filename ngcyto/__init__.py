"""ngcyto: finite-strain poroviscoelastic cytoplasm probed by a bead (optical tweezers)."""
from .problem import BoundarySpec, ConvergenceError, Prescribed, Problem
from .result import Result
from .scene import Scene
from .simulate import simulate

__version__ = "0.1.0"
__all__ = ["Scene", "simulate", "Result", "ConvergenceError", "Problem", "BoundarySpec", "Prescribed"]
