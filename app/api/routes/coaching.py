"""The coach's what-if: a swing's fit re-simulated with changed timing, answered at once.

One ``sim`` call per request (a few milliseconds), no job: the routes are plain ``def`` so
FastAPI runs them in its thread pool, off the event loop.
"""

from __future__ import annotations

from fastapi import APIRouter
from pydantic import BaseModel

from app import crud
from app.api.deps import CoachDep, Id, SessionDep
from app.api.errors import answers, invalid, owned
from app.api.routing import StrictRoute
from app.coaching import NoFit, Refused, SliderPublic, WhatIfBody, WhatIfPublic, sliders, what_if
from app.models import Swing

router = APIRouter(tags=["coaching"], route_class=StrictRoute)


class WhatIfSliders(BaseModel):
    swing_id: int
    fit_job_id: int
    model: str
    fitted_speed: float | None
    near_optimal_speed: float | None
    sliders: list[SliderPublic]


@router.get(
    "/swings/{swing_id}/what-if",
    operation_id="what_if_sliders",
    response_model=WhatIfSliders,
    responses=answers(401, 404, 409, 422, 503),
    summary="The timing a what-if may change: ranges, fitted and near-optimal values",
)
def read_sliders(swing_id: Id, coach: CoachDep, session: SessionDep) -> WhatIfSliders:
    swing = owned(session, Swing, swing_id, coach)
    fit = crud.latest_result(session, swing_id, "fit")
    if fit is None:
        raise NoFit(f"swing {swing_id} has no succeeded fit yet: queue a fit job first")
    opt = crud.latest_result(session, crud.row_id(swing), "optimize")
    return WhatIfSliders(
        swing_id=swing_id,
        fit_job_id=fit.job_id,
        model=fit.summary["model"],
        fitted_speed=fit.impact_speed,
        near_optimal_speed=opt.impact_speed if opt else None,
        sliders=sliders(
            fit.summary["model"],
            fit.summary["parameters"],
            opt.summary["parameters"] if opt else None,
        ),
    )


@router.post(
    "/swings/{swing_id}/what-if",
    operation_id="what_if",
    response_model=WhatIfPublic,
    responses=answers(401, 404, 409, 413, 415, 422, 503),
    summary="Re-simulate the swing's latest fit with changed timing, strengths held",
)
def post_what_if(
    swing_id: Id, body: WhatIfBody, coach: CoachDep, session: SessionDep
) -> WhatIfPublic:
    swing = owned(session, Swing, swing_id, coach)
    try:
        return what_if(session, swing, body.changes())
    except Refused as exc:
        raise invalid(("body", exc.field), str(exc)) from exc
