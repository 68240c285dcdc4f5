"""The swing page's coaching half in Debian's chromium, on the live service whose fit and
near-optimal search ran in a real worker: the what-if sliders show ``sim.simulate``'s speed,
the landscape marks the stored near-optimum, every cue's figure is the parameter difference it
names, the kinematic sequence's peaks are the stored histories' own, and the report's PDF has a
page with ink on it — all under the dashboard's Content-Security-Policy."""

from __future__ import annotations

import json

import numpy as np
import pypdfium2 as pdfium
import pytest

from sim.cues import arm_build_up
from sim.models import get_model
from sim.simulate import simulate
from tests.browser.test_charts import goto_with_policy, with_csp
from tests.test_report import ink, pages
from tests.utils.wait import wait_for

#: The displayed speed is sim's to this (m/s): the page shows 2 decimals, its data attribute
#: the full float, and both come from the same integration as sim.simulate.
SPEED_TOL = 0.01


def swing_page(page, service):
    with_csp(page, service)
    goto_with_policy(page, f"{service.base}/dashboard/swings/{service.swing_id}")
    page.locator("#whatif").wait_for()
    return page


def answered(page, changes: dict) -> float | None:
    """Wait for the what-if to answer ``changes`` (as the page sent them); its speed."""

    def done():
        state = page.evaluate(
            "() => { const r = document.getElementById('whatif'); "
            "return r.dataset.busy ? null : [r.dataset.answered || null, r.dataset.state]; }"
        )
        return state if state and state[0] and json.loads(state[0]) == changes else None

    wait_for(done, 15, f"the what-if to answer {changes}", interval=0.05)
    text = page.locator("#whatif-speed").get_attribute("data-speed")
    return float(text) if text else None


def fitted_speed(service, changes: dict) -> float:
    fit = service.fit
    return simulate(fit["model"], {**fit["parameters"], **changes}).impact_speed


def test_t_w_slider_shows_sims_speed_and_resets(logged_in, service, artifacts):
    page = swing_page(logged_in, service)
    fit = service.fit["parameters"]
    lo, hi = (float(page.locator("#slider-t_w").get_attribute(k)) for k in ("min", "max"))
    target = fit["t_w"] + 0.25 * (hi - fit["t_w"])
    page.locator("#slider-t_w").fill(f"{target:.4f}")
    t_w = float(page.locator("#value-t_w").input_value())
    assert t_w == pytest.approx(target, abs=1e-4)
    v = answered(page, {"t_w": t_w})
    assert v == pytest.approx(fitted_speed(service, {"t_w": t_w}), abs=SPEED_TOL)
    assert page.locator("#whatif-speed").inner_text() == f"{v:.2f} m/s"
    # The what-if's charts were swapped in and still answer the pointer.
    assert page.locator("svg#whatif-speed-chart path.series").count() == 2
    # Back to the fit, then to the near-optimal timing (the search freed only τ_a1, t_w).
    page.click("#whatif-reset")
    assert answered(page, {}) == pytest.approx(service.fit["impact_speed"], abs=SPEED_TOL)
    page.click("#whatif-optimal")
    opt = service.optimize["parameters"]
    moved = {k: opt[k] for k in ("tau_a1", "t_w") if opt[k] != fit[k]}
    assert answered(page, moved) == pytest.approx(service.optimize["impact_speed"], abs=SPEED_TOL)
    assert page.evaluate("window.__csp") == []
    page.screenshot(path=str(artifacts / "coaching-whatif.png"), full_page=False)


def test_refused_value_shows_the_models_message_beside_its_slider(logged_in, service):
    page = swing_page(logged_in, service)
    page.locator("#value-t_w").fill("5")
    page.locator("#value-t_w").dispatch_event("change")
    assert answered(page, {"t_w": 5}) is not None  # the speed shown stays the last good one
    msg = page.locator("#msg-t_w")
    assert msg.is_visible()
    assert "'t_w' = 5 s is outside" in msg.inner_text()
    assert page.locator("#whatif").get_attribute("data-state") == "refused"


