/* swimmer: the three links moving through one cycle of the current gait, in
 * the world frame.  POST /v1/displacement with "samples" and "frame":
 * "middle" gives, at each s, the shape (φ1, φ2) and the middle link's pose
 * g = (x, y, θ) reconstructed from ġ = g A(φ) φ̇; the other links follow
 * from the joint angles: the front link at θ + φ2 from the front joint, the
 * rear link at θ − φ1 behind the rear joint.  A slider scrubs s ∈ [0, 1);
 * Play animates at one cycle per five seconds.  Purcell's links are slender
 * rods; the perfect fluid's are ellipses of the model's aspect ratio. */
import { call } from "./api.js";
import { $, num, Job, draw, fmt } from "./util.js";
import { gaitName } from "./gaits.js";

const PERIOD_MS = 5000;
const LINK_COLORS = ["#2563eb", "#111827", "#dc2626"];

export class SwimmerView {
  constructor(ctx) {
    this.ctx = ctx;
    this.section = $("view-swimmer");
    this.plot = $("swim-plot");
    this.job = new Job(this.section);
    this.request = null;
    this.answer = null;
    this.frame = 0;
    this.playing = false;
    this.raf = 0;
    this.stale = true;
    $("swim-form").addEventListener("submit", (ev) => { ev.preventDefault(); this.run(); });
    $("swim-play").addEventListener("click", () => this.setPlaying(!this.playing));
    $("swim-s").addEventListener("input", () => { this.show(Number($("swim-s").value)); });
    ctx.onGait(() => { this.stale = true; $("swim-gait").textContent = ctx.gaitLabel || gaitName(ctx.gait); });
  }

  scope() { return [this.section, this.ctx.panel]; }

  async run() {
    this.setPlaying(false);
    this.ctx.saveURL();
    const g = this.ctx.gait;
    $("swim-gait").textContent = this.ctx.gaitLabel || gaitName(g);
    const samples = num("swim-samples");
    /* Samples are of the middle link's pose: the only frame whose β the
     * client knows (the identity), whatever frame the map shows. */
    const req = { model: this.ctx.model(), frame: "middle", gait: g, methods: ["exact"], samples };
    this.stale = false;
    await this.job.run("reconstructing the motion", (signal) => call("POST", "/v1/displacement", req, signal),
      this.scope(), (ans) => this.render(req, ans));
  }

  async render(req, ans) {
    this.request = req;
    this.answer = ans;
    this.links = this.ctx.links();
    this.alpha = this.ctx.modelType() === "perfect_fluid" ? this.ctx.aspectRatio() : 0;
    this.poses = ans.samples.map((p) => this.pose(p));
    /* A fixed view box over the whole cycle, so the picture does not jump. */
    let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
    for (const ps of this.poses) for (const seg of ps.segments) for (const q of seg) {
      x0 = Math.min(x0, q[0]); x1 = Math.max(x1, q[0]); y0 = Math.min(y0, q[1]); y1 = Math.max(y1, q[1]);
    }
    const pad = 0.15 * Math.max(x1 - x0, y1 - y0);
    this.box = [x0 - pad, x1 + pad, y0 - pad, y1 + pad];
    const n = ans.samples.length;
    const slider = $("swim-s");
    slider.max = String(n - 2);
    slider.disabled = false;
    $("swim-play").disabled = false;
    await this.show(0);
  }

  /* Link end points in the world frame for one sample. */
  pose(p) {
    const [Lr, Lm, Lf] = this.links;
    const e = (a) => [Math.cos(a), Math.sin(a)];
    const add = (u, v, k) => [u[0] + k * v[0], u[1] + k * v[1]];
    const c = [p.x, p.y];
    const em = e(p.theta);
    const rearJoint = add(c, em, -Lm / 2), frontJoint = add(c, em, Lm / 2);
    const front = [frontJoint, add(frontJoint, e(p.theta + p.phi2), Lf)];
    const rear = [add(rearJoint, e(p.theta - p.phi1), -Lr), rearJoint];
    return { sample: p, segments: [rear, [rearJoint, frontJoint], front], angles: [p.theta - p.phi1, p.theta, p.theta + p.phi2] };
  }

  /* The outline of a link: a rod (two points) or an ellipse of semi-axes
   * L/2 and alpha L/2 about the link's centre. */
  outline(seg, angle) {
    if (!this.alpha) return seg;
    const cx = (seg[0][0] + seg[1][0]) / 2, cy = (seg[0][1] + seg[1][1]) / 2;
    const a = Math.hypot(seg[1][0] - seg[0][0], seg[1][1] - seg[0][1]) / 2, b = this.alpha * a;
    const pts = [];
    for (let i = 0; i <= 40; i++) {
      const t = (2 * Math.PI * i) / 40;
      const u = a * Math.cos(t), v = b * Math.sin(t);
      pts.push([cx + Math.cos(angle) * u - Math.sin(angle) * v, cy + Math.sin(angle) * u + Math.cos(angle) * v]);
    }
    return pts;
  }

