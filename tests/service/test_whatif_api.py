"""The what-if routes on both databases: the fit re-simulated with the coach's timing equals
``sim.simulate`` of that timing, another coach's swing is missing, a swing without a fit is a
conflict, and a timing the model refuses is a 422 naming it with the model's own message.  A
hypothesis fuzz of the body answers 2xx or 4xx only and never stores anything."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.utils.api import swing_csv
from tests.utils.browser import GMH_NEAR_OPTIMAL
from tests.utils.results import gmh_results, store_result


@pytest.fixture
def fitted(backend_api):
    """(api, token, swing id) of a swing whose latest fit is G. M. Hunt's fitted vector."""
    token = backend_api.coach("whatif")
    golfer = backend_api.golfer(token)
    swing = backend_api.upload_csv(token, golfer["id"], swing_csv())
    fit, opt = gmh_results(GMH_NEAR_OPTIMAL)
    store_result(backend_api.settings, swing["id"], "fit", fit)
    store_result(backend_api.settings, swing["id"], "optimize", opt)
    return backend_api, token, swing["id"]


def test_what_if_is_sims_swing_of_that_timing(fitted):
    from sim.presets import preset
    from sim.simulate import simulate

    api, token, swing_id = fitted
    model, params = preset("gmh")
    change = {"t_w": 0.09, "tau_a1": 2000.0}
    r = api.request("POST", f"/swings/{swing_id}/what-if", token, json=change)
    assert r.status_code == 200, r.text
    body = r.json()
    expected = simulate(model, {**params, **change})
    # Same model, same parameters, same integrator: equal to rounding in the JSON text.
    assert body["impact_speed"] == pytest.approx(expected.impact_speed, abs=1e-9)
    assert body["changes"] == change
    assert body["timing"]["t_w"] == 0.09 and body["timing"]["tau_s2"] == params["tau_s2"]
    assert body["reached_ball"] and body["fitted_speed"] == pytest.approx(
        simulate(model, params).impact_speed, abs=1e-9
    )
    h = body["history"]
    assert len(h["t"]) == len(h["head_speed"]) == len(h["tau_w"]) == len(h["head_y"]) > 20
    # An empty body is the fit itself.
    same = api.request("POST", f"/swings/{swing_id}/what-if", token, json={}).json()
    assert same["impact_speed"] == pytest.approx(same["fitted_speed"], abs=1e-9)


def test_sliders_hold_the_fitted_and_near_optimal_timing(fitted):
    api, token, swing_id = fitted
    r = api.request("GET", f"/swings/{swing_id}/what-if", token)
    assert r.status_code == 200, r.text
    sliders = {s["name"]: s for s in r.json()["sliders"]}
    assert set(sliders) == {"tau_a1", "t_w", "tau_s2", "t_s", "tau_a2", "t_a"}
    for name, value in GMH_NEAR_OPTIMAL.items():
        s = sliders[name]
        assert s["near_optimal"] == value
        assert s["lower"] <= min(s["fitted"], value) and max(s["fitted"], value) <= s["upper"]


@pytest.mark.parametrize(
    ("body", "field", "says"),
    [
        ({"t_w": 5.0}, "t_w", "outside"),
        ({"tau_a1": -3.0}, "tau_a1", "outside"),
        ({"tau_a0": 10.0}, "tau_a0", "not a parameter"),  # an arm-club model's, not this one's
        ({"tau_smx": 120.0}, "tau_smx", "Extra inputs"),  # a strength: the golfer's, held
        ({"t_w": "0.1"}, "t_w", "number"),
        ({"t_w": True}, "t_w", "number"),
    ],
)
def test_refused_timing_is_422_naming_the_field(fitted, body, field, says):
    api, token, swing_id = fitted
    before = api.rows()
    r = api.request("POST", f"/swings/{swing_id}/what-if", token, json=body)
    assert r.status_code == 422, r.text
    (error,) = r.json()["detail"]
    assert error["loc"] == ["body", field] and says in error["msg"], error
    assert api.rows() == before


def test_another_coachs_swing_is_missing_and_no_fit_is_a_conflict(fitted):
    api, token, swing_id = fitted
    other = api.coach("other")
    for method in ("GET", "POST"):
        r = api.request(method, f"/swings/{swing_id}/what-if", other, json={})
        assert r.status_code == 404, r.text
        assert api.request(method, f"/swings/{swing_id}/what-if", json={}).status_code == 401
    golfer = api.golfer(token)
    bare = api.upload_csv(token, golfer["id"], swing_csv())
    for method in ("GET", "POST"):
        r = api.request(method, f"/swings/{bare['id']}/what-if", token, json={"t_w": 0.1})
        assert r.status_code == 409 and "no succeeded fit" in r.json()["detail"], r.text


VALUES = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False),
    st.floats(-0.1, 0.4),
    st.floats(10.0, 1e5),
    st.integers(-(10**20), 10**20),
    st.booleans(),
    st.none(),
    st.text(max_size=5),
    st.lists(st.floats(allow_nan=False, allow_infinity=False), max_size=2),
)
NAMES = st.one_of(
    st.sampled_from(["tau_a0", "tau_a1", "tau_a2", "t_a", "tau_s2", "t_s", "t_w", "tau_smx"]),
    st.text(max_size=6),
)


@settings(
    max_examples=60,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(body=st.one_of(st.dictionaries(NAMES, VALUES, max_size=4), VALUES))
def test_fuzzed_what_if_answers_2xx_or_4xx_and_stores_nothing(fitted, body):
    api, token, swing_id = fitted
    before = api.rows()
    r = api.request("POST", f"/swings/{swing_id}/what-if", token, json=body)
    assert r.status_code == 200 or 400 <= r.status_code < 500, (r.status_code, r.text[:500])
    if r.status_code == 200:
        assert r.json()["reached_ball"] in (True, False)
    else:
        assert r.json()["detail"]
    assert api.rows() == before
