"""ngcyto: finite-strain poroviscoelastic cytoplasm probed by a bead (optical tweezers)."""
from .experiments import EXPERIMENTS, BeadPull, ConfinedCompression, Experiment
from .fitting import FitResult, fit
from .problem import BoundarySpec, ConvergenceError, Prescribed, Problem, Traction
from .recording import Recording, read_recording
from .result import Result
from .scene import Scene
from .settings import Flow, Material, MeshSettings, Numerics, Protocol, Solver, TimeStepping
from .simulate import simulate
from .sweeps import Sweep, load_sweep, point_result, sweep
from .version import __version__

__all__ = ["Scene", "Material", "Flow", "Protocol", "MeshSettings", "Numerics", "TimeStepping", "Solver",
           "simulate", "Result", "ConvergenceError", "Problem", "BoundarySpec", "Prescribed", "Traction",
           "Experiment", "BeadPull", "ConfinedCompression", "EXPERIMENTS",
           "Sweep", "sweep", "load_sweep", "point_result", "fit", "FitResult", "Recording", "read_recording",
           "__version__"]
