"""Capture files through the service: C3D and TRC uploads told apart by content,
imported whole and segmented, fitted by a real worker, their segmentation shown, overridden and
reset, coaches' marker mappings; every bad file a one-line 422 that stored nothing, on both
databases.  The captures are G. M. Hunt's fitted swing, recorded as a lab does
(:mod:`sim.capture.synthetic`, written by the ``c3d`` library and sim's TRC writer), so every
number has a known truth."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from tests.utils import worst
from tests.utils.api import Api
from tests.utils.recordings import differing_tracks

NOISE_MM = 3.0
#: name -> (synthetic_capture options, format)
CAPTURES = {
    # 240 Hz, Z up, plug-in gait, 2 % of the frames with a marker dropped.
    "c3d-240-z": ({"rate": 240.0, "up": "z", "drop_fraction": 0.02, "seed": 1}, "c3d"),
    # 500 Hz, Y up, with 30 more markers: over 256 kB, so read in a reader process.
    "c3d-500-y": ({"rate": 500.0, "up": "y", "seed": 2, "fillers": 30}, "c3d"),
    "trc-left": ({"rate": 240.0, "left_handed": True, "seed": 3}, "trc"),
    # 2400 Hz, 1 % dropped: 5 300 frames, more than the capture chart's 2 000 points.
    "c3d-2400-z": ({"rate": 2400.0, "drop_fraction": 0.01, "seed": 5}, "c3d"),
}


@lru_cache
def capture(name: str) -> tuple[bytes, object]:
    """(file bytes, truth) of a synthetic capture."""
    from sim.capture.synthetic import synthetic_capture
    from sim.capture.trc import write_trc
    from sim.presets import preset

    options, fmt = CAPTURES[name]
    model, params = preset("gmh")
    markers, truth = synthetic_capture(model, params, noise_mm=NOISE_MM, **options)
    data = markers.to_c3d() if fmt == "c3d" else write_trc(markers, "swing.trc").encode()
    return data, truth


@lru_cache
def renamed_capture() -> bytes:
    """The 240 Hz capture with a lab's own labels, which no built-in mapping knows."""
    from sim.capture.markers import MarkerData
    from sim.capture.synthetic import synthetic_capture
    from sim.presets import preset

    model, params = preset("gmh")
    markers, _ = synthetic_capture(model, params, noise_mm=NOISE_MM, rate=240.0, seed=4)
    labels = tuple(f"Guy:{label}_x" for label in markers.labels)
    return MarkerData(labels, markers.rate, markers.points).to_c3d()


def upload(api: Api, token: str, golfer_id: int, data: bytes, name: str = "swing.csv", **form):
    return api.request(
        "POST", f"/golfers/{golfer_id}/swings", token, files={"file": (name, data)}, data=form
    )


def refused(api: Api, token: str, golfer_id: int, data: bytes, **form) -> str:
    """Upload a file that must be refused: one 422 whose message is one line, nothing stored."""
    before = api.rows()
    r = upload(api, token, golfer_id, data, **form)
    assert r.status_code == 422, (r.status_code, r.text[:500])
    assert api.rows() == before
    (problem,) = r.json()["detail"]
    assert "\n" not in problem["msg"] and problem["msg"], problem
    return problem["msg"]


@pytest.fixture
def coach(backend_api):
    token = backend_api.coach()
    return backend_api, token, backend_api.golfer(token)["id"]


