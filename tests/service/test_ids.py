"""Ids are never handed out twice, on either database: a deleted row's id stays dead.

On SQLite without AUTOINCREMENT the next insert after deleting the newest row took that row's
id again, so a link or id kept from a deleted swing named the next coach's swing.
"""

from __future__ import annotations

import sqlalchemy as sa
from sqlmodel import Session

from app.db import get_engine
from app.models import Result
from tests.utils.api import Api, swing_csv


def _result(api: Api, token: str, golfer: dict, swing: dict, job: dict) -> int:
    """A result row for ``job`` (as a worker would store it); returns its id."""
    with Session(get_engine(api.settings)) as s:
        result = Result(
            job_id=job["id"],
            swing_id=swing["id"],
            golfer_id=golfer["id"],
            coach_id=api.request("GET", "/coaches/me", token).json()["id"],
            kind="fit",
            arrays=b"",
        )
        s.add(result)
        s.commit()
        return result.id


def test_deleted_golfer_swing_and_job_ids_are_not_reused(backend_api: Api):
    api = backend_api
    token = api.coach("first")
    golfer = api.golfer(token)
    swing = api.upload_csv(token, golfer["id"], swing_csv())
    job = api.job(token, swing["id"], kind="fit", time_budget=1.0)
    result_id = _result(api, token, golfer, swing, job)

    # Newest rows deleted: the swing (its job and result go with it), then the golfer.
    assert api.request("DELETE", f"/swings/{swing['id']}", token).status_code == 204
    assert api.request("DELETE", f"/golfers/{golfer['id']}", token).status_code == 204

    other = api.coach("second")
    golfer2 = api.golfer(other)
    swing2 = api.upload_csv(other, golfer2["id"], swing_csv())
    job2 = api.job(other, swing2["id"], kind="fit", time_budget=1.0)
    assert _result(api, other, golfer2, swing2, job2) > result_id
    assert golfer2["id"] > golfer["id"]
    assert swing2["id"] > swing["id"]
    assert job2["id"] > job["id"]
    # The old ids name nothing, for the new coach as for the old one.
    for tok in (token, other):
        assert api.request("GET", f"/swings/{swing['id']}", tok).status_code == 404
        assert api.request("GET", f"/jobs/{job['id']}", tok).status_code == 404


def test_every_sqlite_table_is_autoincrement(api: Api):
    engine = get_engine(api.settings)
    with engine.connect() as conn:
        ddl = dict(conn.execute(sa.text("SELECT name, sql FROM sqlite_master")).all())
    for table in ("coach", "golfer", "swing", "job", "result", "marker_mapping", "capture"):
        assert "AUTOINCREMENT" in ddl[table].upper(), ddl[table]
