"""downswing's numerical core: the mechanics of the golf swing (R. S. Sharp).

Pure numerics — no web, database or task-queue imports.  SI units throughout; swing-plane
coordinates have their origin at the hub n0, ``y`` horizontal toward the target, ``z`` up the
plane.  The public names are re-exported here; modules hold one idea of the paper each.
"""

from sim.fit import FitResult, fit
from sim.jsonable import finite
from sim.models import MODELS, Model, ParameterError, get_model
from sim.optimize import OptimizeResult, optimize
from sim.presets import PRESETS, preset, standard_man
from sim.progress import Cancelled, Progress
from sim.recording import Recording, RecordingError
from sim.release import phase1, printed_phase1, simulated_release
from sim.scaling import scale
from sim.simulate import BatchResult, SwingResult, simulate, simulate_batch
from sim.studies import run_study
from sim.synth import synthesize

__all__ = [
    "MODELS",
    "PRESETS",
    "BatchResult",
    "Cancelled",
    "FitResult",
    "Model",
    "OptimizeResult",
    "ParameterError",
    "Progress",
    "Recording",
    "RecordingError",
    "SwingResult",
    "finite",
    "fit",
    "get_model",
    "optimize",
    "phase1",
    "preset",
    "printed_phase1",
    "run_study",
    "scale",
    "simulate",
    "simulate_batch",
    "simulated_release",
    "standard_man",
    "synthesize",
]
