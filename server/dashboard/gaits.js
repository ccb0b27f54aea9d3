/* gaits: gaits drawn over the height map (the paper's Figs. 1b, 4, 5b, 7b/d).
 * The map is the height view's component and grid; over it go the
 * displacement-optimal gaits of POST /v1/optimal-gait (each solution with its
 * direction, X and arcs, plus the best circle and square of that direction)
 * and the user's gait: a circle, ellipse or square from the form, or a
 * polyline clicked onto the map.  Its exact, BVI and cBVI displacement and
 * the approximations' errors come from POST /v1/displacement in the chosen
 * frame. */
import { call } from "./api.js";
import { $, num, Job, draw, fmt, gaitCurve, arrowTrace, showFieldError, clearFieldErrors } from "./util.js";
import { mapTraces, mapLayout, COMP_LABEL } from "./height.js";

const SOLUTION_COLORS = ["#059669", "#d97706", "#7c3aed", "#0891b2"];

export function gaitName(g) {
  const dir = g.direction === "cw" ? "clockwise" : "counter-clockwise";
  const c = g.center && (g.center[0] || g.center[1]) ? " about (" + fmt(g.center[0], 3) + ", " + fmt(g.center[1], 3) + ")" : "";
  if (g.type === "circle") return "circle r = " + fmt(g.amplitude, 4) + c + ", " + dir;
  if (g.type === "ellipse") return "ellipse radii " + fmt(g.radii[0], 3) + " × " + fmt(g.radii[1], 3) + c + ", " + dir;
  if (g.type === "square") return "square a = " + fmt(g.half_width, 4) + c + ", " + dir;
  if (g.type === "polyline") return "polyline of " + g.points.length + " points (" + (g.interpolation || "linear") + ")";
  return g.type;
}

function parsePoints(text) {
  const pts = [];
  const lines = text.split("\n").map((l) => l.trim()).filter((l) => l);
  for (let i = 0; i < lines.length; i++) {
    const v = lines[i].split(/[\s,;]+/).filter((t) => t).map(Number);
    if (v.length !== 2 || !v.every(Number.isFinite)) return { error: "line " + (i + 1) + " is not two numbers φ1, φ2", index: i };
    pts.push(v);
  }
  return { points: pts };
}

/* Where a plot's axes are: the element's box in the viewport, and for each
 * axis its pixel offset and length inside the element and the range it
 * spans (linear axes: a pixel maps to range[0] + (p - offset) / length *
 * (range[1] - range[0]), the y axis counted from the top). */
export function plotGeometry(gd) {
  const fl = gd._fullLayout, r = gd.getBoundingClientRect();
  const axis = (a) => ({ offset: a._offset, length: a._length, range: [a.range[0], a.range[1]] });
  return { left: r.left, top: r.top, width: r.width, height: r.height, x: axis(fl.xaxis), y: axis(fl.yaxis) };
}

export class GaitsView {
  constructor(ctx) {
    this.ctx = ctx;
    this.section = $("view-gaits");
    this.plot = $("gait-plot");
    this.mapJob = new Job($("gait-map"));
    this.dispJob = new Job($("gait-form"));
    this.ogJob = new Job($("og-form"));
    this.map = null;          /* {request, answer, comp} */
    this.disp = null;         /* {request, answer} */
    this.og = null;           /* {request, answer} */
    this.drawing = false;
    this.stale = true;
    this.clickBound = false;

    $("g-type").addEventListener("change", () => { this.updateForm(); this.formChanged(); });
    for (const id of ["g-amp", "g-r1", "g-r2", "g-rot", "g-hw", "g-c1", "g-c2", "g-phase", "g-dir", "g-points", "g-interp"])
      $(id).addEventListener("change", () => this.formChanged());
    $("gait-form").addEventListener("submit", (ev) => { ev.preventDefault(); this.formChanged(); this.runDisplacement(); });
    $("og-form").addEventListener("submit", (ev) => { ev.preventDefault(); this.runOptimal(); });
    $("g-draw").addEventListener("click", () => this.setDrawing(!this.drawing));
    $("g-clear").addEventListener("click", () => {
      $("g-points").value = "";
      $("g-type").value = "polyline";
      this.updateForm();
      this.setDrawing(true);
      this.formChanged();
    });
    ctx.onGait((g) => { if (ctx.gaitSource !== "form") this.fillForm(g); this.redraw(); });
    this.updateForm();
  }

  scope() { return [this.section, this.ctx.panel]; }

  updateForm() {
    const t = $("g-type").value;
    this.section.querySelectorAll("[data-for-gait]").forEach((e) => {
      e.hidden = !e.dataset.forGait.split(" ").includes(t);
    });
  }