# -- uploads by content -------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(CAPTURES))
def test_captures_are_told_apart_by_content_imported_and_segmented(coach, name):
    api, token, golfer_id = coach
    data, truth = capture(name)
    options, fmt = CAPTURES[name]
    before = api.rows()
    # A misleading file name: the content decides.
    r = upload(api, token, golfer_id, data, name="swing.csv", label=name)
    assert r.status_code == 201, r.text[:500]
    swing = r.json()
    assert swing["source"] == fmt and swing["label"] == name
    assert api.rows() == {
        **before,
        "Swing": before["Swing"] + 1,
        "SwingCapture": before["SwingCapture"] + 1,
        "AuditEvent": before["AuditEvent"] + 1,  # the upload's line
    }
    cap = api.request("GET", f"/swings/{swing['id']}/capture", token).json()
    rate = options["rate"]
    assert (cap["format"], cap["rate"]) == (fmt, rate)
    assert cap["up_axis"] == "+" + options.get("up", "z")
    assert cap["handedness"] == ("left" if options.get("left_handed") else "right")
    assert cap["mapping"] == "plug-in-gait" and not cap["overridden"]
    seg = cap["segmentation"]
    # docs/capture.md: the top within 5 ms of the truth on such captures (10 ms allowed here),
    # impact, with a ball marker, within 0.1 ms (1 ms allowed).
    assert abs(seg["t_top"] - truth.t_top) < 0.010, (seg, truth.t_top)
    assert abs(seg["t_impact"] - truth.t_impact) < 0.001, (seg, truth.t_impact)
    assert seg["top_reason"] and seg["impact_reason"].startswith("the club face crosses")
    assert seg["window"] == pytest.approx([seg["t_top"] - 0.05, seg["t_impact"] + 0.05])
    # Every dropped marker is one the import uses: each such frame has a point not seen.
    dropped = {int(f) for frames in truth.dropped.values() for f in frames}
    assert cap["dropped_frames"] == len(dropped)
    # The swing is the downswing: the frames from the top to the last before impact.
    t = np.arange(cap["n_frames"]) / rate
    n = int(((t >= seg["t_top"] - 1e-9) & (t < seg["t_impact"])).sum())
    assert swing["n_samples"] == n
    detail = api.request("GET", f"/swings/{swing['id']}", token).json()
    # Times from the top: the first frame is the first at or after it.
    assert 0.0 <= detail["recording"]["t"][0] < 1.0 / rate and len(detail["recording"]["t"]) == n
    missing = sum(v is None for v in detail["recording"]["club_y"])
    assert missing == sum(
        1
        for f in truth.dropped.get("ClubHead", [])
        if seg["t_top"] - 1e-9 <= f / rate and f / rate < seg["t_impact"]
    )


def test_a_fit_of_an_uploaded_capture_finds_the_noise_and_the_speed(backend_env, start_worker):
    from sim.presets import preset
    from sim.simulate import simulate

    api = Api(backend_env)
    try:
        start_worker(backend_env)
        token = api.coach()
        golfer_id = api.golfer(token)["id"]
        data, capture_truth = capture("c3d-240-z")
        # A launch monitor's speed, stated 5 ms before impact: the truth's head speed then.
        at = capture_truth.t_impact - 0.005
        stated = _head_speed_at(at - capture_truth.t_top)
        swing = upload(
            api, token, golfer_id, data, stated_speed=f"{stated:.3f}", stated_s=f"{at:.6f}"
        ).json()
        seg = api.request("GET", f"/swings/{swing['id']}/capture", token).json()["segmentation"]
        job = api.job(token, swing["id"], kind="fit", time_budget=60, restarts=1)
        done = api.wait(token, job["id"], timeout=300)
        assert done["status"] == "succeeded", done
        fit = api.request("GET", f"/jobs/{job['id']}/result", token).json()["data"]
    finally:
        api.close()
    model, params = preset("gmh")
    truth = simulate(model, params).impact_speed
    # The residual is the noise (3 mm per coordinate) within 20 %; the speed within 1 %:
    # the fitted top (t_top free within 30 ms) makes both so (docs/capture.md).
    assert abs(fit["rms_residual_mm"] / NOISE_MM - 1.0) < 0.20, fit["rms_residual_mm"]
    assert abs(fit["impact_speed"] / truth - 1.0) < 0.01, (fit["impact_speed"], truth)
    # The job's restarts ran a second round of the global search; the noise the points show
    # (sim.noise) is the capture's within 25 % (about 3× its spread at 240 Hz), and the fit,
    # at its optimum, carries no warning.
    assert sum(s["stage"].startswith("global search") for s in fit["stages"]) == 2
    assert abs(fit["noise_mm"] / NOISE_MM - 1.0) < 0.25, fit["noise_mm"]
    assert fit["warning"] is None and fit["rms_ratio"] < 1.3
    # The fitted top (on the swing's clock, from the segmented top) lands on the truth: the
    # segmentation's few ms (6.9 ms early on this capture) are the fit's to find; to 3 ms, 0.7
    # of a frame, the wrist and face alone pinning it (a capture's shoulders set the hub), the
    # hub's fitted lift trading with the clock on this capture whose markers sit at the joints
    # (measured 2.5 ms; 1.6 ms with no lift to fit: docs/model.md, "The recorded hub's offset").
    assert abs(seg["t_top"] + fit["t_top"] - capture_truth.t_top) < 0.003
    # The stated speed beside the fit's head speed at that instant: within 2 %, the fit's
    # speed (1 %) and its top (2 ms at the head's 200-300 m/s² near impact, 0.5-0.6 m/s).
    measured = fit["measured"]
    assert measured["stated_speed"] == round(stated, 3)
    assert measured["stated_time"] == pytest.approx(at - seg["t_top"], abs=1e-6)
    assert abs(measured["stated_difference_percent"]) < 2.0, measured


