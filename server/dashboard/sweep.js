/* sweep: net displacement x against amplitude for centred circles or squares
 * (the paper's Fig. 2) from POST /v1/sweep, with the extrema (roots of dx/da)
 * and the zero crossings (sign reversals) the daemon refines beyond the
 * grid.  Clicking a point of a curve, or a feature's button, makes that
 * circle or square the current gait and shows it on the map. */
import { call } from "./api.js";
import { $, num, setIf, Job, draw, fmt, formState, applyFormState } from "./util.js";

const FORM_IDS = ["s-family", "s-dir", "s-from", "s-to", "s-count", "s-c1", "s-c2", "s-phase", "s-m-exact", "s-m-bvi", "s-m-cbvi"];

const METHOD_STYLE = {
  exact: { name: "exact", color: "#1d4ed8", dash: "solid" },
  bvi: { name: "BVI", color: "#9ca3af", dash: "dot" },
  cbvi: { name: "cBVI", color: "#059669", dash: "dash" },
};

export class SweepView {
  constructor(ctx) {
    this.ctx = ctx;
    this.section = $("view-sweep");
    this.plot = $("sweep-plot");
    this.job = new Job(this.section);
    this.request = null;
    this.answer = null;
    this.stale = true;
    this.clickBound = false;
    $("sweep-form").addEventListener("submit", (ev) => { ev.preventDefault(); this.run(); });
  }

  scope() { return [this.section, this.ctx.panel]; }

  /* Blank "to" means the largest amplitude the frame allows: the
   * minimum-perturbation frame exists only on its region. */
  defaultTo(center) {
    if (this.ctx.frame() !== "minimum_perturbation") return 5;
    const fo = this.ctx.frameOptions();
    const d = this.ctx.modelType() === "purcell" ? 2.5 : 3;
    const r = fo && fo.region ? fo.region : { phi1: [-d, d], phi2: [-d, d] };
    const c = center.map((v) => (typeof v === "number" ? v : 0));
    const m = Math.min(r.phi1[1] - c[0], c[0] - r.phi1[0], r.phi2[1] - c[1], c[1] - r.phi2[0]);
    return Math.floor(m * 1000) / 1000;
  }

  buildRequest() {
    const r = this.ctx.base();
    r.family = $("s-family").value;
    r.direction = $("s-dir").value;
    const center = [num("s-c1"), num("s-c2")].map((v) => (v === undefined ? 0 : v));
    r.center = center;
    if (r.family === "circle") setIf(r, "phase", num("s-phase"));
    const to = num("s-to");
    r.amplitudes = { from: num("s-from"), to: to === undefined ? this.defaultTo(center) : to, count: num("s-count") };
    for (const k of Object.keys(r.amplitudes)) if (r.amplitudes[k] === undefined) delete r.amplitudes[k];
    r.methods = ["exact", "bvi", "cbvi"].filter((m) => $("s-m-" + m).checked);
    return r;
  }

  async run() {
    this.ctx.saveURL();
    const req = this.buildRequest();
    this.stale = false;
    await this.job.run("sweeping " + req.family + "s", (signal) => call("POST", "/v1/sweep", req, signal),
      this.scope(), (ans) => this.render(req, ans));
  }

