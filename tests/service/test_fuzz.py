"""Property-based fuzzing of the whole API from its OpenAPI schema: the API answers as its
schema says, with every schemathesis check (no 500, every status and body documented, schema-
valid requests accepted, invalid ones refused, auth enforced, Allow headers right).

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
from schemathesis.core.failures import Failure
from schemathesis.specs.openapi.checks import positive_data_acceptance

from tests.conftest import service_env
from tests.service.conftest import Api, swing_csv

_api = Api(service_env(Path(tempfile.mkdtemp(prefix="downswing-fuzz-")) / "data"))
_token = _api.coach("fuzz")
_golfer = _api.golfer(_token)
_swing = _api.upload_csv(_token, _golfer["id"], swing_csv())
_api.job(_token, _swing["id"], kind="fit", time_budget=1)

schema = schemathesis.openapi.from_asgi("/api/v1/openapi.json", _api.client.app)


@schema.auth(refresh_interval=None, retry_on=[])
class Tokens:
    """The admin token for creating coaches, the coach's for everything else.  Given as an
    auth provider, so that the cases that test a missing or wrong token keep theirs."""

    def get(self, case, _ctx):
        return _api.env["DOWNSWING_ADMIN_TOKEN"] if case.path == "/api/v1/coaches" else _token

    def set(self, case, token, _ctx):
        case.headers = {**(case.headers or {}), "Authorization": f"Bearer {token}"}

# JSON Schema can say that a recording is a file or an object of number lists, not that its
# time increases or that its club is 0.5-1.6 m long.  A schema-valid upload may therefore get a
# 422, but only one that blames the recording itself: every other part must be accepted.
UPLOADS = {"upload_swing": ("body", "file"), "upload_swing_json": ("body", "recording")}
ACCEPTED = {401, 403, 404, 409, 429}


class RecordingRejected(Failure):
    """A schema-valid upload refused for something other than its recording."""


def valid_uploads_fail_only_on_the_recording(ctx, response, case) -> None:
    if case.meta is None or not case.meta.generation.mode.is_positive:
        return
    code = response.status_code
    if 200 <= code < 400 or code in ACCEPTED:
        return
    recording = list(UPLOADS[case.operation.definition.raw["operationId"]])
    errors = response.json().get("detail", []) if code == 422 else []
    if not errors or any(e["loc"][:2] != recording for e in errors):
        raise RecordingRejected(
            operation=case.operation.label,
            title="Schema-valid upload rejected for more than its recording",
            message=f"{code}: {response.text[:500]}",
        )


@schema.parametrize()
@settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
def test_the_api_answers_as_its_schema_says(case):
    upload = case.operation.definition.raw["operationId"] in UPLOADS
    response = case.call_and_validate(
        excluded_checks=[positive_data_acceptance] if upload else None,
        additional_checks=[valid_uploads_fail_only_on_the_recording] if upload else None,
    )
    if response.status_code != 204:
        assert response.headers["content-type"][0].startswith("application/json")
        response.json()  # always JSON, errors included
