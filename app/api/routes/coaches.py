"""Coaches: created by the admin; each gets a bearer token for every other route."""

from __future__ import annotations

from fastapi import APIRouter, Depends, status

from app.api.deps import CoachDep, SessionDep, require_admin
from app.schemas import CoachCreate, CoachCreated, CoachPublic
from app.security import create_coach

router = APIRouter(prefix="/coaches", tags=["coaches"])


@router.post(
    "",
    status_code=status.HTTP_201_CREATED,
    response_model=CoachCreated,
    dependencies=[Depends(require_admin)],
    summary="Create a coach (admin token); the answer carries his API token once",
)
def create(body: CoachCreate, session: SessionDep) -> CoachCreated:
    coach, token = create_coach(session, body.name)
    return CoachCreated(id=coach.id, name=coach.name, created_at=coach.created_at, token=token)


@router.get("/me", response_model=CoachPublic, summary="The coach the token belongs to")
def me(coach: CoachDep) -> CoachPublic:
    return CoachPublic.model_validate(coach)
