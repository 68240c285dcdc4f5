// The swing page's what-if: each slider (or typed value) re-simulates the fitted swing through
// POST /dashboard/swings/{id}/what-if.json and shows the predicted impact speed and the what-if's
// charts; a value the model refuses shows the model's message beside its slider.  A click on the
// speed landscape ("chart-pick", static/charts.js) loads that timing.  One request in flight at a
// time: moves made meanwhile are sent together once it answers, and only the newest answer shows.
(function () {
  "use strict";
  const root = document.getElementById("whatif");
  if (!root) return;
  const speedEl = document.getElementById("whatif-speed");
  const changeEl = document.getElementById("whatif-change");
  const statusEl = document.getElementById("whatif-status");
  const fittedSpeed = speedEl.dataset.speed === "" ? null : Number(speedEl.dataset.speed);
  const sliders = new Map(
    Array.from(root.querySelectorAll(".slider")).map((el) => {
      const s = {
        name: el.dataset.name,
        log: Boolean(el.dataset.log),
        fitted: Number(el.dataset.fitted),
        optimal: el.dataset.optimal === "" ? null : Number(el.dataset.optimal),
        range: el.querySelector("input[type=range]"),
        box: el.querySelector("input[type=number]"),
        msg: el.querySelector(".slider-msg"),
      };
      return [s.name, s];
    })
  );
  let inFlight = false;
  let queued = false;
  let sent = 0;

  function position(s, v) {
    return s.log ? Math.log10(v) : v;
  }

  function setValue(s, v) {
    s.box.value = String(v);
    if (Number.isFinite(v) && (!s.log || v > 0)) s.range.value = String(position(s, v));
  }

  function changes() {
    const out = {};
    sliders.forEach((s) => {
      const v = Number(s.box.value);
      if (s.box.value.trim() === "" || v !== s.fitted) out[s.name] = s.box.value.trim() === "" ? s.box.value : v;
    });
    return out;
  }

  function showSpeed(answer) {
    const v = answer.impact_speed;
    speedEl.dataset.speed = v === null ? "" : String(v);
    speedEl.textContent = v === null ? "—" : `${v.toFixed(2)} m/s`;
    changeEl.textContent =
      v === null || fittedSpeed === null ? "—" : `${v - fittedSpeed >= 0 ? "+" : ""}${(v - fittedSpeed).toFixed(2)} m/s`;
    statusEl.textContent = answer.message || "";
  }

  function swapCharts(charts) {
    for (const [key, slot] of [["speed", "whatif-speed-slot"], ["torque", "whatif-torque-slot"]]) {
      const el = document.getElementById(slot);
      // The markup is the dashboard's own chart (app/dashboard/charts.py), escaped server-side.
      el.innerHTML = charts[key];
      if (window.downswingCharts) window.downswingCharts.setup(el);
    }
  }

  function showErrors(detail) {
    const rows = Array.isArray(detail) ? detail : [{ loc: [], msg: String(detail) }];
    const general = [];
    for (const e of rows) {
      const s = sliders.get(e.loc && e.loc[e.loc.length - 1]);
      if (s) {
        s.msg.textContent = e.msg;
        s.msg.hidden = false;
      } else general.push(e.msg);
    }
    statusEl.textContent = general.join("; ");
  }

  async function send() {
    if (inFlight) {
      queued = true;
      return;
    }
    inFlight = true;
    root.dataset.busy = "1";
    const body = changes();
    const n = ++sent;
    try {
      const r = await fetch(root.dataset.url, {
        method: "POST",
        headers: { "content-type": "application/json" },
        credentials: "same-origin",
        body: JSON.stringify(body),
      });
      const data = await r.json();
      if (!queued && n === sent) {
        sliders.forEach((s) => {
          s.msg.hidden = true;
          s.msg.textContent = "";
        });
        if (r.ok) {
          showSpeed(data.what_if);
          swapCharts(data.charts);
          root.dataset.state = "ok";
        } else {
          showErrors(data.detail);
          root.dataset.state = "refused";
        }
        root.dataset.answered = JSON.stringify(body);
      }
    } catch (err) {
      statusEl.textContent = `The what-if did not answer: ${err}`;
      root.dataset.state = "failed";
    } finally {
      inFlight = false;
      root.dataset.busy = "";
      if (queued) {
        queued = false;
        send();
      }
    }
  }

  sliders.forEach((s) => {
    s.range.addEventListener("input", () => {
      const p = Number(s.range.value);
      s.box.value = String(s.log ? Math.pow(10, p) : p);
      send();
    });
    s.box.addEventListener("change", () => {
      setValue(s, Number(s.box.value));
      send();
    });
  });

  document.getElementById("whatif-reset").addEventListener("click", () => {
    sliders.forEach((s) => setValue(s, s.fitted));
    send();
  });
  document.getElementById("whatif-optimal").addEventListener("click", () => {
    sliders.forEach((s) => setValue(s, s.optimal === null ? s.fitted : s.optimal));
    send();
  });
  document.addEventListener("chart-pick", (evt) => {
    let moved = false;
    for (const [name, v] of Object.entries(evt.detail || {})) {
      const s = sliders.get(name);
      if (s) {
        setValue(s, v);
        moved = true;
      }
    }
    if (moved) {
      root.scrollIntoView({ behavior: "smooth", block: "start" });
      send();
    }
  });
})();
