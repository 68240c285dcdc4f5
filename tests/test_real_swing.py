"""Real swings in the planar model (docs/model.md, "Real swings in the planar model"): what the
captures in tests/data measured at impact, and how the fits compare with it; realistic
synthetic captures, whose truth is known.

What is checked, with the tolerances and their reasons:
- the speed a capture measured at impact is its face's central differences, carried to the
  impact instant: within 300 m/s² × the time from the last frame whose differences see no
  later frame to impact of the central difference there (a head gains at most ~300 m/s²
  before impact; 1-2 frames);
- a capture's recording carries its hub's track (GEARS: the shoulders'), its ball line, its
  impact and that speed; the import's own tests check the rest;
- a fit of each real capture: the paper's model leaves more than 10 mm (it does not describe a
  real swing), so the fit frees a real swing's freedoms, and they take at least 55, 35 and 55 % off the
  RMS (measured: 78, 55 and 80 % for the GEARS iron, the GEARS driver and the hands-and-club
  swing); the fitted impact is the capture's to within 2 ms (a frame is 2.8-4.2 ms) and the
  speed within 10 % of the measured one: guards at what the fits measured (docs/model.md's
  table), not the goal;
- the goal, an RMS of at most 10 mm and the fitted speed within 3 % of the measured, is met
  (measured 5.0, 7.8 and 5.0 mm; -0.5, -1.4 and +0.8 %, the best of fit_capture's four tries;
  the speed of the last frames is data
  of a capture's fit, sim.measured.SPEED_WEIGHT), and the hands-and-club swing's fitted impact
  is within 5 ms of its impact sample (measured 4.7 ms: the segmented impact, where the face
  crosses its address line, is 4.8 ms after it); the sheet's stated 51.2 m/s, given with the
  capture at its impact sample, is within 3 % of the fit's head speed at that instant
  (measured +2.3 %; +4.0 % against the fit's speed at its own impact, 4.7 ms later);
- realistic synthetic captures (sim.capture.synthetic.REALISTIC: 12 cm of hub travel, hands'
  plane 7° steeper and 5 cm off, 15 mm skin markers, elbow bent 20° at the top, the trail
  shoulder occluded, 3 mm noise, 240 Hz; benchmarks/realistic_captures.py measures them) of
  G. M. Hunt and G. Wolstenholme, the recorded hub's lift fitted (sim.capture.HUB_LIFT): the
  impact speed within 1 % of the truth and the strengths within 5 % (the paper golfers'
  identification tolerances; measured τ_smx -1.6 and -1.8 %, τ_amx +3.6 and +4.1 %, the speed
  +0.29 and -0.28 %), the shoulders' and arms' also within a 12 % guard, and the lift within
  5-40 mm (measured 21-27 mm; the markers sit 12 mm above the joints in the plane);
- B. J. Hunt's realistic capture with the standard man's body held (the fit's default) ends
  -14 % and +282 % off, and the held-body note says the body is wrong (Δχ² 47.5); given his own
  body his speed comes back within 1 % and τ_wmx within 5 % (measured -0.2 and +0.8 %), τ_smx
  within 10 % (+0.4 %), and τ_amx, -6.6 % (at a lower cost than the truth's start ends at),
  not within the goal's 5 % (strict xfail);
- a deeper search (``restarts``) ends no worse than the plain one: B. J. Hunt's realistic
  capture with the standard man held, 1866 with one more round against the plain fit's 2409
  (10 174 against 4454 before each round's winner was converged: docs/model.md);
- the held-body note on realistic captures of golfers whose body is the standard man's is a
  false alarm (G. M. Hunt Δχ² 23.9 against the limit 13.3; strict xfail): the capture's
  distortions, not the body, are what the score test sees;
- without the hub's path (the fit taking the hub as fixed, and so no lift to fit) G.
  Wolstenholme's arm comes out outside 5 % (measured +35 %).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from sim.body_check import CAPTURE_CAVEAT, CHI2_LIMIT, MESSAGE
from sim.capture import fit_capture, import_capture
from sim.capture.synthetic import REALISTIC, synthetic_capture
from sim.fit_quality import RMS_MM
from sim.measured import REAL_SWING, late_speeds
from sim.presets import VECTOR_NAMES, preset
from sim.simulate import simulate

DATA = Path(__file__).parent / "data"
CAPTURES = {
    "gears iron": DATA / "gears_tour_average_iron.c3d",
    "gears driver": DATA / "gears_tour_average_driver.c3d",
    "neal": DATA / "neal_TW_wiffle.trc",
}


#: What a real swing's freedoms leave of the paper's model's RMS, at most (measured: 0.22 of
#: 23.2 mm, 0.45 of 17.2 mm, 0.20 of 25.2 mm).
GAIN = {"gears iron": 0.45, "gears driver": 0.65, "neal": 0.45}


NEAL = json.loads((DATA / "neal_TW_wiffle.json").read_text())


@pytest.fixture(scope="module")
def captures():
    """Each capture as imported; Neal's with the sheet's stated club-head speed at its impact
    sample, as a coach enters a launch monitor's."""
    stated = {
        "neal": {"stated_speed": NEAL["club_head_speed_mps"], "t_stated": NEAL["events_s"]["I"]}
    }
    return {
        name: import_capture(path.read_bytes(), **stated.get(name, {}))
        for name, path in CAPTURES.items()
    }