  /* The gait object of the form (numbers as typed: the daemon validates). */
  formGait() {
    const t = $("g-type").value;
    const g = { type: t };
    const c = [num("g-c1"), num("g-c2")].map((v) => (v === undefined ? 0 : v));
    if (t === "circle") Object.assign(g, { amplitude: num("g-amp"), center: c, phase: num("g-phase"), direction: $("g-dir").value });
    if (t === "ellipse") Object.assign(g, { radii: [num("g-r1"), num("g-r2")], rotation: num("g-rot"), center: c, phase: num("g-phase"), direction: $("g-dir").value });
    if (t === "square") Object.assign(g, { half_width: num("g-hw"), center: c, direction: $("g-dir").value });
    if (t === "polyline") {
      const p = parsePoints($("g-points").value);
      g.points = p.points || [];
      g.interpolation = $("g-interp").value;
      if (p.error) g._error = p.error;
    }
    for (const k of Object.keys(g)) if (g[k] === undefined) delete g[k];
    return g;
  }

  fillForm(g) {
    $("g-type").value = g.type;
    const set = (id, v) => { if (v !== undefined) $(id).value = String(v); };
    if (g.center) { set("g-c1", g.center[0]); set("g-c2", g.center[1]); }
    set("g-dir", g.direction);
    set("g-phase", g.phase);
    if (g.type === "circle") set("g-amp", g.amplitude);
    if (g.type === "ellipse") { set("g-r1", g.radii[0]); set("g-r2", g.radii[1]); set("g-rot", g.rotation); }
    if (g.type === "square") set("g-hw", g.half_width);
    if (g.type === "polyline") {
      /* Full precision: the text parses back to exactly these numbers. */
      $("g-points").value = g.points.map((p) => String(p[0]) + ", " + String(p[1])).join("\n");
      set("g-interp", g.interpolation);
    }
    this.updateForm();
  }

  formChanged() {
    const g = this.formGait();
    delete g._error;
    this.ctx.setGait(g, "form");
  }

  setDrawing(on) {
    this.drawing = on;
    $("g-draw").setAttribute("aria-pressed", on ? "true" : "false");
    $("g-draw").textContent = on ? "Drawing: click the map (click to stop)" : "Draw polyline by clicking";
    if (on && $("g-type").value !== "polyline") {
      $("g-type").value = "polyline";
      $("g-points").value = "";
      this.updateForm();
      this.formChanged();
    }
    if (this.plot.data) Plotly.relayout(this.plot, { dragmode: on ? false : "zoom" });
  }

  /* A click on the map adds a point at the pointer's exact position.  The
   * plot's geometry can change between clicks (a legend entry, a table
   * beside it, a window resize), so each click is converted with the
   * geometry of that moment, and the click, that geometry and the point are
   * kept in data-last-click: whoever clicked can check the conversion
   * against the very layout it was made with. */
  bindClicks() {
    if (this.clickBound) return;
    this.clickBound = true;
    this.plot.on("plotly_afterplot", () => { this.plot.dataset.layout = JSON.stringify(plotGeometry(this.plot)); });
    this.plot.dataset.layout = JSON.stringify(plotGeometry(this.plot));
    this.plot.on("plotly_click", (d) => {
      if (!this.drawing || !d.event) return;
      const fl = this.plot._fullLayout;
      const xa = fl.xaxis, ya = fl.yaxis;
      const geometry = plotGeometry(this.plot);
      const x = xa.p2l(d.event.clientX - geometry.left - xa._offset);
      const y = ya.p2l(d.event.clientY - geometry.top - ya._offset);
      if (!Number.isFinite(x) || !Number.isFinite(y)) return;
      const ta = $("g-points");
      const text = x.toFixed(4) + ", " + y.toFixed(4);
      ta.value = (ta.value.trim() ? ta.value.trim() + "\n" : "") + text;
      this.clicks = (this.clicks || 0) + 1;
      this.plot.dataset.lastClick = JSON.stringify({
        n: this.clicks, client: [d.event.clientX, d.event.clientY], point: [x, y], text, layout: geometry,
      });
      this.formChanged();
      /* From the third point on, compute once the clicking pauses (the cBVI
       * of a polyline can take seconds; no need to run one per click). */
      clearTimeout(this.clickTimer);
      if (this.ctx.gait.points.length >= 3) this.clickTimer = setTimeout(() => this.runDisplacement(), 600);
    });
  }

  async loadMap() {
    const hv = this.ctx.views.height;
    const req = hv.buildRequest();
    const comp = req.components[0];
    this.stale = false;
    const key = JSON.stringify(req);
    if (this.map && JSON.stringify(this.map.request) === key) {
      /* unchanged */
    } else if (hv.request && hv.answer && JSON.stringify(hv.request) === key) {
      this.map = { request: req, answer: hv.answer, comp };
    } else {
      await this.mapJob.run("computing the " + COMP_LABEL[comp] + " map", (signal) =>
        call("POST", "/v1/height-functions", req, signal), this.scope(), (ans) => {
        this.map = { request: req, answer: ans, comp };
        return this.redraw();
      });
      return;
    }
    await this.redraw();
    this.mapJob.finish("", "ready");
  }