  async show(k) {
    if (!this.poses) return;
    const n = this.poses.length;
    k = Math.max(0, Math.min(n - 2, k));
    this.frame = k;
    const ps = this.poses[k];
    const s = ps.sample;
    $("swim-s").value = String(k);
    $("swim-s-out").textContent = s.s.toFixed(3);
    $("swim-pose").textContent = "x = " + fmt(s.x, 4) + ", y = " + fmt(s.y, 4) + ", θ = " + fmt(s.theta, 4) +
      "  (φ1 = " + fmt(s.phi1, 3) + ", φ2 = " + fmt(s.phi2, 3) + ")";
    const traces = [];
    const ghost = this.poses[0];
    ghost.segments.forEach((seg, i) => {
      const o = this.outline(seg, ghost.angles[i]);
      traces.push({
        type: "scatter", mode: "lines", x: o.map((q) => q[0]), y: o.map((q) => q[1]), hoverinfo: "skip",
        line: { color: "#cbd5e1", width: this.alpha ? 1.5 : 6 }, name: "pose at s = 0", legendgroup: "ghost", showlegend: i === 0,
      });
    });
    const all = this.poses.map((p) => p.sample);
    traces.push({
      type: "scatter", mode: "lines", x: all.map((q) => q.x), y: all.map((q) => q.y), hoverinfo: "skip",
      line: { color: "#94a3b8", width: 1.2, dash: "dot" }, name: "middle-link path over the cycle",
    });
    const done = all.slice(0, k + 1);
    traces.push({
      type: "scatter", mode: "lines", x: done.map((q) => q.x), y: done.map((q) => q.y),
      line: { color: "#f59e0b", width: 2.5 }, name: "trajectory so far", hoverinfo: "skip",
    });
    const names = ["rear link", "middle link", "front link"];
    ps.segments.forEach((seg, i) => {
      const o = this.outline(seg, ps.angles[i]);
      traces.push({
        type: "scatter", mode: "lines", x: o.map((q) => q[0]), y: o.map((q) => q[1]),
        fill: this.alpha ? "toself" : "none", fillcolor: LINK_COLORS[i] + "55",
        line: { color: LINK_COLORS[i], width: this.alpha ? 2 : 7 }, name: names[i], hoverinfo: "name",
        meta: { kind: "link", index: i },
      });
    });
    const joints = [ps.segments[0][1], ps.segments[2][0]];
    traces.push({
      type: "scatter", mode: "markers", x: joints.map((q) => q[0]), y: joints.map((q) => q[1]),
      marker: { size: 9, color: "#fff", line: { color: "#111827", width: 2 } }, name: "joints", hoverinfo: "skip", showlegend: false,
    });
    const [x0, x1, y0, y1] = this.box;
    await draw(this.plot, traces, {
      title: { text: "Swimmer in the world frame — " + this.ctx.modelLabel() + "; net x per cycle = " + fmt(this.answer.exact.x, 6), font: { size: 15 } },
      xaxis: { title: { text: "x (link lengths)" }, range: [x0, x1], zeroline: false },
      yaxis: { title: { text: "y (link lengths)" }, range: [y0, y1], scaleanchor: "x", scaleratio: 1, zeroline: false },
      showlegend: true,
      legend: { orientation: "h", x: 0, y: -0.15 },
      uirevision: "swimmer",
    });
    this.plot.dataset.frame = String(k);
  }

  setPlaying(on) {
    this.playing = on && !!this.poses;
    $("swim-play").setAttribute("aria-pressed", this.playing ? "true" : "false");
    $("swim-play").textContent = this.playing ? "Pause" : "Play";
    cancelAnimationFrame(this.raf);
    if (!this.playing) return;
    let last = performance.now();
    let busy = false;
    const gen = (this.gen = (this.gen || 0) + 1);
    const step = async (now) => {
      if (!this.playing || gen !== this.gen) return;
      const n = this.poses.length - 1;
      const adv = Math.floor(((now - last) / PERIOD_MS) * n);
      if (adv >= 1 && !busy) {
        last = now;
        busy = true;
        await this.show((this.frame + adv) % n);
        busy = false;
      }
      this.raf = requestAnimationFrame(step);
    };
    this.raf = requestAnimationFrame(step);
  }

  activate() { if (this.stale || !this.answer) this.run(); }
  modelChanged() { this.run(); }
  exportData() { return { endpoint: "POST /v1/displacement", request: this.request, answer: this.answer }; }
  urlState() { return $("swim-samples").value !== $("swim-samples").defaultValue ? { samples: $("swim-samples").value } : null; }
  restore(q) { if (q.get("samples")) $("swim-samples").value = q.get("samples"); }
}
