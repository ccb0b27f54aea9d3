/* height: the height-functions view (the paper's Figs. 6 and 7).  One
 * component of DA on a grid from POST /v1/height-functions as a heat map
 * with a diverging colour scale centred on zero, its zero-level curves
 * (closed loops solid, with ∬H on hover; open curves dashed) and the
 * junctions (saddles of H on the zero set).  The same traces are the
 * background of the gaits view (mapTraces). */
import { call } from "./api.js";
import { $, num, setIf, Job, draw, fmt, formState, applyFormState } from "./util.js";

const FORM_IDS = ["h-comp", "h-g1-from", "h-g1-to", "h-g1-count", "h-g2-from", "h-g2-to", "h-g2-count", "h-jtol", "h-zero"];

export const COMP_LABEL = { x: "H_x", y: "H_y", theta: "H_θ" };
const COMP_UNIT = { x: "link lengths / rad²", y: "link lengths / rad²", theta: "rad / rad²" };

/* Heat map, zero-level curves and junction markers of one answer. */
export function mapTraces(ans, comp, opts = {}) {
  const z = ans.height[comp];
  let zmax = 0;
  for (const row of z) for (const v of row) if (Math.abs(v) > zmax) zmax = Math.abs(v);
  const label = COMP_LABEL[comp];
  const traces = [{
    type: "heatmap", x: ans.phi1, y: ans.phi2, z,
    name: label, zmid: 0, zmin: -zmax, zmax: zmax,
    colorscale: "RdBu", reversescale: false, zsmooth: "best",
    colorbar: { title: { text: label + "<br>(" + COMP_UNIT[comp] + ")", side: "right" }, thickness: 14, len: 0.9 },
    hovertemplate: "φ1 = %{x:.4f} rad<br>φ2 = %{y:.4f} rad<br>" + label + " = %{z:.5g}<extra></extra>",
    opacity: opts.opacity === undefined ? 1 : opts.opacity,
    meta: { kind: "height", component: comp },
  }];
  const zl = ans.zero_level && ans.zero_level[comp];
  if (zl) {
    let firstLoop = true, firstOpen = true;
    for (const c of zl.curves) {
      const pts = c.closed ? c.points.concat([c.points[0]]) : c.points;
      const x = pts.map((p) => p[0]), y = pts.map((p) => p[1]);
      if (c.closed) {
        const txt = "closed zero-level loop<br>∬" + label + " dφ1 dφ2 = " + fmt(c.integral, 6);
        traces.push({
          type: "scatter", mode: "lines", x, y, fill: "toself", fillcolor: "rgba(0,0,0,0)",
          hoveron: "fills+points", text: txt, hoverinfo: "text",
          hovertemplate: txt + "<extra></extra>",
          line: { color: "#111827", width: 2.5 },
          name: "zero-level loop", legendgroup: "loop", showlegend: firstLoop,
          meta: { kind: "loop", integral: c.integral },
        });
        firstLoop = false;
      } else {
        traces.push({
          type: "scatter", mode: "lines", x, y, hoverinfo: "skip",
          line: { color: "#374151", width: 1.5, dash: "dash" },
          name: "open zero-level curve", legendgroup: "open", showlegend: firstOpen,
          meta: { kind: "open" },
        });
        firstOpen = false;
      }
    }
    if (zl.junctions.length) {
      traces.push({
        type: "scatter", mode: "markers",
        x: zl.junctions.map((j) => j.phi[0]), y: zl.junctions.map((j) => j.phi[1]),
        customdata: zl.junctions.map((j) => [j.value, j.hessian_eigenvalues[0], j.hessian_eigenvalues[1]]),
        marker: { symbol: "x-thin-open", size: 14, line: { width: 3, color: "#a21caf" }, color: "#a21caf" },
        name: "junction",
        hovertemplate: "junction at (%{x:.4f}, %{y:.4f})<br>" + label +
          " = %{customdata[0]:.3g}<br>Hessian eigenvalues %{customdata[1]:.3g}, %{customdata[2]:.3g}<extra></extra>",
        meta: { kind: "junctions" },
      });
    }
  }
  return traces;
}

