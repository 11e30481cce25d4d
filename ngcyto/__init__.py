"""ngcyto: finite-strain poroviscoelastic cytoplasm probed by a bead (optical tweezers)."""
from .fitting import FitResult, fit
from .recording import Recording, read_recording
from .experiments import EXPERIMENTS, BeadPull, ConfinedCompression, Experiment
from .problem import BoundarySpec, ConvergenceError, Prescribed, Problem, Traction
from .result import Result
from .scene import Scene
from .simulate import simulate
from .sweeps import Sweep, load_sweep, point_result, sweep

__version__ = "0.2.0.dev0"
__all__ = ["Scene", "simulate", "Result", "ConvergenceError", "Problem", "BoundarySpec", "Prescribed", "Traction",
           "Experiment", "BeadPull", "ConfinedCompression", "EXPERIMENTS",
           "Sweep", "sweep", "load_sweep", "point_result", "fit", "FitResult", "Recording", "read_recording"]
