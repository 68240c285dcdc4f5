"""Section 4 similarity: scale a golfer (and his club) by a length factor L.

With lengths × L, masses × L³ and g, ρ unchanged, every dimensionless group of Table 5 is
kept when each quantity scales by L to the power its dimensions give (mass ∝ L³, time ∝ √L):
inertias L⁵, torques and stiffnesses L⁴, damping L^4.5, torque rates L^3.5, times √L, rates per
second 1/√L (the tanh switch rate λ included), drag area L².  The swing is then the same swing
at √L the speed, and the club-head speed scales by √L exactly.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from sim.models import ArrayLike, ParameterError, get_model

#: Power of L for each unit used by the models' parameters (mass L³, length L, time √L).
UNIT_EXPONENT: dict[str, float] = {
    "1": 0.0,
    "rad": 0.0,
    "m/s^2": 0.0,
    "kg/m^3": 0.0,
    "m": 1.0,
    "m^2": 2.0,
    "kg": 3.0,
    "kg m^2": 5.0,
    "s": 0.5,
    "1/s": -0.5,
    "N m": 4.0,
    "N m/rad": 4.0,
    "N m/s": 3.5,
    "N m/s^2": 3.0,
    "N m s/rad": 4.5,
}


def exponent(model: str, name: str) -> float:
    """Power of L by which parameter ``name`` of ``model`` scales."""
    spec = get_model(model).parameters.get(name)
    if spec is None:
        raise ParameterError(f"unknown parameter {name!r} for model {model!r}")
    return UNIT_EXPONENT[spec.unit]


def scale(model: str, params: Mapping[str, ArrayLike], L: float) -> dict[str, np.ndarray]:
    """Parameters of the golfer scaled by the length factor ``L`` (section 4).

    Parameters left at their defaults are scaled too, so that the similarity is exact.
    """
    if not L > 0:
        raise ParameterError(f"scale factor L = {L!r} must be positive")
    m = get_model(model)
    table = m.table(params)
    return {
        name: value * L ** UNIT_EXPONENT[m.parameters[name].unit] for name, value in table.items()
    }
