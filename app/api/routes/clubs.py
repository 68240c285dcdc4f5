"""The coach's club library (sim.clubs descriptors) and sim's preset clubs."""

from __future__ import annotations

from fastapi import APIRouter, Response, status

from app import crud
from app.api.deps import CoachDep, Id, SessionDep
from app.api.errors import answers, invalid, owned
from app.api.routing import StrictRoute
from app.models import LibraryClub
from app.schemas import ClubCreate, ClubPublic, ClubUpdate

router = APIRouter(tags=["clubs"], route_class=StrictRoute)


# Not under /clubs: there, "presets" would also match /clubs/{club_id}, and its other methods
# would answer 422 (not an id) instead of 405.
@router.get(
    "/club-presets",
    operation_id="list_club_presets",
    response_model=list[ClubPublic],
    responses=answers(401, 422, 503),
    summary="sim's preset clubs: the paper's driver and typical men's clubs",
)
def presets(coach: CoachDep) -> list[ClubPublic]:
    return crud.club_presets()


def _public(row: LibraryClub) -> ClubPublic:
    return crud.club_public(row.name, row.descriptor, row)


@router.post(
    "/clubs",
    operation_id="create_club",
    status_code=status.HTTP_201_CREATED,
    response_model=ClubPublic,
    responses=answers(401, 413, 415, 422, 503),
    summary="Add a club to the library (C_s or frequency_hz; checked as a whole)",
)
def create(body: ClubCreate, coach: CoachDep, session: SessionDep) -> ClubPublic:
    try:
        return _public(crud.create_club(session, coach, body.model_dump()))
    except crud.InvalidField as exc:
        raise invalid(("body", *exc.loc), exc.problem) from exc


@router.get(
    "/clubs",
    operation_id="list_clubs",
    response_model=list[ClubPublic],
    responses=answers(401, 422, 503),
    summary="The coach's club library, by name",
)
def list_(coach: CoachDep, session: SessionDep) -> list[ClubPublic]:
    return [_public(c) for c in crud.list_clubs(session, coach)]


@router.get(
    "/clubs/{club_id}",
    operation_id="read_club",
    response_model=ClubPublic,
    responses=answers(401, 404, 422, 503),
    summary="A club of the library",
)
def read(club_id: Id, coach: CoachDep, session: SessionDep) -> ClubPublic:
    return _public(owned(session, LibraryClub, club_id, coach))


@router.patch(
    "/clubs/{club_id}",
    operation_id="update_club",
    response_model=ClubPublic,
    responses=answers(401, 404, 413, 415, 422, 503),
    summary="Change a club; swings already uploaded keep the descriptor they were given",
)
def update(club_id: Id, body: ClubUpdate, coach: CoachDep, session: SessionDep) -> ClubPublic:
    row = owned(session, LibraryClub, club_id, coach)
    changes = body.model_dump(exclude_unset=True, exclude_none=True)
    try:
        return _public(crud.update_club(session, row, changes))
    except crud.InvalidField as exc:
        session.rollback()
        raise invalid(("body", *exc.loc), exc.problem) from exc


@router.delete(
    "/clubs/{club_id}",
    operation_id="delete_club",
    status_code=status.HTTP_204_NO_CONTENT,
    responses=answers(401, 404, 422, 503),
    summary="Delete a club from the library (its swings keep their descriptor)",
)
def delete(club_id: Id, coach: CoachDep, session: SessionDep) -> Response:
    crud.delete(session, owned(session, LibraryClub, club_id, coach))
    return Response(status_code=status.HTTP_204_NO_CONTENT)