def _head_speed_at(t: float) -> float:
    """G. M. Hunt's head speed t s after his top (the capture's truth)."""
    from sim.presets import preset
    from sim.simulate import simulate_batch

    model, params = preset("gmh")
    swing = simulate_batch(model, params, 1, t_samples=np.array([t]))
    return float(swing.history(0)["head_speed"][0])


# -- bad files ----------------------------------------------------------------------------------
def _unseen(label: str, when) -> bytes:
    """The 240 Hz capture with ``label`` unseen in the frames ``when(t, truth)`` selects."""
    from sim.capture.markers import MarkerData
    from sim.capture.synthetic import synthetic_capture
    from sim.presets import preset

    model, params = preset("gmh")
    markers, truth = synthetic_capture(model, params, noise_mm=NOISE_MM, rate=240.0)
    points = np.array(markers.points)
    points[when(markers.t, truth), markers.labels.index(label)] = np.nan
    return MarkerData(markers.labels, markers.rate, points).to_c3d()


def test_bad_capture_files_are_one_line_422s_that_store_nothing(coach):
    api, token, golfer_id = coach
    c3d, _ = capture("c3d-240-z")
    trc = capture("trc-left")[0].decode()
    msg = refused(api, token, golfer_id, c3d[: len(c3d) // 2])
    assert "truncated C3D" in msg
    msg = refused(api, token, golfer_id, c3d[:2] + bytes(10) + c3d[12:])
    assert "corrupt C3D" in msg
    lines = trc.splitlines()
    lines[2] = lines[2].replace("240", "abc", 1)
    msg = refused(api, token, golfer_id, "\n".join(lines).encode())
    assert msg.startswith("field DataRate:")
    msg = refused(api, token, golfer_id, c3d, mapping="motive")
    assert "motive lacks LShoulderTop" in msg and "the file has LWRA, LWRB" in msg
    msg = refused(api, token, golfer_id, renamed_capture())
    assert "no built-in mapping fits" in msg and "Guy:LWRA_x" in msg
    # 50 ms without the club head over the release.
    over_release = _unseen(
        "ClubHead", lambda t, w: (t > w.t_impact - 0.07) & (t < w.t_impact - 0.02)
    )
    msg = refused(api, token, golfer_id, over_release)
    assert msg.startswith("marker ClubHead, frames ") and "spans the release" in msg
    # The lead wrist's radial marker lost in every third frame of the downswing.
    every_third = _unseen(
        "LWRA", lambda t, w: (t >= w.t_top) & (t < w.t_impact) & (np.arange(len(t)) % 3 == 0)
    )
    msg = refused(api, token, golfer_id, every_third)
    assert msg.startswith("marker LWRA/LWRB, frames ") and "more than the 20%" in msg
    # No usable club head at all.
    msg = refused(api, token, golfer_id, _unseen("ClubHead", lambda t, w: t >= 0))
    assert "the club is not seen in any frame" in msg
    # The form's own fields.
    assert "no mapping 'lab'" in refused(api, token, golfer_id, c3d, mapping="lab")
    assert refused(api, token, golfer_id, c3d, up_axis="w")
    assert refused(api, token, golfer_id, c3d, left_handed="maybe")
    # A handedness the swing contradicts.
    assert "left" in refused(api, token, golfer_id, c3d, left_handed="true")
    # A stated speed the form cannot take, each named by its field.
    for form, field in (
        ({"stated_speed": "fast"}, "stated_speed"),
        ({"stated_speed": "nan"}, "stated_speed"),
        ({"stated_speed": "0"}, "stated_speed"),
        ({"stated_speed": "50", "stated_s": "-1"}, "stated_s"),
        ({"stated_s": "2.0"}, "stated_s"),
        ({"stated_speed": "50", "stated_s": "0.01"}, "stated_s"),  # before the top
    ):
        before = api.rows()
        r = upload(api, token, golfer_id, c3d, **form)
        assert r.status_code == 422, (form, r.text[:300])
        assert r.json()["detail"][0]["loc"] == ["body", field], (form, r.text[:300])
        assert api.rows() == before
    # Capture options on a CSV.
    from tests.utils.api import swing_csv

    msg = refused(api, token, golfer_id, swing_csv().encode(), mapping="plug-in-gait")
    assert "C3D and TRC" in msg


def test_the_form_overrides_are_applied(coach):
    api, token, golfer_id = coach
    c3d, truth = capture("c3d-240-z")
    swing = upload(
        api,
        token,
        golfer_id,
        c3d,
        left_handed="false",
        up_axis="z",
        units="mm",
        stated_speed="51.2",
    )
    assert swing.status_code == 201, swing.text[:300]
    cap = api.request("GET", f"/swings/{swing.json()['id']}/capture", token).json()
    assert (cap["handedness"], cap["up_axis"], cap["units"]) == ("right", "+z", "mm")
    assert (cap["stated_speed"], cap["stated_s"]) == (51.2, None)
    assert abs(cap["segmentation"]["t_impact"] - truth.t_impact) < 0.001


def test_a_capture_joins_a_session_with_every_form_field_at_once(coach):
    """The capture fields and the session fields together (12 parts): the form's part cap
    follows the fields it knows, and the swing keeps both its capture and its session."""
    api, token, golfer_id = coach
    c3d, _ = capture("c3d-240-z")
    sid = api.request("POST", f"/golfers/{golfer_id}/sessions", token, json={}).json()["id"]
    form = {
        "date": "2024-05-01",
        "club": "paper-driver",
        "label": "0.5 kg at the grip",
        "mapping": "plug-in-gait",
        "left_handed": "false",
        "units": "mm",
        "up_axis": "z",
        "session_id": str(sid),
        "kind": "full",
        "additions": '[{"body": "grip", "mass_kg": 0.5, "at_m": 0.0}]',
    }
    swing = upload(api, token, golfer_id, c3d, **form)
    assert swing.status_code == 201, swing.text[:300]
    body = swing.json()
    assert (body["session_id"], body["kind"], body["source"]) == (sid, "full", "c3d")
    assert body["additions"][0]["mass_kg"] == 0.5
    cap = api.request("GET", f"/swings/{body['id']}/capture", token)
    assert cap.status_code == 200 and cap.json()["up_axis"] == "+z"
    session = api.request("GET", f"/sessions/{sid}", token).json()
    assert [s["id"] for s in session["swings"]] == [body["id"]]


# -- the segmentation -----------------------------------------------------------------------------
def test_a_segmentation_override_retrims_the_swing_and_resets(coach):
    api, token, golfer_id = coach
    c3d, _ = capture("c3d-240-z")
    swing = upload(api, token, golfer_id, c3d).json()
    path = f"/swings/{swing['id']}/segmentation"
    auto = api.request("GET", f"/swings/{swing['id']}/capture", token).json()["segmentation"]
    top, impact = auto["t_top"] + 0.02, auto["t_impact"] - 0.01
    r = api.request("PUT", path, token, json={"top_s": top, "impact_s": impact})
    assert r.status_code == 200, r.text[:300]
    cap = r.json()
    seg = cap["segmentation"]
    assert cap["overridden"] and seg["given"] and cap["automatic"] == auto
    assert (seg["t_top"], seg["t_impact"]) == (top, impact)
    assert seg["top_reason"] == seg["impact_reason"] == "given"
    t = np.arange(cap["n_frames"]) / cap["rate"]
    n = int(((t >= top - 1e-9) & (t < impact)).sum())
    stored = api.request("GET", f"/swings/{swing['id']}", token).json()
    assert stored["n_samples"] == len(stored["recording"]["t"]) == n < swing["n_samples"]
    # Times the capture cannot take: 422 naming the field, nothing changed.
    for body, field in (
        ({"top_s": impact, "impact_s": top}, "impact_s"),
        ({"top_s": top, "impact_s": 999.0}, "impact_s"),
        ({"top_s": "0.5", "impact_s": impact}, "top_s"),
    ):
        r = api.request("PUT", path, token, json=body)
        assert r.status_code == 422 and r.json()["detail"][0]["loc"][:2] == ["body", field], r.text
        again = api.request("GET", f"/swings/{swing['id']}", token).json()
        assert again["n_samples"] == n
    r = api.request("DELETE", path, token)
    assert r.status_code == 200 and r.json()["segmentation"] == auto and not r.json()["overridden"]
    assert (
        api.request("GET", f"/swings/{swing['id']}", token).json()["n_samples"]
        == swing["n_samples"]
    )


def test_a_csv_swing_has_no_capture(coach):
    from tests.utils.api import swing_csv

    api, token, golfer_id = coach
    swing = api.upload_csv(token, golfer_id, swing_csv())
    r = api.request("GET", f"/swings/{swing['id']}/capture", token)
    assert r.status_code == 404 and "uploaded as CSV" in r.json()["detail"]
    r = api.request(
        "PUT", f"/swings/{swing['id']}/segmentation", token, json={"top_s": 0, "impact_s": 0.1}
    )
    assert r.status_code == 404


# -- marker mappings ------------------------------------------------------------------------------
LAB = {
    "name": "lab",
    "left_wrist": ["Guy:LWRA_x", "LWRB_x"],
    "right_wrist": ["RWRA_x", "RWRB_x"],
    "left_shoulder": "LSHO_x",
    "right_shoulder": "RSHO_x",
    "club": ["ClubHead_x"],
    "ball": "Ball_x",
}


def test_a_coachs_mapping_reads_his_labs_files(coach):
    api, token, golfer_id = coach
    listed = api.request("GET", "/mappings", token).json()
    assert [m["name"] for m in listed if m["built_in"]] == [
        "plug-in-gait",
        "motive",
        "opensim",
        "gears",
        "hands-club",
    ]
    r = api.request("POST", "/mappings", token, json=LAB)
    assert r.status_code == 201, r.text
    mapping = r.json()
    assert mapping["mapping"]["club"] == ["ClubHead_x"] and not mapping["built_in"]
    for chosen in (str(mapping["id"]), "lab"):
        r = upload(api, token, golfer_id, renamed_capture(), mapping=chosen)
        assert r.status_code == 201, r.text[:500]
        cap = api.request("GET", f"/swings/{r.json()['id']}/capture", token).json()
        assert cap["mapping"] == "lab" and cap["labels_used"]["wrist"] == [
            "Guy:LWRA_x",
            "Guy:LWRB_x",
        ]
    path = f"/mappings/{mapping['id']}"
    r = api.request("PATCH", path, token, json={"name": "lab 2", "ball": None})
    assert (
        r.status_code == 200 and r.json()["mapping"]["ball"] is None and r.json()["name"] == "lab 2"
    )
    assert api.request("GET", path, token).json()["name"] == "lab 2"
    # Names are the coach's own and not a built-in's; labels are labels.
    before = api.rows()
    for body, code in (
        ({**LAB, "name": "lab 2"}, 409),
        ({**LAB, "name": "motive"}, 409),
        ({**LAB, "club": ["a", "b", "c"]}, 422),
        ({**LAB, "club": ["__"]}, 422),
        ({**LAB, "face_offset_m": 2.0}, 422),
        ({**LAB, "extra": 1}, 422),
    ):
        r = api.request("POST", "/mappings", token, json=body)
        assert r.status_code == code, (body, r.text)
    assert api.request("PATCH", path, token, json={"club": None}).json()["mapping"]["club"] == [
        "ClubHead_x"
    ]
    assert api.request("PATCH", path, token, json={"club": ["_"]}).status_code == 422
    assert api.rows() == before
    assert api.request("DELETE", path, token).status_code == 204
    assert api.request("GET", path, token).status_code == 404
    assert "no mapping" in refused(api, token, golfer_id, renamed_capture(), mapping="lab 2")


def test_another_coachs_captures_and_mappings_are_404(coach):
    api, token, golfer_id = coach
    swing = upload(api, token, golfer_id, capture("c3d-240-z")[0]).json()
    mapping = api.request("POST", "/mappings", token, json=LAB).json()
    other = api.coach("other")
    before = api.rows()
    seg = {"top_s": 1.0, "impact_s": 1.2}
    for method, path, body in (
        ("GET", f"/swings/{swing['id']}/capture", None),
        ("PUT", f"/swings/{swing['id']}/segmentation", seg),
        ("DELETE", f"/swings/{swing['id']}/segmentation", None),
        ("GET", f"/mappings/{mapping['id']}", None),
        ("PATCH", f"/mappings/{mapping['id']}", {"name": "mine"}),
        ("DELETE", f"/mappings/{mapping['id']}", None),
    ):
        r = api.request(method, path, other, json=body)
        assert r.status_code == 404, (method, path, r.text)
    assert api.rows() == before
    assert [m for m in api.request("GET", "/mappings", other).json() if not m["built_in"]] == []
    # Deleting the swing takes its capture with it.
    assert api.request("DELETE", f"/swings/{swing['id']}", token).status_code == 204
    assert api.rows()["SwingCapture"] == before["SwingCapture"] - 1
    # His uploads cannot name the first coach's mapping either.
    golfer2 = api.golfer(other)["id"]
    assert "no mapping" in refused(
        api, other, golfer2, renamed_capture(), mapping=str(mapping["id"])
    )


# -- hypothesis: damaged capture files through the upload route -----------------------------------
#: What a damaged or hostile header claims, and cells beyond a float.
CLAIMS = ["1e999", "-1e999", "nan", "inf", "0", "100000", "1000", "99999", "1e5", "2.5"]


def _claiming(draw, data: bytes, trc: bool) -> bytes:
    """A TRC whose NumFrames, NumMarkers or one cell says one of CLAIMS, or a C3D whose
    string parameter claims strings it does not hold (:func:`tests.utils.worst.c3d_claiming`)."""
    if trc:
        lines = data.decode().split("\n")
        row = draw(st.sampled_from([2, 2, 7, len(lines) // 2]))
        cells = lines[row].split("\t")
        column = draw(st.sampled_from([2, 3]) if row == 2 else st.integers(0, len(cells) - 1))
        cells[column] = draw(st.sampled_from(CLAIMS))
        lines[row] = "\t".join(cells)
        return "\n".join(lines).encode()
    dims = draw(st.lists(st.integers(0, 255), min_size=1, max_size=4))
    parameter = draw(st.sampled_from(["POINT:LABELS", "POINT:DESCRIPTIONS"]))
    return worst.c3d_claiming(data, parameter, (0, *dims))


@st.composite
def damaged_captures(draw) -> bytes:
    """A real capture damaged as files are: cut short, bytes flipped, a stretch overwritten;
    or hostile: a header's claim."""
    name = draw(st.sampled_from(["c3d-240-z", "trc-left"]))
    data = bytearray(capture(name)[0])
    how = draw(st.sampled_from(["truncate", "flip", "overwrite", "flip-header", "claim"]))
    if how == "claim":
        return _claiming(draw, bytes(data), name.startswith("trc"))
    if how == "truncate":
        data = data[: draw(st.integers(0, len(data) - 1))]
    elif how in ("flip", "flip-header"):
        end = 1024 if how == "flip-header" else len(data)
        for _ in range(draw(st.integers(1, 8))):
            i = draw(st.integers(0, min(end, len(data)) - 1))
            data[i] ^= draw(st.integers(1, 255))
    else:
        start = draw(st.integers(0, len(data) - 1))
        data[start : start + draw(st.integers(1, 64))] = draw(st.binary(min_size=1, max_size=64))
    return bytes(data)


@settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(data=damaged_captures())
def test_damaged_captures_are_stored_whole_or_refused(target, data):
    api, token, golfer_id = target
    before = api.rows()
    r = upload(api, token, golfer_id, data)
    assert r.status_code == 201 or 400 <= r.status_code < 500, (r.status_code, r.text[:500])
    event(str(r.status_code))
    after = api.rows()
    if r.status_code != 201:
        assert r.json()["detail"] and after == before, r.text[:500]
        return
    source = r.json()["source"]
    added = {"Swing": 1, "SwingCapture": 1 if source in ("c3d", "trc") else 0, "AuditEvent": 1}
    assert after == {k: v + added.get(k, 0) for k, v in before.items()}
    if source in ("c3d", "trc"):
        cap = api.request("GET", f"/swings/{r.json()['id']}/capture", token)
        assert cap.status_code == 200 and cap.json()["n_frames"] > 0


# -- storage ----------------------------------------------------------------------------------------
def test_a_large_capture_is_encoded_where_it_is_read_and_rebuilds_exactly(coach):
    """A capture over 256 kB is read in a reader process, and comes back from it encoded as
    its row stores it (its points an npz, the rest JSON): the API's thread writes those bytes
    as they are, and the row rebuilds the capture exactly."""
    import asyncio
    from concurrent.futures import ThreadPoolExecutor

    import httpx
    from sqlmodel import Session

    from app import crud
    from app.api.bodies import THREAD_BYTES
    from app.api.uploads import parse_upload, store_upload
    from app.db import get_engine
    from app.models import Coach
    from sim.capture import import_capture

    api, token, golfer_id = coach
    data, _ = capture("c3d-500-y")
    body = httpx.Request("POST", "http://api", files={"file": ("swing.c3d", data)})
    raw = body.read()
    assert len(raw) > THREAD_BYTES
    # On a thread of its own: once the browser tests have run, Playwright's sync API keeps an
    # event loop running on this one, and asyncio.run refuses to start a second there.
    with ThreadPoolExecutor(1) as pool:
        parsing = parse_upload(raw, body.headers["content-type"], mappings={})
        read = pool.submit(asyncio.run, parsing).result()
    assert read.source == "c3d" and read.capture is not None
    assert isinstance(read.capture["points"], bytes) and isinstance(read.capture["summary"], dict)
    with Session(get_engine(api.settings), expire_on_commit=False) as session:
        me = crud.coach_by_token(session, token)
        assert isinstance(me, Coach)
        swing = store_upload(session, me, golfer_id, read)
        row = crud.capture_of(session, swing)
        assert row is not None and row.points == read.capture["points"]
        back = crud.stored_capture(row)
    cap = import_capture(data)
    for name, points in cap.lab.items():
        assert np.array_equal(back.lab[name], points, equal_nan=True), name
    assert differing_tracks(back.recording, cap.recording) == []
    assert back.summary() == row.summary == cap.summary()


@pytest.mark.parametrize("action", ["set", "reset"])
def test_a_segmentation_of_a_swing_deleted_meanwhile_writes_nothing(coach, action):
    """The capture is re-segmented outside the read transaction (on SQLite that transaction
    holds the write lock): a swing deleted meanwhile is a LookupError, and nothing is written."""
    from sqlmodel import Session

    from app import crud
    from app.db import get_engine
    from app.models import Swing

    api, token, golfer_id = coach
    made = upload(api, token, golfer_id, capture("c3d-240-z")[0]).json()
    auto = api.request("GET", f"/swings/{made['id']}/capture", token).json()["segmentation"]
    if action == "reset":  # something to reset
        moved = {"top_s": auto["t_top"] + 0.01, "impact_s": auto["t_impact"]}
        r = api.request("PUT", f"/swings/{made['id']}/segmentation", token, json=moved)
        assert r.status_code == 200, r.text
    engine = get_engine(api.settings)
    with Session(engine, expire_on_commit=False) as session:
        swing = session.get(Swing, made["id"])
        assert swing is not None
        row = crud.capture_of(session, swing)
        assert row is not None
        session.commit()
        with Session(engine) as other:
            other_swing = other.get(Swing, made["id"])
            assert other_swing is not None
            crud.delete(other, other_swing)
        before = api.rows()
        if action == "set":
            top, impact = auto["t_top"] + 0.01, auto["t_impact"]
            change = lambda: crud.set_segmentation(session, swing, row, top, impact)  # noqa: E731
        else:
            change = lambda: crud.reset_segmentation(session, swing, row)  # noqa: E731
        with pytest.raises(LookupError, match=f"swing {made['id']} was deleted"):
            change()
    assert api.rows() == before
    assert api.request("GET", f"/swings/{made['id']}/capture", token).status_code == 404


# -- the 3-D viewer -------------------------------------------------------------------------------
def test_the_viewer_loader_shows_the_whole_capture(coach):
    from app.security import hash_token
    from app.viewer.grants import Grant, token_credential
    from app.viewer.load import scene_loader

    api, token, golfer_id = coach
    data, _ = capture("c3d-240-z")
    swing = upload(api, token, golfer_id, data).json()
    cap = api.request("GET", f"/swings/{swing['id']}/capture", token).json()
    me = api.request("GET", "/coaches/me", token).json()
    grant = Grant(me["id"], swing["id"], 2.0**40, token_credential(hash_token(token)))
    scene = scene_loader(api.settings)(grant)
    # Not fitted yet: the capture alone, every frame, on the swing's clock (0 at the top).
    (motion,) = scene.motions
    assert motion.label == "captured" and len(motion.t) == cap["n_frames"]
    assert motion.t[0] == pytest.approx(-cap["segmentation"]["t_top"]) == scene.t_start
    assert np.isfinite(motion.points).all() and not motion.torques  # gaps bridged for display
    # The head's speed (finite differences of 3 mm noise at 240 Hz) peaks near impact.
    peak = motion.t[int(np.argmax(motion.head_speed))]
    impact = cap["segmentation"]["t_impact"] - cap["segmentation"]["t_top"]
    assert abs(peak - impact) < 0.02


# -- the dashboard --------------------------------------------------------------------------------
def test_the_dashboard_form_is_the_coachs_own(coach):
    from tests.service.test_inputs import OWN, login

    api, token, golfer_id = coach
    swing = upload(api, token, golfer_id, capture("c3d-240-z")[0]).json()
    path = f"/dashboard/swings/{swing['id']}/segmentation"
    form = {"top_s": "1.2", "impact_s": "1.4"}
    login(api, api.coach("other"))
    before = api.rows()
    r = api.client.post(path, data=form, headers=OWN, follow_redirects=False)
    assert r.status_code == 404 and 'id="problem"' in r.text
    assert api.request("GET", f"/swings/{swing['id']}/capture", token).json()["overridden"] is False
    login(api, token)
    for bad in ("١.٢", "1e0", "-1", ""):
        r = api.client.post(path, data={**form, "top_s": bad}, headers=OWN, follow_redirects=False)
        assert r.status_code == 422 and "not a time in seconds" in r.text, bad
    r = api.client.post(path, data=form, headers=OWN, follow_redirects=False)
    assert r.status_code == 303
    cap = api.request("GET", f"/swings/{swing['id']}/capture", token).json()
    assert cap["overridden"] and cap["segmentation"]["t_top"] == 1.2
    # No row but the audit log's line of the second sign-in.
    assert api.rows() == {**before, "AuditEvent": before["AuditEvent"] + 1}


def test_the_swing_page_draws_a_long_capture_as_its_envelope(coach):
    """A capture of more frames than the chart has steps is drawn as its envelope: at most
    two points per step, the peak speed among them, and a marker for every step with a frame
    not seen (the page is drawn on the API's threads: no step of it grows with the capture)."""
    import json
    import re

    from sqlmodel import Session

    from app import crud
    from app.dashboard.captures import STEPS, head_speed
    from app.db import get_engine
    from app.models import Swing
    from tests.service.test_inputs import login

    api, token, golfer_id = coach
    swing = upload(api, token, golfer_id, capture("c3d-2400-z")[0]).json()
    with Session(get_engine(api.settings)) as session:
        row = crud.capture_of(session, session.get(Swing, swing["id"]))
        assert row is not None
        t, speed, seen = head_speed(row)
    assert len(t) > 2 * STEPS + 2 and not seen.all()
    login(api, token)
    page = api.client.get(f"/dashboard/swings/{swing['id']}")
    assert page.status_code == 200

    def points(name: str) -> list[list[float]]:
        found = re.search(f'data-series="{re.escape(name)}" data-points="([^"]*)"', page.text)
        assert found, name
        return json.loads(found.group(1).replace("&#34;", '"'))

    line = points("club-head speed")
    assert len(line) <= 2 * STEPS + 2
    # Five significant digits, as every chart's hover data.
    assert max(v for _, v in line) == pytest.approx(speed.max(), rel=1e-4)
    assert line[0][0] == 0.0 and line[-1][0] == pytest.approx(t[-1], rel=1e-4)
    width = -(-len(t) // STEPS)
    unseen_steps = np.unique(np.flatnonzero(~seen) // width)
    assert len(points("frame with a marker not seen")) == len(unseen_steps)
