"""The coach's what-if, cues and speed landscape of a stored swing: one ``sim`` call each, no job.

Shared by the API (:mod:`app.api.routes.coaching`), the dashboard and the report.  Each reads
the swing's latest succeeded fit (and near-optimal search) through :mod:`app.crud`:

- :func:`what_if`: the fit re-simulated with changed timing (τ_a1, t_w, τ_s2 from t_s, τ_a2
  from t_a), the golfer's strengths τ_smx, τ_amx, τ_wmx, body and club held
  (:func:`sim.whatif.what_if`).  A change the model refuses raises :class:`Refused` naming it.
- :func:`cues`: :func:`sim.cues.coaching_cues` from the fit to the near-optimal swing.
- :func:`landscape`: :func:`sim.landscape.speed_landscape` through both, computed once and
  stored with the near-optimal result (:func:`app.crud.store_with_result`), so that later
  views read it back.
"""

from __future__ import annotations

import math
from typing import Any

from pydantic import BaseModel, Field
from sqlmodel import Session

from app import crud
from app.models import Swing
from app.schemas import Strict
from sim.models import ParameterError

#: The timing a what-if body may carry (sim.whatif.LABELS): which of them a swing takes
#: depends on its fitted model (shoulder-arm-club: τ_a1, t_w, τ_s2, t_s, τ_a2, t_a).
TIMING_DOC = {
    "tau_a0": "arm torque at the start, N m (arm-club models)",
    "tau_a1": "rate of build-up of the arm torque, N m/s",
    "tau_a2": "late arm-torque slope, N m/s (arm-club: the quadratic term, N m/s²)",
    "t_a": "start of the late arm-torque slope, s",
    "tau_s2": "late shoulder-torque slope, N m/s",
    "t_s": "start of the late shoulder-torque slope, s",
    "t_w": "wrist release: the wrist-torque switch time, s",
}
#: The key the landscape is stored under in the near-optimal result's data.
LANDSCAPE_KEY = "landscape"


class NoFit(crud.Conflict):
    """The swing has no succeeded fit (or, for cues and landscape, no near-optimal search)."""


class Refused(ValueError):
    """A what-if change the model refuses: ``field`` names it, the message is the model's."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(message)
        self.field = field


class WhatIfBody(Strict):
    """The timing to change; a parameter left out keeps the fit's value."""

    tau_a0: float | None = Field(None, description=TIMING_DOC["tau_a0"])
    tau_a1: float | None = Field(None, description=TIMING_DOC["tau_a1"])
    tau_a2: float | None = Field(None, description=TIMING_DOC["tau_a2"])
    t_a: float | None = Field(None, description=TIMING_DOC["t_a"])
    tau_s2: float | None = Field(None, description=TIMING_DOC["tau_s2"])
    t_s: float | None = Field(None, description=TIMING_DOC["t_s"])
    t_w: float | None = Field(None, description=TIMING_DOC["t_w"])

    def changes(self) -> dict[str, float]:
        return {k: v for k, v in self.model_dump().items() if v is not None}


class SliderPublic(BaseModel):
    name: str
    lower: float
    upper: float
    unit: str
    label: str
    log: bool = Field(description="best moved on a log scale (a rate)")
    fitted: float
    near_optimal: float | None


class WhatIfPublic(BaseModel):
    """The re-simulated swing: speeds m/s, times s, angles rad."""

    swing_id: int
    fit_job_id: int
    model: str
    changes: dict[str, float] = Field(description="the timing changed, as checked by the model")
    timing: dict[str, float] = Field(description="every timing parameter of the swing simulated")
    reached_ball: bool
    impact_speed: float | None = Field(description="predicted club-head speed at impact, m/s")
    fitted_speed: float | None = Field(description="the fit's own impact speed, m/s")
    impact_time: float | None
    shoulder_impact: float | None = Field(description="shoulder angle θ_s at impact, rad")
    phi: float = Field(description="swing-plane inclination φ, rad (3-D: y, z in that plane)")
    history: dict[str, list[float | None]] = Field(
        description="t, positions (y, z) of shoulder, wrist, shaft and head, speeds, torques, "
        "angular speeds omega_*, sampled every 5 ms"
    )
    message: str


