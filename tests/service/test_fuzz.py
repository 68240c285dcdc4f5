"""Property-based fuzzing of the whole API from its OpenAPI schema: no input gives a 500.

Schemathesis generates requests (valid and invalid bodies, parameters, multipart files) for
every operation.  The app runs on the laptop defaults with one coach who owns golfer, swing
and job 1, so generated small ids also reach the code behind the ownership checks.  Bounded
to a few dozen examples per operation to keep the suite fast.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import schemathesis
from hypothesis import HealthCheck, settings

from tests.conftest import service_env
from tests.service.conftest import Api, swing_csv

_api = Api(service_env(Path(tempfile.mkdtemp(prefix="downswing-fuzz-")) / "data"))
_token = _api.coach("fuzz")
_golfer = _api.golfer(_token)
_swing = _api.upload_csv(_token, _golfer["id"], swing_csv())
_api.job(_token, _swing["id"], kind="fit", time_budget=1)

schema = schemathesis.openapi.from_asgi("/api/v1/openapi.json", _api.client.app)


@schema.parametrize()
@settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
def test_no_input_gives_a_server_error(case):
    token = _api.env["DOWNSWING_ADMIN_TOKEN"] if case.path == "/api/v1/coaches" else _token
    response = case.call(headers={"Authorization": f"Bearer {token}"})
    assert response.status_code < 500, (
        case.method,
        case.path,
        response.status_code,
        response.text[:500],
    )
    if response.status_code != 204:
        assert response.headers["content-type"][0].startswith("application/json")
        response.json()  # always JSON, errors included