  async render(req, ans) {
    this.request = req;
    this.answer = ans;
    const traces = [];
    for (const m of ans.methods) {
      if (!ans[m]) continue;
      const st = METHOD_STYLE[m];
      traces.push({
        type: "scatter", mode: "lines+markers", x: ans.amplitude, y: ans[m].x, name: st.name + " x",
        line: { color: st.color, dash: st.dash, width: m === "exact" ? 2.5 : 1.8 },
        marker: { size: 4, color: st.color },
        hovertemplate: st.name + ": a = %{x:.4f} rad, x = %{y:.6g}<br>click to draw this gait<extra></extra>",
        meta: { kind: "curve", method: m },
      });
    }
    const ex = ans.extrema || [];
    if (ex.length) {
      traces.push({
        type: "scatter", mode: "markers+text", x: ex.map((e) => e.amplitude), y: ex.map((e) => e.x),
        text: ex.map((e) => e.kind + " " + fmt(e.x, 4)), textposition: ex.map((e) => (e.kind === "max" ? "top center" : "bottom center")),
        marker: { symbol: ex.map((e) => (e.kind === "max" ? "triangle-up" : "triangle-down")), size: 13, color: "#dc2626" },
        name: "extrema of exact x",
        hovertemplate: "%{text}<br>a = %{x:.8f} rad<extra></extra>",
        meta: { kind: "extrema" },
      });
    }
    const zc = ans.zero_crossings || [];
    if (zc.length) {
      traces.push({
        type: "scatter", mode: "markers", x: zc, y: zc.map(() => 0),
        marker: { symbol: "circle-open", size: 12, line: { width: 2.5 }, color: "#111827" },
        name: "zero crossings (reversals)",
        hovertemplate: "x = 0 at a = %{x:.8f} rad<extra></extra>",
        meta: { kind: "zeros" },
      });
    }
    const fam = req.family === "circle" ? "circles (amplitude = radius)" : "squares (amplitude = half width)";
    await draw(this.plot, traces, {
      title: { text: "Displacement per cycle of centred " + fam + " — " + this.ctx.modelLabel() + ", " + ans.frame.replace(/_/g, "-") + " frame", font: { size: 15 } },
      xaxis: { title: { text: "amplitude (rad)" }, zeroline: false },
      yaxis: { title: { text: "x (link lengths)" }, zeroline: true, zerolinecolor: "#9ca3af" },
      hovermode: "closest",
      legend: { x: 0.01, y: 0.99 },
    });
    this.bindClicks();
    $("sweep-table").dataset.request = JSON.stringify(req);
    const body = $("sweep-table").tBodies[0];
    body.replaceChildren();
    const row = (kind, a, x) => {
      const tr = document.createElement("tr");
      tr.dataset.kind = kind;
      tr.dataset.amplitude = String(a);
      tr.dataset.x = String(x);
      for (const c of [kind, fmt(a, 10), fmt(x, 10)]) {
        const td = document.createElement("td");
        td.textContent = c;
        tr.append(td);
      }
      const td = document.createElement("td");
      const b = document.createElement("button");
      b.type = "button";
      b.textContent = "draw";
      b.setAttribute("aria-label", "draw the " + req.family + " of amplitude " + fmt(a, 6) + " on the map");
      b.addEventListener("click", () => this.pick(a));
      td.append(b);
      tr.append(td);
      body.append(tr);
    };
    ex.forEach((e) => row(e.kind === "max" ? "maximum" : "minimum", e.amplitude, e.x));
    zc.forEach((a) => row("zero crossing", a, 0));
  }

  bindClicks() {
    if (this.clickBound) return;
    this.clickBound = true;
    this.plot.on("plotly_click", (d) => {
      const p = d.points && d.points[0];
      if (p && typeof p.x === "number" && p.x > 0) this.pick(p.x);
    });
  }

  /* Make the sweep's gait of amplitude a the current gait; show it on the map. */
  pick(a) {
    const r = this.request;
    const g = r.family === "circle"
      ? { type: "circle", amplitude: a, center: r.center, phase: this.answer.phase, direction: r.direction }
      : { type: "square", half_width: a, center: r.center, direction: r.direction };
    this.ctx.setGait(g, "sweep");
    this.ctx.showView("gaits");
    this.ctx.views.gaits.runDisplacement();
  }

  activate() { if (this.stale || !this.answer) this.run(); }
  modelChanged() { this.run(); }
  exportData() { return { endpoint: "POST /v1/sweep", request: this.request, answer: this.answer }; }
  urlState() {
    const o = formState(FORM_IDS);
    return Object.keys(o).length ? { sweep: JSON.stringify(o) } : null;
  }
  restore(q) { applyFormState(FORM_IDS, q.get("sweep")); }
}
