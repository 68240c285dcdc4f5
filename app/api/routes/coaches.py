"""Coaches: created by the admin; each gets a bearer token for every other route."""

from __future__ import annotations

from fastapi import APIRouter, Depends, status

from app import crud
from app.api.deps import CoachDep, SessionDep, require_admin
from app.api.errors import answers
from app.api.routing import StrictRoute
from app.schemas import CoachCreate, CoachCreated, CoachPublic

router = APIRouter(prefix="/coaches", tags=["coaches"], route_class=StrictRoute)


@router.post(
    "",
    operation_id="create_coach",
    status_code=status.HTTP_201_CREATED,
    response_model=CoachCreated,
    responses=answers(401, 403, 413, 415, 422, 503),
    dependencies=[Depends(require_admin)],
    summary="Create a coach (admin token); the answer carries his API token once",
)
def create(body: CoachCreate, session: SessionDep) -> CoachCreated:
    coach, token = crud.create_coach(session, body.name)
    return CoachCreated.model_validate(
        {**CoachPublic.model_validate(coach).model_dump(), "token": token}
    )


@router.get(
    "/me",
    operation_id="read_current_coach",
    response_model=CoachPublic,
    responses=answers(401, 503),
    summary="The coach the token belongs to",
)
def me(coach: CoachDep) -> CoachPublic:
    return CoachPublic.model_validate(coach)