@pytest.fixture(scope="module")
def fits(captures):
    return {name: fit_capture(cap.recording) for name, cap in captures.items()}


@pytest.mark.parametrize("name", list(CAPTURES))
def test_what_the_capture_measured_at_impact(captures, name):
    cap = captures[name]
    rec, seg, rate = cap.recording, cap.segmentation, cap.source["rate"]
    assert rec.impact_time == pytest.approx(seg.t_impact - seg.t_top)
    face = cap.lab["club"]
    k = int(np.searchsorted(cap.t, seg.t_impact)) - 2  # its differences see no later frame
    central = float(np.linalg.norm(face[k + 1] - face[k - 1])) * rate / 2.0
    assert abs(rec.impact_speed - central) <= 300.0 * (seg.t_impact - cap.t[k])
    # The speeds a fit is given are the same frames' in the plane: carried to impact the same
    # way, they give the same speed (the face's velocity there is in the functional plane:
    # measured within 0.1 %).
    k, v = late_speeds(rec)
    line = np.polyfit(rec.t[k] - rec.impact_time, v, 1)
    assert float(np.polyval(line, 0.0)) == pytest.approx(rec.impact_speed, rel=0.005)
    # The ball line is where the face meets the ball: the recording ends just before it.
    assert rec.club[-1, 0] < rec.y_ball
    moving = name != "neal"  # the hands-and-club capture's hub is one point, fixed
    assert (rec.hub is not None) == moving
    if moving:
        assert rec.hub is not None and 0.02 < np.ptp(rec.hub[:, 0]) < 0.2


def test_the_hands_and_club_swing_against_its_stated_speed(captures):
    """The sheet states 51.2 m/s at its impact sample; the capture's central differences give
    51.7 m/s there, and impact, where the face crosses its address line, is 4.8 ms later,
    where the head goes 52.8 m/s."""
    meta = json.loads((DATA / "neal_TW_wiffle.json").read_text())
    rec, seg = captures["neal"].recording, captures["neal"].segmentation
    assert abs(seg.t_impact - meta["events_s"]["I"]) < 0.005
    assert rec.impact_speed == pytest.approx(meta["club_head_speed_mps"], rel=0.04)


@pytest.mark.parametrize("name", list(CAPTURES))
def test_a_real_capture_fits_with_a_real_swings_freedoms(captures, fits, name):
    cap, result = captures[name], fits[name]
    assert set(REAL_SWING) <= set(result.free)  # the paper's model left more than 10 mm
    (paper,) = [s for s in result.stages if s["stage"] == "the paper's model"]
    assert paper["rms_mm"] > RMS_MM
    assert result.rms_residual_mm < GAIN[name] * paper["rms_mm"]
    measured = result.measured
    assert measured is not None and measured.measured_speed == cap.recording.impact_speed
    assert measured.time_difference_s is not None and abs(measured.time_difference_s) < 0.002
    assert abs(measured.speed_difference_percent or 0.0) < 10.0
    # The warning says so: the points' noise is a fraction of a millimetre.
    assert result.warning is not None