def test_landscape_marks_the_stored_near_optimum_and_a_click_loads_it(logged_in, service):
    page = swing_page(logged_in, service)
    plot = page.locator("svg#landscape")
    assert plot.locator("g.mark[data-mark='optimum']").count() == 1
    assert plot.locator("g.mark[data-mark='near_optimal']").count() == 1
    # The landscape is stored with the near-optimal result on first view.
    with service.api() as c:
        (opt,) = c.get(f"/swings/{service.swing_id}/results", params={"kind": "optimize"}).json()
    best = opt["data"]["landscape"]["marks"]["optimum"]
    # Within the grid's resolution (sim.landscape): the spread of speeds over the optimum's cell.
    assert abs(best["speed"] - service.optimize["impact_speed"]) <= best["resolution"]
    legend = page.locator("#chart-landscape .legend-item").all_inner_texts()
    assert any(f"best on this map: {best['speed']:.2f} m/s" in t for t in legend), legend
    # A click on the map loads its timing into the sliders and re-simulates it.
    plot.scroll_into_view_if_needed()
    box = plot.bounding_box()
    page.mouse.click(box["x"] + 0.4 * box["width"], box["y"] + 0.6 * box["height"])
    t_w = float(page.locator("#value-t_w").input_value())
    tau_a1 = float(page.locator("#value-tau_a1").input_value())
    x0, x1 = (float(plot.get_attribute(k)) for k in ("data-x0", "data-x1"))
    assert t_w == pytest.approx(x0 + 0.4 * (x1 - x0), rel=0.02)
    changes = {"tau_a1": tau_a1, "t_w": t_w}
    v = answered(page, changes)
    assert v == pytest.approx(fitted_speed(service, changes), abs=SPEED_TOL)


def test_each_cue_states_the_parameter_difference_it_names(logged_in, service):
    page = swing_page(logged_in, service)
    model = get_model(service.fit["model"])
    fit, opt = service.fit["parameters"], service.optimize["parameters"]
    cues = page.locator("#cues li.cue")
    assert cues.count() >= 1
    for k in range(cues.count()):
        cue = cues.nth(k)
        names = cue.get_attribute("data-parameters").split()
        for row in cue.locator("tr.cue-figure").all():
            name = row.get_attribute("data-figure")
            now, target, diff = (
                float(row.get_attribute(a)) for a in ("data-now", "data-target", "data-difference")
            )
            if name in fit:
                assert (now, target) == (fit[name], opt[name])
            else:  # the arm build-up time τ_amx / τ_a1 (sim.cues)
                assert name == "arm_build_up_time" and names == ["tau_a1"]
                assert now == pytest.approx(arm_build_up(model, fit), rel=1e-12)
                assert target == pytest.approx(arm_build_up(model, opt), rel=1e-12)
            assert diff == pytest.approx(target - now, abs=1e-12)
            shown = row.locator(".difference").inner_text()
            assert float(shown.split()[0]) == pytest.approx(diff, rel=1e-3)
        # Its gain alone: the fit with this cue's parameters at their near-optimal values.
        gain = float(cue.locator(".gain-alone").get_attribute("data-gain"))
        alone = {n: opt[n] for n in names}
        expected = fitted_speed(service, alone) - service.fit["impact_speed"]
        assert gain == pytest.approx(expected, abs=SPEED_TOL)


def test_kinematic_sequence_peaks_are_the_stored_histories_peaks(logged_in, service):
    page = swing_page(logged_in, service)
    for chart, result in (("sequence-fit", service.fit), ("sequence-opt", service.optimize)):
        h = result["history"]
        t = np.asarray(h["t"], dtype=float)
        labels = page.locator(f"svg#{chart} .mark-label").all_text_contents()
        expected = []
        # The segments' channels (sim.sequence.SEGMENTS): ω in the downswing sense, rad/s.
        for key in ("omega_shoulders", "omega_arm", "omega_grip"):
            w = np.asarray(h[key], dtype=float)
            expected.append(f"{t[int(np.nanargmax(w))]:.3f} s")
        assert sorted(labels) == sorted(expected), (chart, labels, expected)


def test_report_pdf_has_a_page_with_ink_and_the_page_links_it(logged_in, service, artifacts):
    page = swing_page(logged_in, service)
    assert page.locator("a#report-pdf").get_attribute("href").endswith("/report.pdf")
    r = page.context.request.get(f"{service.base}/dashboard/swings/{service.swing_id}/report.pdf")
    assert r.status == 200 and r.headers["content-type"] == "application/pdf"
    pdf = r.body()
    doc = pdfium.PdfDocument(pdf)
    try:
        assert len(doc) >= 1
        text = " ".join(doc[0].get_textpage().get_text_range().split())
    finally:
        doc.close()
    (img, *_) = pages(pdf)
    assert ink(img).mean() > 0.01  # not blank
    assert f"{service.fit['impact_speed']:.1f} m/s" in text
    # Another coach's swing has no report.
    other = page.context.request.get(
        f"{service.base}/dashboard/swings/{service.other_swing_id}/report.pdf"
    )
    assert other.status == 404
    # The printable HTML under the same policy.
    goto_with_policy(page, f"{service.base}/dashboard/swings/{service.swing_id}/report")
    assert page.locator("#speed-now").inner_text() == f"{service.fit['impact_speed']:.1f} m/s"
    assert page.evaluate("window.__csp") == []