def _fit(session: Session, swing: Swing) -> tuple[int, dict[str, Any]]:
    result = crud.latest_result(session, crud.row_id(swing), "fit")
    if result is None:
        raise NoFit(f"swing {swing.id} has no succeeded fit yet: queue a fit job first")
    return result.job_id, result.summary


def sliders(
    model: str, fitted: dict[str, float], optimal: dict[str, float] | None
) -> list[SliderPublic]:
    """The what-if sliders of ``model`` with the fitted and near-optimal values on each."""
    from sim.whatif import sliders as sim_sliders

    return [
        SliderPublic(
            **s.to_dict(),
            fitted=float(fitted[s.name]),
            near_optimal=None if optimal is None else float(optimal[s.name]),
        )
        for s in sim_sliders(model)
        if s.name in fitted
    ]


def check(model: str, changes: dict[str, float]) -> dict[str, float]:
    """``changes`` as the model accepts them, or :class:`Refused` naming the first it does not
    (the model's own message)."""
    from sim.whatif import check_changes

    for name, value in changes.items():
        try:
            check_changes(model, {name: value})
        except ParameterError as exc:
            raise Refused(name, str(exc)) from exc
    return check_changes(model, changes)


def what_if(session: Session, swing: Swing, changes: dict[str, float]) -> WhatIfPublic:
    """The swing's latest fit re-simulated with ``changes`` (one ``sim`` call)."""
    from sim.whatif import timing_names
    from sim.whatif import what_if as sim_what_if

    fit_job_id, fit = _fit(session, swing)
    model, params = fit["model"], fit["parameters"]
    moved = check(model, changes)
    out = sim_what_if(model, params, moved)
    phi = params.get("phi")
    return WhatIfPublic(
        swing_id=crud.row_id(swing),
        fit_job_id=fit_job_id,
        model=out.model,
        changes=out.changes,
        timing={k: float(out.parameters[k]) for k in timing_names(model)},
        reached_ball=out.reached_ball,
        impact_speed=out.impact_speed,
        fitted_speed=fit.get("impact_speed"),
        impact_time=out.impact_time,
        shoulder_impact=out.shoulder_impact,
        phi=float(phi)
        if isinstance(phi, (int, float)) and math.isfinite(phi)
        else crud.DEFAULT_PHI,
        history=out.history,
        message=out.message,
    )


def cues(bundle: crud.SwingBundle) -> dict[str, Any] | str | None:
    """:meth:`sim.cues.Coaching.to_dict` from the bundle's fit to its near-optimal swing; None
    without both, a string saying why when the model gives none."""
    if not bundle.fit or not bundle.optimize:
        return None
    from sim.cues import coaching_cues

    try:
        return coaching_cues(
            bundle.fit["model"],
            bundle.fit["parameters"],
            bundle.optimize["parameters"],
            bundle.fit.get("uncertainties"),
        ).to_dict()
    except ParameterError as exc:
        return str(exc)


def landscape(session: Session, bundle: crud.SwingBundle) -> dict[str, Any] | str | None:
    """The speed landscape through the bundle's fit and near-optimal swing
    (:meth:`sim.landscape.Landscape.to_dict`): read from the near-optimal result when stored
    there, else computed (4 096 swings, about a second) and stored.  None without both; a
    string saying why when the model has none."""
    if not bundle.fit or not bundle.optimize or bundle.optimize_job_id is None:
        return None
    stored = bundle.optimize.get(LANDSCAPE_KEY)
    if stored is not None:
        return stored if isinstance(stored, dict) else str(stored)
    from sim.landscape import speed_landscape

    try:
        bound = (bundle.optimize.get("shoulder_constraint") or {}).get("bound")  # θ_s*, rad
        found: dict[str, Any] | str = speed_landscape(
            bundle.fit["model"],
            bundle.fit["parameters"],
            bundle.optimize["parameters"],
            shoulder_bound=bound if isinstance(bound, (int, float)) else None,
        ).to_dict()
    except ParameterError as exc:
        found = str(exc)
    crud.store_with_result(session, bundle.optimize_job_id, LANDSCAPE_KEY, found)
    bundle.optimize[LANDSCAPE_KEY] = found
    return found
