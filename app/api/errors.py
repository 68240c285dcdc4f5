"""Helpers that turn bad input into 4xx JSON errors naming the field or row."""

from __future__ import annotations

from typing import Any, TypeVar

from fastapi import HTTPException, status
from fastapi.exceptions import RequestValidationError
from pydantic import ValidationError
from sqlmodel import Session, SQLModel

from app.models import Coach

T = TypeVar("T", bound=SQLModel)


def not_found(what: str, id_: int) -> HTTPException:
    return HTTPException(status.HTTP_404_NOT_FOUND, f"{what} {id_} not found")


def owned(session: Session, table: type[T], id_: int, coach: Coach) -> T:
    """The row if it exists and belongs to ``coach``; someone else's answers 404 like a missing one."""
    row = session.get(table, id_)
    if row is None or getattr(row, "coach_id", None) != coach.id:
        raise not_found(table.__name__.lower(), id_)
    return row


def invalid(
    loc: tuple[str | int, ...], msg: str, type_: str = "value_error", **extra: Any
) -> RequestValidationError:
    """A 422 in FastAPI's own shape: ``{"detail": [{"loc", "msg", "type", ...}]}``."""
    return RequestValidationError([{"loc": loc, "msg": msg, "type": type_, **extra}])


def from_pydantic(
    exc: ValidationError, prefix: tuple[str, ...] = ("body",)
) -> RequestValidationError:
    return RequestValidationError(
        [
            {"loc": prefix + tuple(e["loc"]), "msg": e["msg"], "type": e["type"]}
            for e in exc.errors()
        ]
    )