@pytest.mark.parametrize("name", list(CAPTURES))
def test_a_real_capture_fits_to_the_goal(fits, name):
    result = fits[name]
    assert result.rms_residual_mm <= RMS_MM
    assert result.measured is not None
    assert abs(result.measured.speed_difference_percent or 0.0) <= 3.0


def test_the_hands_and_club_fit_finds_impact_within_5_ms_of_its_sample(captures, fits):
    meta = NEAL
    measured = fits["neal"].measured
    assert measured is not None
    fitted = captures["neal"].segmentation.t_top + measured.fitted_time
    assert abs(fitted - meta["events_s"]["I"]) < 0.005


def test_the_hands_and_club_fit_against_its_stated_speed(captures, fits):
    """The sheet states 51.2 m/s at its impact sample, 4.7 ms before the fit's impact: the fit's
    head at that instant is within 3 % of it (measured 52.36 m/s, +2.3 %); at its own impact,
    where the face crosses its address line, it goes 53.22 m/s (+4.0 %), within 1 % of what
    the capture's own frames measure there (52.82 m/s)."""
    measured = fits["neal"].measured
    assert measured is not None and measured.stated_speed == NEAL["club_head_speed_mps"]
    t_top = captures["neal"].segmentation.t_top
    assert measured.stated_time == pytest.approx(NEAL["events_s"]["I"] - t_top, abs=1e-12)
    assert measured.fitted_at_stated is not None
    assert measured.fitted_at_stated < measured.fitted_speed  # the head still gains speed
    assert abs(measured.stated_difference_percent or 0.0) <= 3.0


