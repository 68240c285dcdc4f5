"""Readiness: the API answers, the database answers a query, the broker accepts a connection."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import JSONResponse
from sqlalchemy import text

from app.api.deps import CeleryDep, SettingsDep
from app.api.routing import StrictRoute
from app.db import get_engine
from app.schemas import Health

router = APIRouter(tags=["health"], route_class=StrictRoute)


@router.get(
    "/health",
    operation_id="read_health",
    response_model=Health,
    responses={503: {"model": Health, "description": "the database or the broker is down"}},
    summary="Readiness of the API, its database and its broker",
)
def health(settings: SettingsDep, celery: CeleryDep) -> JSONResponse:
    checks = {}
    try:
        with get_engine(settings).connect() as conn:
            conn.execute(text("SELECT 1"))
        checks["database"] = "ok"
    except Exception as exc:  # noqa: BLE001 - any failure means "not ready", reported as text
        checks["database"] = f"error: {type(exc).__name__}"
    try:
        with celery.connection_for_write() as conn:
            conn.ensure_connection(max_retries=1, timeout=3)
        checks["broker"] = "ok"
    except Exception as exc:  # noqa: BLE001
        checks["broker"] = f"error: {type(exc).__name__}"
    ok = all(v == "ok" for v in checks.values())
    body = Health(status="ok" if ok else "unavailable", **checks)
    return JSONResponse(body.model_dump(), status_code=200 if ok else 503)
