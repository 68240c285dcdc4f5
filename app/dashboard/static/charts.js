// Read a chart's values: hover (or tap) a plot to see the values under the pointer; arrow keys
// step through the samples of a focused line chart.  A click on a heat map announces the clicked
// parameters as a "chart-pick" event on its figure (detail: {name: value, ...}).
// The numbers come from the chart's own data attributes (app/dashboard/charts.py); nothing is
// fetched and no markup is parsed: text is set with textContent.
(function () {
  "use strict";
  const NS = "http://www.w3.org/2000/svg";

  function fmt(v) {
    const a = Math.abs(v);
    if (a >= 1000) return v.toFixed(0);
    if (a >= 100) return v.toFixed(1);
    if (a >= 1) return v.toFixed(2);
    return v.toPrecision(3);
  }

  function axis(svg, key) {
    const lo = Number(svg.dataset[key + "0"]);
    const hi = Number(svg.dataset[key + "1"]);
    const log = Boolean(svg.dataset[key + "Log"]);
    const t = (v) => (log ? Math.log10(v) : v);
    return {
      frac: (v) => (t(v) - t(lo)) / (t(hi) - t(lo)),
      value: (f) => (log ? Math.pow(10, t(lo) + f * (t(hi) - t(lo))) : lo + f * (hi - lo)),
    };
  }

  function colourOf(el) {
    return el.getAttribute("stroke") || (el.querySelector("[stroke]") || el).getAttribute("stroke") || "#fff";
  }

  function setup(svg) {
    const figure = svg.closest("figure.chart");
    const mode = svg.dataset.hover;
    const ax = axis(svg, "x");
    const ay = axis(svg, "y");
    const xUnit = svg.dataset.xUnit || "";
    const yUnit = svg.dataset.yUnit || "";
    const series = Array.from(svg.querySelectorAll("[data-points]")).map((el) => ({
      name: el.dataset.series,
      colour: colourOf(el),
      points: JSON.parse(el.dataset.points),
    }));
    const grid = svg.dataset.grid ? JSON.parse(svg.dataset.grid) : null;
    const nodes = grid ? [JSON.parse(svg.dataset.xNodes), JSON.parse(svg.dataset.yNodes)] : null;

    const tip = document.createElement("div");
    tip.className = "chart-tip";
    tip.hidden = true;
    tip.setAttribute("role", "status");
    figure.appendChild(tip);
    const guide = document.createElementNS(NS, "line");
    guide.setAttribute("class", "guide");
    guide.setAttribute("y1", "0");
    guide.setAttribute("y2", "100%");
    guide.setAttribute("visibility", "hidden");
    svg.appendChild(guide);
    const dots = series.map((s) => {
      const c = document.createElementNS(NS, "circle");
      c.setAttribute("class", "focus");
      c.setAttribute("r", "4.5");
      c.setAttribute("fill", s.colour);
      c.setAttribute("visibility", "hidden");
      svg.appendChild(c);
      return c;
    });

    function place(dot, x, y) {
      dot.setAttribute("cx", (100 * ax.frac(x)).toFixed(3) + "%");
      dot.setAttribute("cy", (100 * (1 - ay.frac(y))).toFixed(3) + "%");
      dot.setAttribute("visibility", "visible");
    }

    function render(head, rows, clientX, clientY) {
      tip.replaceChildren();
      const h = document.createElement("div");
      h.textContent = head;
      tip.appendChild(h);
      for (const row of rows) {
        const line = document.createElement("div");
        line.className = "tip-row";
        const sw = document.createElement("span");
        sw.className = "tip-swatch";
        sw.style.background = row.colour;
        const text = document.createElement("span");
        text.textContent = row.text;
        line.append(sw, text);
        tip.appendChild(line);
      }
      tip.hidden = false;
      const box = figure.getBoundingClientRect();
      let left = clientX - box.left + 14;
      if (left + tip.offsetWidth > box.width) left = Math.max(4, clientX - box.left - tip.offsetWidth - 14);
      tip.style.left = left + "px";
      tip.style.top = Math.max(4, clientY - box.top - tip.offsetHeight - 10) + "px";
    }

    function hide() {
      tip.hidden = true;
      guide.setAttribute("visibility", "hidden");
      dots.forEach((d) => d.setAttribute("visibility", "hidden"));
    }

    function nearest(points, x) {
      let best = null;
      for (const p of points) if (best === null || Math.abs(p[0] - x) < Math.abs(best[0] - x)) best = p;
      return best;
    }

    function showAtX(x, clientX, clientY) {
      const rows = [];
      let shown = null;
      series.forEach((s, i) => {
        const p = nearest(s.points, x);
        if (!p) return;
        shown = shown === null ? p[0] : shown;
        place(dots[i], p[0], p[1]);
        rows.push({ colour: s.colour, text: `${s.name}: ${fmt(p[1])} ${yUnit}`.trim() });
      });
      if (shown === null) return hide();
      const xf = (100 * ax.frac(shown)).toFixed(3) + "%";
      guide.setAttribute("x1", xf);
      guide.setAttribute("x2", xf);
      guide.setAttribute("visibility", "visible");
      const xLabel = svg.dataset.xLabel || "x";
      render(`${xLabel}: ${fmt(shown)} ${xUnit}`.trim(), rows, clientX, clientY);
    }

    function showNearestPoint(fx, fy, clientX, clientY) {
      const r = svg.getBoundingClientRect();
      let best = null;
      series.forEach((s, i) => {
        for (const p of s.points) {
          const dx = (ax.frac(p[0]) - fx) * r.width;
          const dy = (1 - ay.frac(p[1]) - fy) * r.height;
          const d = dx * dx + dy * dy;
          if (best === null || d < best.d) best = { d, s, i, p };
        }
      });
      if (best === null) return hide();
      dots.forEach((d) => d.setAttribute("visibility", "hidden"));
      place(dots[best.i], best.p[0], best.p[1]);
      render(best.s.name, [{ colour: best.s.colour, text: `${fmt(best.p[0])} ${xUnit}, ${fmt(best.p[1])} ${yUnit}` }], clientX, clientY);
    }

    function gridPoint(fx, fy) {
      const x = ax.value(fx);
      const y = ay.value(1 - fy);
      const near = (values, v) => values.reduce((b, w, k) => (Math.abs(w - v) < Math.abs(values[b] - v) ? k : b), 0);
      return { x, y, i: near(nodes[0], x), j: near(nodes[1], y) };
    }

    function showGrid(fx, fy, clientX, clientY) {
      const g = gridPoint(fx, fy);
      const v = grid[g.j][g.i];
      const head = `${svg.dataset.xLabel} ${fmt(nodes[0][g.i])} ${xUnit}, ${svg.dataset.yLabel} ${fmt(nodes[1][g.j])} ${yUnit}`;
      render(head, [{ colour: "#fde725", text: v === null ? "never reaches the ball" : `impact speed ${v.toFixed(2)} m/s` }], clientX, clientY);
    }

    function onPointer(evt) {
      const r = svg.getBoundingClientRect();
      const fx = (evt.clientX - r.left) / r.width;
      const fy = (evt.clientY - r.top) / r.height;
      if (fx < 0 || fx > 1 || fy < 0 || fy > 1) return hide();
      if (mode === "grid") showGrid(fx, fy, evt.clientX, evt.clientY);
      else if (mode === "xy") showNearestPoint(fx, fy, evt.clientX, evt.clientY);
      else showAtX(ax.value(fx), evt.clientX, evt.clientY);
    }

    svg.addEventListener("pointermove", onPointer);
    svg.addEventListener("pointerdown", onPointer);
    svg.addEventListener("pointerleave", hide);
    svg.addEventListener("blur", hide);

    if (mode === "x" && series.length) {
      const xs = Array.from(new Set(series.flatMap((s) => s.points.map((p) => p[0])))).sort((a, b) => a - b);
      let k = -1;
      svg.addEventListener("keydown", (evt) => {
        if (evt.key !== "ArrowRight" && evt.key !== "ArrowLeft") return;
        evt.preventDefault();
        k = Math.min(xs.length - 1, Math.max(0, k + (evt.key === "ArrowRight" ? 1 : -1)));
        const r = svg.getBoundingClientRect();
        showAtX(xs[k], r.left + ax.frac(xs[k]) * r.width, r.top + r.height / 3);
      });
    }

    if (mode === "grid") {
      svg.addEventListener("click", (evt) => {
        const r = svg.getBoundingClientRect();
        const g = gridPoint((evt.clientX - r.left) / r.width, (evt.clientY - r.top) / r.height);
        const detail = { [svg.dataset.xName]: g.x, [svg.dataset.yName]: g.y };
        figure.dispatchEvent(new CustomEvent("chart-pick", { bubbles: true, detail }));
      });
    }
  }

  function setupAll(root) {
    root.querySelectorAll("svg.chart-plot[data-hover]").forEach(setup);
  }

  setupAll(document);
  // Charts swapped in later (the what-if's, static/whatif.js) are set up by their page script.
  window.downswingCharts = { setup: setupAll };
})();