  overlayTraces() {
    const t = [];
    if (this.og && this.og.answer) {
      this.og.answer.solutions.forEach((s, i) => {
        const col = SOLUTION_COLORS[i % SOLUTION_COLORS.length];
        const pts = gaitCurve(s.gait);
        t.push({
          type: "scatter", mode: "lines", x: pts.map((p) => p[0]), y: pts.map((p) => p[1]),
          line: { color: col, width: 3 },
          name: "PMP optimum " + (i + 1) + " (" + s.direction + ")",
          hovertemplate: "PMP optimum " + (i + 1) + "<br>X = " + fmt(s.displacement.x, 7) + "<extra></extra>",
          meta: { kind: "optimal", index: i, x: s.displacement.x },
        });
        const a = arrowTrace(pts, col, "direction");
        if (a) t.push(a);
        for (const [key, label, dash] of [["best_circle", "best circle", "dot"], ["best_square", "best square", "dashdot"]]) {
          const b = s[key];
          if (!b) continue;
          const g = key === "best_circle"
            ? { type: "circle", amplitude: b.amplitude, phase: Math.PI / 4, direction: b.direction }
            : { type: "square", half_width: b.amplitude, direction: b.direction };
          const p = gaitCurve(g);
          t.push({
            type: "scatter", mode: "lines", x: p.map((q) => q[0]), y: p.map((q) => q[1]),
            line: { color: col, width: 1.8, dash },
            name: label + " " + (i + 1),
            text: label + " (" + b.direction + "), amplitude " + fmt(b.amplitude, 6) + ", x = " + fmt(b.displacement.x, 6),
            hoverinfo: "text", meta: { kind: key, index: i },
          });
        }
      });
    }
    const g = this.ctx.gait;
    const pts = gaitCurve(g);
    if (pts.length) {
      const poly = g.type === "polyline";
      t.push({
        type: "scatter", mode: poly ? "lines+markers" : "lines",
        x: pts.map((p) => p[0]), y: pts.map((p) => p[1]),
        line: { color: "#ea580c", width: 3, shape: poly && g.interpolation === "spline" ? "spline" : "linear" },
        marker: { size: 7, color: "#ea580c" },
        name: "your gait", text: "your gait: " + (this.ctx.gaitLabel || gaitName(g)), hoverinfo: "text",
        meta: { kind: "gait" },
      });
      t.push({
        type: "scatter", mode: "markers", x: [pts[0][0]], y: [pts[0][1]], showlegend: false,
        marker: { size: 11, color: "#fff", line: { color: "#ea580c", width: 2.5 } },
        hovertemplate: "start s = 0<extra></extra>",
      });
      const a = arrowTrace(pts, "#ea580c", "direction");
      if (a) t.push(a);
    }
    return t;
  }

  async redraw() {
    if (!this.map || $("view-gaits").hidden) return;
    const { answer, comp } = this.map;
    const layout = mapLayout(answer, "Gaits over " + COMP_LABEL[comp] + " — " + this.ctx.modelLabel() + ", " +
      answer.frame.replace(/_/g, "-") + " frame");
    layout.dragmode = this.drawing ? false : "zoom";
    layout.legend = { orientation: "h", x: 0, y: -0.11, yanchor: "top", font: { size: 11 }, bgcolor: "rgba(255,255,255,0.9)" };
    layout.margin = { l: 60, r: 10, t: 40, b: 40 };
    layout.showlegend = true;
    const traces = mapTraces(answer, comp, { opacity: 0.85 }).concat(this.overlayTraces());
    await draw(this.plot, traces, layout);
    this.bindClicks();
  }

  async runDisplacement() {
    const g = this.formGait();
    if (g._error) {
      clearFieldErrors(this.scope());
      showFieldError(this.scope(), { field: "/gait/points", detail: g._error });
      return;
    }
    const req = this.ctx.base();
    req.gait = g;
    req.methods = ["exact", "bvi", "cbvi"];
    await this.dispJob.run("integrating", (signal) => call("POST", "/v1/displacement", req, signal),
      this.scope(), (ans) => this.renderDisplacement(req, ans));
  }