def _arm_and_face_reach(params: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
    model, _ = preset("gmh")
    h = simulate(model, params, sample=0.005).history
    wrist = np.column_stack([h["wrist_y"], h["wrist_z"]])
    arm = np.hypot(*(wrist - np.column_stack([h["shoulder_y"], h["shoulder_z"]])).T)
    return arm, np.hypot(*(np.column_stack([h["head_y"], h["head_z"]]) - wrist).T)


def test_the_wrist_point_on_the_arm_moves_with_the_arm():
    """e_ay, e_az place the recorded wrist point on the arm, e_wy, e_wz on the grip: the first
    keeps its distance to the shoulder joint (to rounding: the arm is rigid) and not to the face
    as the wrist uncocks, the second the reverse (to the shaft's bend, 3 mm); the swing itself
    is unchanged."""
    _, params = preset("gmh")
    arm0, _ = _arm_and_face_reach(params)
    arm, face = _arm_and_face_reach({**params, "e_ay": 0.02, "e_az": 0.03})
    assert np.ptp(arm) < 1e-9 and np.ptp(face) > 0.01
    assert abs(arm[0] - arm0[0]) > 0.01  # the point is off the hinge
    arm, face = _arm_and_face_reach({**params, "e_wy": 0.02, "e_wz": 0.03})
    assert np.ptp(face) < 0.005 and np.ptp(arm) > 0.01
    model, _ = preset("gmh")
    base = simulate(model, params)
    moved = simulate(model, {**params, "e_ay": 0.02, "e_az": 0.03})
    assert moved.impact_speed == base.impact_speed


def _realistic(golfer: str, own_body: bool = False, restarts: int = 0):
    """The golfer's realistic capture (seed 1) fitted with the standard man's body held, or
    with his own body and club given (the service's, once a session has identified them)."""
    model, params = preset(golfer)
    md, truth = synthetic_capture(model, params, rate=240.0, seed=1, realism=REALISTIC)
    assert truth.params is not None
    body = {k: v for k, v in params.items() if k not in VECTOR_NAMES and k != "phi"}
    recording = import_capture(md).recording
    result = fit_capture(recording, model, start=body if own_body else None, restarts=restarts)
    return params, simulate(model, truth.params).impact_speed, result


def _recovered(golfer: str, rel: float, own_body: bool = False) -> None:
    params, speed, result = _realistic(golfer, own_body)
    assert result.impact_speed == pytest.approx(speed, rel=0.01)
    # The acromion markers sit 15 mm above the joints (12 mm of it in the plane), and the
    # bending elbow lifts the wrist point too: the fitted lift is within 5-40 mm (measured
    # 21-27 mm on seeds 1 and 2).
    assert 0.005 < result.parameters["hub_ez"] < 0.04
    assert result.parameters["tau_wmx"] == pytest.approx(params["tau_wmx"], rel=0.05)
    for name in ("tau_smx", "tau_amx"):
        assert result.parameters[name] == pytest.approx(params[name], rel=rel), name


@pytest.mark.parametrize("golfer", ["gmh", "gw"])
def test_a_realistic_synthetic_capture_gives_back_its_golfer(golfer):
    _recovered(golfer, 0.12)


@pytest.mark.parametrize("golfer", ["gmh", "gw"])
def test_a_realistic_synthetic_capture_gives_back_its_strengths_to_the_goal(golfer):
    _recovered(golfer, 0.05)


@pytest.fixture(scope="module")
def bjh_held():
    return _realistic("bjh")


def test_b_j_hunts_realistic_capture_with_the_standard_man_held_says_so(bjh_held):
    """His body is not the standard man's (I_s, I_a 31 %, M_a 18 % larger): the strengths the
    fit holds it with are off (measured τ_smx -14 %, τ_amx +282 %), and the note says why, with
    the caveat a capture's note carries."""
    params, _, result = bjh_held
    assert abs(result.parameters["tau_smx"] / params["tau_smx"] - 1.0) > 0.05
    assert result.body_note is not None
    assert result.body_delta_chi2 is not None and result.body_delta_chi2 > CHI2_LIMIT
    # A capture's note says that its distortions raise the test too.
    assert result.body_note.message.startswith(MESSAGE)
    assert result.body_note.message.endswith(CAPTURE_CAVEAT)


def test_b_j_hunts_realistic_capture_with_his_own_body():
    params, speed, result = _realistic("bjh", own_body=True)
    assert result.impact_speed == pytest.approx(speed, rel=0.01)
    assert result.parameters["tau_wmx"] == pytest.approx(params["tau_wmx"], rel=0.05)
    assert result.parameters["tau_smx"] == pytest.approx(params["tau_smx"], rel=0.10)


@pytest.mark.xfail(
    strict=True,
    reason="measured with his own body: tau_smx +0.4 %, tau_amx -6.6 %, at a lower cost than "
    "the truth's start ends at (1016 against 1047, there +0.7 and -1.9 %): docs/model.md",
)
def test_b_j_hunts_realistic_capture_gives_back_his_strengths_to_the_goal():
    _recovered("bjh", 0.05, own_body=True)


def test_a_deeper_search_ends_no_worse(bjh_held):
    """Each round's winner is converged before the rounds are compared (sim.fit): the batch's
    best after its few iterations converged before to 10 174 with one more round, against the
    plain fit's 4454; now 1866 against 2409."""
    _, _, plain = bjh_held
    _, _, deeper = _realistic("bjh", restarts=1)
    assert deeper.cost <= plain.cost * (1 + 1e-9)
    assert sum(s["stage"].endswith("converged") for s in deeper.stages) == 3


@pytest.mark.xfail(
    strict=True,
    reason="measured: Δχ² 23.9 (the limit 13.3): the capture's distortions, not the body: "
    "docs/model.md",
)
def test_a_realistic_capture_of_a_standard_man_carries_no_body_note():
    _, _, result = _realistic("gmh")
    assert result.body_note is None


def test_without_the_hubs_path_the_arm_is_misread():
    model, params = preset("gw")
    md, _ = synthetic_capture(model, params, rate=240.0, seed=1, realism=REALISTIC)
    recording = import_capture(md).recording
    fixed = fit_capture(dataclasses.replace(recording, hub=None), model)
    # Measured +35 % (with the path +4.1 %): outside the goal's 5 %.
    assert abs(fixed.parameters["tau_amx"] / params["tau_amx"] - 1.0) > 0.05
