"""Golfers of the current coach: CRUD, his results, and his history across sessions."""

from __future__ import annotations

from fastapi import APIRouter, Response, status

from app import crud
from app.api.deps import CoachDep, Id, Limit, Offset, ResultKind, SessionDep, WithArrays
from app.api.errors import answers, owned
from app.api.present import result_public
from app.api.routing import StrictRoute
from app.models import Golfer
from app.schemas import GolferCreate, GolferHistory, GolferPublic, GolferUpdate, ResultPublic

router = APIRouter(prefix="/golfers", tags=["golfers"], route_class=StrictRoute)


@router.post(
    "",
    operation_id="create_golfer",
    status_code=status.HTTP_201_CREATED,
    response_model=GolferPublic,
    responses=answers(401, 413, 415, 422, 503),
    summary="Add a golfer; his body starts from the standard man scaled to him",
)
def create(body: GolferCreate, coach: CoachDep, session: SessionDep) -> Golfer:
    return crud.create_golfer(session, coach, body.model_dump())


@router.get(
    "",
    operation_id="list_golfers",
    response_model=list[GolferPublic],
    responses=answers(401, 422, 503),
    summary="The coach's golfers",
)
def list_(
    coach: CoachDep, session: SessionDep, offset: Offset = 0, limit: Limit = 100
) -> list[Golfer]:
    return crud.list_golfers(session, coach, offset, limit)


@router.get(
    "/{golfer_id}",
    operation_id="read_golfer",
    response_model=GolferPublic,
    responses=answers(401, 404, 422, 503),
    summary="A golfer",
)
def read(golfer_id: Id, coach: CoachDep, session: SessionDep) -> Golfer:
    return owned(session, Golfer, golfer_id, coach)


@router.patch(
    "/{golfer_id}",
    operation_id="update_golfer",
    response_model=GolferPublic,
    responses=answers(401, 404, 413, 415, 422, 503),
    summary="Update; a new height or mass rescales his body parameters",
)
def update(golfer_id: Id, body: GolferUpdate, coach: CoachDep, session: SessionDep) -> Golfer:
    golfer = owned(session, Golfer, golfer_id, coach)
    return crud.update_golfer(
        session, golfer, body.model_dump(exclude_unset=True, exclude_none=True)
    )


@router.delete(
    "/{golfer_id}",
    operation_id="delete_golfer",
    status_code=status.HTTP_204_NO_CONTENT,
    responses=answers(401, 404, 422, 503),
    summary="Delete him with his swings, jobs and results",
)
def delete(golfer_id: Id, coach: CoachDep, session: SessionDep) -> Response:
    crud.delete(session, owned(session, Golfer, golfer_id, coach))
    return Response(status_code=status.HTTP_204_NO_CONTENT)


@router.get(
    "/{golfer_id}/results",
    operation_id="list_golfer_results",
    response_model=list[ResultPublic],
    responses=answers(401, 404, 422, 503),
    summary="All results of his swings, newest first",
)
def results(
    golfer_id: Id,
    coach: CoachDep,
    session: SessionDep,
    kind: ResultKind = None,
    include_arrays: WithArrays = False,
) -> list[ResultPublic]:
    golfer = owned(session, Golfer, golfer_id, coach)
    return [
        result_public(r, include_arrays)
        for r in crud.list_results(session, golfer=golfer, kind=kind)
    ]


@router.get(
    "/{golfer_id}/history",
    operation_id="read_golfer_history",
    response_model=GolferHistory,
    responses=answers(401, 404, 422, 503),
    summary="How his fitted strengths and speed change across sessions",
)
def history(golfer_id: Id, coach: CoachDep, session: SessionDep) -> GolferHistory:
    golfer = owned(session, Golfer, golfer_id, coach)
    return GolferHistory(golfer_id=golfer_id, sessions=crud.history(session, golfer))
