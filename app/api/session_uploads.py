"""An upload's session fields (docs/session.md): its session, kind, known additions and club.

Kept apart from :mod:`app.api.uploads`, which calls these four functions: the form's text
values made JSON values, the markers a kind of swing must have recorded, and the columns the
fields give the swing (checked against the stored state and sim: a 422 naming the field, with
nothing written).
"""

from __future__ import annotations

from typing import Any

from fastapi.exceptions import RequestValidationError
from pydantic import TypeAdapter
from sqlmodel import Session

from app import crud
from app.api.bodies import parse_json
from app.api.errors import invalid
from app.models import Coach, Golfer
from app.schemas import SwingKind, SwingMeta

SESSION_FIELDS = ("session_id", "kind", "additions", "club_id")
_ID = {"type": "integer", "minimum": 1, "maximum": 2**31 - 1}
SESSION_FORM: dict[str, Any] = {
    "session_id": _ID | {"description": "a recording session of this golfer"},
    "kind": TypeAdapter(SwingKind).json_schema(),
    "additions": {
        "type": "string",
        "contentMediaType": "application/json",
        "description": 'JSON list of known additions, each {"body": "shoulders" | "grip" | '
        '"club_head", "mass_kg", "at_m", "inertia_kgm2"?} (SI)',
    },
    "club_id": _ID | {"description": "a club of the coach's library"},
}


def session_form_values(form: dict[str, Any]) -> dict[str, Any]:
    """A multipart form's text values as the JSON body carries them: the ids as integers (when
    written in digits; anything else is left for the schema to refuse), the additions parsed
    from their JSON text."""
    out = dict(form)
    for name in ("session_id", "club_id"):
        value = out.get(name)
        if isinstance(value, str) and value.isascii() and value.isdigit() and len(value) < 12:
            out[name] = int(value)
    if isinstance(out.get("additions"), str):
        try:
            out["additions"] = parse_json(out["additions"].encode("utf-8", "surrogatepass"))
        except RequestValidationError as exc:
            raise invalid(("body", "additions"), exc.errors()[0]["msg"], "json_invalid") from exc
    return out


def markers_of(meta: SwingMeta) -> tuple[str, ...]:
    """The markers a swing of this kind must have recorded (sim.session.KIND_MARKERS)."""
    from sim.session import KIND_MARKERS

    return KIND_MARKERS[meta.kind]


def session_columns(
    session: Session, coach: Coach, golfer: Golfer, meta: SwingMeta
) -> dict[str, Any]:
    """The swing's session columns (:func:`app.crud.swing_session_fields`), or a 422."""
    try:
        return crud.swing_session_fields(
            session,
            coach,
            golfer,
            meta.session_id,
            meta.kind,
            [a.model_dump() for a in meta.additions],
            meta.club,
            meta.club_id,
        )
    except crud.InvalidField as exc:
        raise invalid(("body", *exc.loc), exc.problem) from exc