export function mapLayout(ans, title) {
  return {
    title: { text: title, font: { size: 15 } },
    xaxis: { title: { text: "φ1 (rad)" }, range: [ans.phi1[0], ans.phi1[ans.phi1.length - 1]], constrain: "domain", zeroline: false },
    yaxis: { title: { text: "φ2 (rad)" }, range: [ans.phi2[0], ans.phi2[ans.phi2.length - 1]], scaleanchor: "x", scaleratio: 1, constrain: "domain", zeroline: false },
    legend: { orientation: "h", x: 0, y: -0.13, yanchor: "top", bgcolor: "rgba(255,255,255,0.9)" },
    hovermode: "closest",
  };
}

export class HeightView {
  constructor(ctx) {
    this.ctx = ctx;
    this.section = $("view-height");
    this.plot = $("height-plot");
    this.job = new Job(this.section);
    this.request = null;
    this.answer = null;
    this.stale = true;
    $("height-form").addEventListener("submit", (ev) => { ev.preventDefault(); this.run(); });
    $("h-comp").addEventListener("change", () => this.run());
  }

  component() { return $("h-comp").value; }

  axis(p) {
    const a = {};
    setIf(a, "from", num("h-" + p + "-from"));
    setIf(a, "to", num("h-" + p + "-to"));
    setIf(a, "count", num("h-" + p + "-count"));
    return a;
  }

  /* The request for component comp (the gaits view asks for H_x through it too). */
  buildRequest(comp) {
    const r = this.ctx.base();
    const g1 = this.axis("g1"), g2 = this.axis("g2");
    if (Object.keys(g1).length || Object.keys(g2).length) {
      r.grid = {};
      if (Object.keys(g1).length) r.grid.phi1 = g1;
      if (Object.keys(g2).length) r.grid.phi2 = g2;
    }
    r.components = [comp || this.component()];
    r.zero_level = $("h-zero").checked;
    setIf(r, "junction_tolerance", num("h-jtol"));
    return r;
  }

  scope() { return [this.section, this.ctx.panel]; }

  async run() {
    this.ctx.saveURL();
    const req = this.buildRequest();
    this.stale = false;
    await this.job.run("computing " + COMP_LABEL[req.components[0]], (signal) =>
      call("POST", "/v1/height-functions", req, signal), this.scope(), (ans) => this.render(req, ans));
  }

  async render(req, ans) {
    this.request = req;
    this.answer = ans;
    const comp = req.components[0];
    const title = COMP_LABEL[comp] + " — " + this.ctx.modelLabel() + ", " + ans.frame.replace(/_/g, "-") + " frame";
    await draw(this.plot, mapTraces(ans, comp), mapLayout(ans, title));
    const zl = ans.zero_level && ans.zero_level[comp];
    const s = $("height-summary");
    if (zl) {
      const loops = zl.curves.filter((c) => c.closed);
      s.dataset.loops = String(loops.length);
      s.dataset.open = String(zl.curves.length - loops.length);
      s.dataset.junctions = String(zl.junctions.length);
      s.textContent = "Grid " + ans.phi1.length + " × " + ans.phi2.length + "; " + loops.length +
        " closed zero-level loop" + (loops.length === 1 ? "" : "s") +
        (loops.length ? " (∬" + COMP_LABEL[comp] + " = " + loops.map((c) => fmt(c.integral, 4)).join(", ") + ")" : "") +
        ", " + (zl.curves.length - loops.length) + " open curve(s), " + zl.junctions.length +
        " junction(s) at |H| ≤ " + fmt(ans.tolerances.junction_abs[comp], 3) + ".";
    } else {
      s.textContent = "Grid " + ans.phi1.length + " × " + ans.phi2.length + ".";
      delete s.dataset.loops;
      delete s.dataset.junctions;
    }
  }

  activate() { if (this.stale || !this.answer) this.run(); }
  modelChanged() { this.run(); }
  exportData() { return { endpoint: "POST /v1/height-functions", request: this.request, answer: this.answer }; }
  urlState() {
    const o = formState(FORM_IDS);
    return Object.keys(o).length ? { height: JSON.stringify(o) } : null;
  }
  restore(q) { applyFormState(FORM_IDS, q.get("height")); }
}
