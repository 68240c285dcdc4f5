"""downswing's numerical core: the mechanics of the golf swing (R. S. Sharp).

Pure numerics — no web, database or task-queue imports.  SI units throughout; swing-plane
coordinates have their origin at the hub n0, ``y`` horizontal toward the target, ``z`` up the
plane.  Modules hold one idea of the paper each; the public names are re-exported here.

The re-exports are lazy (PEP 562): ``import sim`` loads nothing, and ``sim.simulate`` loads the
simulator alone, ``sim.fit`` the fit (and scipy's optimisers) when first used.  So a caller
never needs a function-local import to keep its start-up fast.
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from sim.bodies import Addition, Body, standard_body
    from sim.clubs import CLUBS, Club
    from sim.cues import coaching_cues
    from sim.fit import FitResult, fit
    from sim.jsonable import finite
    from sim.landscape import speed_landscape
    from sim.models import MODELS, InputError, Model, ParameterError, get_model
    from sim.optimize import OptimizeResult, optimize
    from sim.presets import PRESETS, preset, standard_man
    from sim.progress import Cancelled, Progress
    from sim.recording import Recording, RecordingError
    from sim.release import phase1, printed_phase1, simulated_release
    from sim.scaling import scale
    from sim.sequence import kinematic_sequence
    from sim.session import Session, SessionSwing, read_session
    from sim.session_fit import SessionFitResult, fit_session
    from sim.session_plan import PlanResult, plan_session
    from sim.simulate import BatchResult, SwingResult, simulate, simulate_batch
    from sim.studies import run_study
    from sim.synth import synthesize
    from sim.warmup import warm_up
    from sim.whatif import what_if

#: Public name -> the module that defines it.
_EXPORTS = {
    "Addition": "sim.bodies",
    "Body": "sim.bodies",
    "standard_body": "sim.bodies",
    "CLUBS": "sim.clubs",
    "Club": "sim.clubs",
    "coaching_cues": "sim.cues",
    "FitResult": "sim.fit",
    "fit": "sim.fit",
    "finite": "sim.jsonable",
    "MODELS": "sim.models",
    "InputError": "sim.models",
    "Model": "sim.models",
    "ParameterError": "sim.models",
    "get_model": "sim.models",
    "OptimizeResult": "sim.optimize",
    "optimize": "sim.optimize",
    "PRESETS": "sim.presets",
    "preset": "sim.presets",
    "standard_man": "sim.presets",
    "Cancelled": "sim.progress",
    "Progress": "sim.progress",
    "Recording": "sim.recording",
    "RecordingError": "sim.recording",
    "phase1": "sim.release",
    "printed_phase1": "sim.release",
    "simulated_release": "sim.release",
    "speed_landscape": "sim.landscape",
    "scale": "sim.scaling",
    "Session": "sim.session",
    "SessionSwing": "sim.session",
    "read_session": "sim.session",
    "SessionFitResult": "sim.session_fit",
    "fit_session": "sim.session_fit",
    "PlanResult": "sim.session_plan",
    "plan_session": "sim.session_plan",
    "kinematic_sequence": "sim.sequence",
    "BatchResult": "sim.simulate",
    "SwingResult": "sim.simulate",
    "simulate": "sim.simulate",
    "simulate_batch": "sim.simulate",
    "run_study": "sim.studies",
    "synthesize": "sim.synth",
    "warm_up": "sim.warmup",
    "what_if": "sim.whatif",
}

__all__ = [
    "CLUBS",
    "MODELS",
    "PRESETS",
    "Addition",
    "BatchResult",
    "Body",
    "Cancelled",
    "Club",
    "FitResult",
    "InputError",
    "Model",
    "OptimizeResult",
    "ParameterError",
    "PlanResult",
    "Progress",
    "Recording",
    "RecordingError",
    "Session",
    "SessionFitResult",
    "SessionSwing",
    "SwingResult",
    "coaching_cues",
    "finite",
    "fit",
    "fit_session",
    "get_model",
    "kinematic_sequence",
    "optimize",
    "phase1",
    "plan_session",
    "preset",
    "printed_phase1",
    "read_session",
    "run_study",
    "scale",
    "simulate",
    "simulate_batch",
    "simulated_release",
    "speed_landscape",
    "standard_body",
    "standard_man",
    "synthesize",
    "warm_up",
    "what_if",
]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'sim' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))


class _Package(types.ModuleType):
    """``sim`` itself.  Importing a submodule binds it as an attribute of its package, and two
    submodules share their names with functions re-exported here (``sim.fit``, ``sim.optimize``,
    ``sim.simulate``): the function keeps the name, as with an eager re-export."""

    def __setattr__(self, name: str, value: Any) -> None:
        if isinstance(value, types.ModuleType) and _EXPORTS.get(name) == value.__name__:
            return
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package