  renderDisplacement(req, ans) {
    this.disp = { request: req, answer: ans };
    $("disp-table").dataset.request = JSON.stringify(req);
    const body = $("disp-table").tBodies[0];
    body.replaceChildren();
    const row = (label, key, v) => {
      const tr = document.createElement("tr");
      tr.dataset.method = key;
      const th = document.createElement("td");
      th.textContent = label;
      tr.append(th);
      for (const c of ["x", "y", "theta"]) {
        const td = document.createElement("td");
        td.dataset.comp = c;
        td.dataset.value = String(v[c]);
        td.textContent = fmt(v[c], 7);
        tr.append(td);
      }
      body.append(tr);
    };
    row("exact", "exact", ans.exact);
    row("BVI", "bvi", ans.bvi);
    row("cBVI", "cbvi", ans.cbvi);
    row("BVI − exact", "error_bvi", ans.error.bvi);
    row("cBVI − exact", "error_cbvi", ans.error.cbvi);
  }

  async runOptimal() {
    this.wantOptimal = true;
    this.ctx.saveURL();
    const req = { model: this.ctx.model() };
    const b = num("og-bound");
    if (b !== undefined) req.bound = b;
    await this.ogJob.run("solving the PMP conditions", (signal) => call("POST", "/v1/optimal-gait", req, signal),
      this.scope(), (ans) => this.renderOptimal(req, ans));
  }

  async renderOptimal(req, ans) {
    this.og = { request: req, answer: ans };
    $("og-table").dataset.request = JSON.stringify(req);
    const body = $("og-table").tBodies[0];
    body.replaceChildren();
    ans.solutions.forEach((s, i) => {
      const tr = document.createElement("tr");
      tr.dataset.index = String(i);
      const cells = [
        s.direction,
        s.start === "corner" ? "corner " + fmt(s.phi1_0, 4) : fmt(s.phi1_0, 6),
        fmt(s.displacement.x, 7),
        s.arcs.map((a) => a.kind).join(", "),
        (s.best_circle ? fmt(s.best_circle.displacement.x, 4) : "–") + " / " + (s.best_square ? fmt(s.best_square.displacement.x, 4) : "–"),
      ];
      cells.forEach((c, k) => {
        const td = document.createElement("td");
        td.textContent = c;
        if (k === 2) { td.dataset.value = String(s.displacement.x); td.className = "og-x"; }
        if (k === 3) td.style.fontSize = "11px";
        tr.append(td);
      });
      const td = document.createElement("td");
      const btn = document.createElement("button");
      btn.type = "button";
      btn.textContent = "use";
      btn.setAttribute("aria-label", "use optimal gait " + (i + 1) + " as your gait");
      btn.addEventListener("click", () => {
        this.setDrawing(false);
        this.ctx.setGait(s.gait, "optimal", "PMP optimum " + (i + 1) + " (" + s.direction + "), X = " + fmt(s.displacement.x, 7));
        this.runDisplacement();
      });
      td.append(btn);
      tr.append(td);
      body.append(tr);
    });
    $("og-summary").textContent = ans.solutions.length + " solution(s), " + ans.failures.length +
      " reported failure(s) of the search" + (ans.bound === null ? " (no bound)." : " (bound " + ans.bound + ").");
    $("og-summary").dataset.solutions = String(ans.solutions.length);
    await this.redraw();
  }

  /* The map, and what a shared link showed: the gait's displacement and,
   * when they were asked for, the optimal gaits. */
  async activate() {
    this.fillForm(this.ctx.gait);
    if (this.stale) this.reset();
    const first = !this.disp;
    await this.loadMap();
    if (first && !this.disp && this.ctx.gait.type !== "polyline") this.runDisplacement();
    if (this.wantOptimal && !this.og) this.runOptimal();
  }

  urlState() {
    const o = {};
    if (this.wantOptimal) o.optimal = $("og-bound").value.trim() || "none";
    return Object.keys(o).length ? o : null;
  }

  restore(q) {
    const b = q.get("optimal");
    if (b) {
      this.wantOptimal = true;
      $("og-bound").value = b === "none" ? "" : b;
    }
  }

  /* The model or frame changed: earlier answers no longer apply. */
  reset() {
    this.og = null;
    this.disp = null;
    $("og-table").tBodies[0].replaceChildren();
    $("og-summary").textContent = "";
    $("disp-table").tBodies[0].replaceChildren();
  }

  async modelChanged() {
    this.reset();
    await this.loadMap();
    if (this.ctx.gait.type !== "polyline") this.runDisplacement();
    if (this.wantOptimal) this.runOptimal();
  }

  exportData() {
    return {
      map: this.map && { endpoint: "POST /v1/height-functions", request: this.map.request, answer: this.map.answer },
      displacement: this.disp && { endpoint: "POST /v1/displacement", request: this.disp.request, answer: this.disp.answer },
      optimal_gait: this.og && { endpoint: "POST /v1/optimal-gait", request: this.og.request, answer: this.og.answer },
      gait: this.ctx.gait,
    };
  }
}
