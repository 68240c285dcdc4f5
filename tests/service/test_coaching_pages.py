"""The dashboard's coaching routes on both databases: the page script's what-if JSON, the
swing report (HTML, PDF) and a session's report.  Another coach's swing or golfer is missing,
bad input is a 4xx naming it, nothing is stored on a 4xx, and the speed landscape is computed
on the swing page's first view and read back after."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sqlmodel import Session, select

from app.db import get_engine
from app.models import Result
from tests.service.test_whatif_api import NAMES, VALUES
from tests.utils.api import swing_csv
from tests.utils.browser import GMH_NEAR_OPTIMAL
from tests.utils.results import gmh_results, store_result


def login(api, token: str) -> dict[str, str]:
    """Log the test client in to the dashboard; the Origin header its own pages send."""
    origin = {"Origin": "http://testserver"}
    r = api.client.post("/dashboard/login", data={"token": token}, headers=origin)
    assert r.status_code in (200, 303), r.text
    return origin


@pytest.fixture
def swing(backend_api):
    """(api, token, golfer, swing, origin): a logged-in coach's swing with G. M. Hunt's fit and
    near-optimal results stored."""
    api = backend_api
    token = api.coach("pages")
    golfer = api.golfer(token)
    s = api.upload_csv(token, golfer["id"], swing_csv(), date="2024-05-20")
    fit, opt = gmh_results(GMH_NEAR_OPTIMAL)
    store_result(api.settings, s["id"], "fit", fit)
    store_result(api.settings, s["id"], "optimize", opt)
    return api, token, golfer, s, login(api, token)


def test_what_if_json_answers_sims_speed_and_refuses_by_field(swing):
    from sim.presets import preset
    from sim.simulate import simulate

    api, _, _, s, origin = swing
    url = f"/dashboard/swings/{s['id']}/what-if.json"
    r = api.client.post(url, json={"t_w": 0.1}, headers=origin)
    assert r.status_code == 200, r.text
    model, params = preset("gmh")
    assert r.json()["what_if"]["impact_speed"] == pytest.approx(
        simulate(model, {**params, "t_w": 0.1}).impact_speed, abs=1e-9
    )
    assert 'id="whatif-speed-chart"' in r.json()["charts"]["speed"]
    before = api.rows()
    bad = api.client.post(url, json={"t_w": 9.0}, headers=origin)
    assert bad.status_code == 422
    assert bad.json()["detail"][0]["loc"] == ["body", "t_w"]
    assert "outside" in bad.json()["detail"][0]["msg"]
    assert api.client.post(url, content=b"t_w=1", headers=origin).status_code == 415
    assert (
        api.client.post(
            url, content=b"{", headers={**origin, "content-type": "application/json"}
        ).status_code
        == 422
    )
    assert api.rows() == before


def test_another_coach_sees_none_of_it(swing):
    api, _, golfer, s, _ = swing
    origin = login(api, api.coach("other"))
    for path in (
        f"/dashboard/swings/{s['id']}/report",
        f"/dashboard/swings/{s['id']}/report.pdf",
        f"/dashboard/golfers/{golfer['id']}/report?date=2024-05-20",
    ):
        assert api.client.get(path).status_code == 404, path
    r = api.client.post(f"/dashboard/swings/{s['id']}/what-if.json", json={}, headers=origin)
    assert r.status_code == 404
    api.client.cookies.clear()
    r = api.client.post(f"/dashboard/swings/{s['id']}/what-if.json", json={}, headers=origin)
    assert r.status_code == 401


def test_reports_of_a_swing_and_of_a_session(swing):
    api, token, golfer, s, _ = swing
    html = api.client.get(f"/dashboard/swings/{s['id']}/report")
    assert html.status_code == 200 and "What to work on" in html.text
    pdf = api.client.get(f"/dashboard/swings/{s['id']}/report.pdf")
    assert pdf.status_code == 200 and pdf.content.startswith(b"%PDF")
    assert pdf.headers["content-type"] == "application/pdf"
    page = api.client.get(f"/dashboard/golfers/{golfer['id']}").text
    assert f'href="/dashboard/golfers/{golfer["id"]}/report?date=2024-05-20"' in page
    day = api.client.get(f"/dashboard/golfers/{golfer['id']}/report?date=2024-05-20")
    assert day.status_code == 200 and day.text.count('<main class="sheet"') == 1
    # A second swing that day: one sheet each, in upload order.
    api.upload_csv(token, golfer["id"], swing_csv(seed=1), date="2024-05-20", label="second")
    day = api.client.get(f"/dashboard/golfers/{golfer['id']}/report?date=2024-05-20")
    assert day.text.count('<main class="sheet"') == 2
    assert day.text.index("swing 1") < day.text.index("swing 2")
    assert (
        api.client.get(f"/dashboard/golfers/{golfer['id']}/report?date=2024-05-21").status_code
        == 404
    )
    bad = api.client.get(f"/dashboard/golfers/{golfer['id']}/report?date=20-05-2024")
    assert bad.status_code == 422 and "date" in bad.text
    assert api.client.get(f"/dashboard/golfers/{golfer['id']}/report").status_code == 422


def test_landscape_is_computed_once_and_stored_with_the_near_optimal_result(swing):
    api, _, _, s, _ = swing

    def stored() -> dict | None:
        with Session(get_engine(api.settings)) as db:
            (opt,) = db.exec(
                select(Result).where(Result.swing_id == s["id"], Result.kind == "optimize")
            ).all()
            return opt.summary.get("landscape")

    assert stored() is None
    page = api.client.get(f"/dashboard/swings/{s['id']}")
    assert page.status_code == 200 and 'id="speed-landscape"' in page.text
    first = stored()
    assert first is not None and first["marks"]["near_optimal"]["x"] == GMH_NEAR_OPTIMAL["t_w"]
    assert api.client.get(f"/dashboard/swings/{s['id']}").text.count('id="speed-landscape"') == 1
    assert stored() == first


@settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(body=st.one_of(st.dictionaries(NAMES, VALUES, max_size=4), VALUES))
def test_fuzzed_what_if_json_answers_2xx_or_4xx_and_stores_nothing(swing, body):
    api, _, _, s, origin = swing
    before = api.rows()
    r = api.client.post(f"/dashboard/swings/{s['id']}/what-if.json", json=body, headers=origin)
    assert r.status_code == 200 or 400 <= r.status_code < 500, (r.status_code, r.text[:500])
    assert api.rows() == before
