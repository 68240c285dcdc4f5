"""Marker mappings: the built-in conventions, and a coach's own for his lab's labels
(docs/capture.md).  A capture upload names one in its ``mapping`` field."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, status

from app import crud
from app.api.deps import CoachDep, Id, SessionDep
from app.api.errors import answers, invalid, owned
from app.api.routing import StrictRoute
from app.models import MarkerMapping
from app.schemas import MappingCreate, MappingPublic, MappingUpdate

router = APIRouter(prefix="/mappings", tags=["mappings"], route_class=StrictRoute)


def _validated(fields: dict[str, Any]) -> dict[str, Any]:
    """A MarkerMap's JSON from a body's fields, or a 422 naming the field."""
    from sim.capture import CaptureError, MarkerMap

    try:
        return MarkerMap.from_json({k: v for k, v in fields.items() if v is not None}).to_json()
    except CaptureError as exc:
        field = (exc.field or "mapping").removeprefix("mapping.").split(".")[0]
        raise invalid(("body", field), str(exc)) from None


def _public(row: MarkerMapping) -> MappingPublic:
    return MappingPublic(
        id=row.id,
        name=row.name,
        built_in=False,
        mapping=row.labels,
        created_at=row.created_at,
        updated_at=row.updated_at,
    )


@router.post(
    "",
    operation_id="create_mapping",
    status_code=status.HTTP_201_CREATED,
    response_model=MappingPublic,
    responses=answers(401, 409, 413, 415, 422, 503),
    summary="Save a marker mapping for a lab's labels",
)
def create(body: MappingCreate, coach: CoachDep, session: SessionDep) -> MappingPublic:
    return _public(crud.create_mapping(session, coach, _validated(body.model_dump())))


@router.get(
    "",
    operation_id="list_mappings",
    response_model=list[MappingPublic],
    responses=answers(401, 422, 503),
    summary="The built-in marker mappings, then the coach's own by name",
)
def list_(coach: CoachDep, session: SessionDep) -> list[MappingPublic]:
    from sim.capture import BUILT_IN

    built_in = [
        MappingPublic(id=None, name=name, built_in=True, mapping=m.to_json())
        for name, m in BUILT_IN.items()
    ]
    return built_in + [_public(row) for row in crud.list_mappings(session, coach)]


@router.get(
    "/{mapping_id}",
    operation_id="read_mapping",
    response_model=MappingPublic,
    responses=answers(401, 404, 422, 503),
    summary="One of the coach's marker mappings",
)
def read(mapping_id: Id, coach: CoachDep, session: SessionDep) -> MappingPublic:
    return _public(owned(session, MarkerMapping, mapping_id, coach))


@router.patch(
    "/{mapping_id}",
    operation_id="update_mapping",
    response_model=MappingPublic,
    responses=answers(401, 404, 409, 413, 415, 422, 503),
    summary="Change a marker mapping's name or labels (null removes a slot; name and club stay)",
)
def update(
    mapping_id: Id, body: MappingUpdate, coach: CoachDep, session: SessionDep
) -> MappingPublic:
    row = owned(session, MarkerMapping, mapping_id, coach)
    changes = body.model_dump(exclude_unset=True)
    # Every mapping has a name and a club: null leaves them as they are.
    changes = {k: v for k, v in changes.items() if v is not None or k not in ("name", "club")}
    merged = {**row.labels, **changes}
    return _public(crud.update_mapping(session, coach, row, _validated(merged)))


@router.delete(
    "/{mapping_id}",
    operation_id="delete_mapping",
    status_code=status.HTTP_204_NO_CONTENT,
    responses=answers(401, 404, 422, 503),
    summary="Delete a marker mapping (swings imported with it keep what they were)",
)
def delete(mapping_id: Id, coach: CoachDep, session: SessionDep) -> None:
    crud.delete(session, owned(session, MarkerMapping, mapping_id, coach))
