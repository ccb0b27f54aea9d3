/* util: small helpers shared by the views: reading number inputs, showing a
 * request's progress and its problem (title, detail, and the message next to
 * the input whose data-field names the problem's JSON pointer), plot export,
 * and the signals the browser tests wait on (data-state on a view,
 * data-renders on a plot). */

export const $ = (id) => document.getElementById(id);

/* The number in an input, or undefined when blank.  A value that is not a
 * number is sent as typed so the daemon's own validation names the field. */
export function num(id) {
  const v = $(id).value.trim();
  if (v === "") return undefined;
  const x = Number(v.replace("π", String(Math.PI)));
  return Number.isFinite(x) ? x : v;
}

export function setIf(obj, key, value) {
  if (value !== undefined) obj[key] = value;
  return obj;
}

export const fmt = (x, d = 6) => (typeof x === "number" ? (Math.abs(x) < 1e-13 ? "0" : x.toPrecision(d)) : "–");

/* ---- form state for the URL ---- */

/* The inputs among `ids` whose value differs from the page's default, as
 * {id: value} (a link carries only what was changed). */
export function formState(ids) {
  const o = {};
  for (const id of ids) {
    const e = $(id);
    if (e.type === "checkbox") {
      if (e.checked !== e.defaultChecked) o[id] = e.checked;
    } else if (e.tagName === "SELECT") {
      const d = [...e.options].find((x) => x.defaultSelected) || e.options[0];
      if (e.value !== d.value) o[id] = e.value;
    } else if (e.value !== e.defaultValue) {
      o[id] = e.value;
    }
  }
  return o;
}

export function applyFormState(ids, text) {
  if (!text) return;
  const o = JSON.parse(text);
  for (const id of ids) {
    if (!(id in o)) continue;
    const e = $(id);
    if (e.type === "checkbox") e.checked = !!o[id];
    else e.value = String(o[id]);
  }
}

/* ---- errors next to fields ---- */

export function clearFieldErrors(scope) {
  for (const root of scope) {
    root.querySelectorAll("[aria-invalid=true]").forEach((e) => e.removeAttribute("aria-invalid"));
    root.querySelectorAll(".field-error.generated").forEach((e) => e.remove());
  }
  const pe = $("panel-error");
  if (scope.includes(document.querySelector(".panel"))) pe.textContent = "";
}

/* The element of `scope` whose data-field is the pointer or its nearest
 * ancestor ("/model/links/3" falls back to "/model/links", then "/model"). */
function fieldElement(scope, pointer) {
  let p = pointer;
  while (p) {
    for (const root of scope) {
      const el = root.querySelector('[data-field="' + CSS.escape(p) + '"]');
      if (el && !el.closest("[hidden]")) return el;
    }
    const cut = p.lastIndexOf("/");
    if (cut <= 0) break;
    p = p.slice(0, cut);
  }
  return null;
}

export function showFieldError(scope, problem) {
  if (!problem.field) return null;
  const el = fieldElement(scope, problem.field);
  if (!el) return null;
  el.setAttribute("aria-invalid", "true");
  const msg = document.createElement("p");
  msg.className = "field-error generated";
  msg.setAttribute("role", "alert");
  msg.dataset.fieldFor = problem.field;
  msg.textContent = problem.detail || problem.title;
  const holder = el.closest(".field") || el;
  holder.appendChild(msg);
  return msg;
}

/* ---- a view's request life cycle ---- */

export class Job {
  /* `section` gets data-state (idle, busy, ready, error); its first .status
   * and .problem elements show progress and problems. */
  constructor(section) {
    this.section = section;
    this.status = section.querySelector(".status");
    this.problemBox = section.querySelector(".problem");
    this.ctl = null;
    this.timer = null;
  }

  /* Run fetch(signal) with a spinner and the elapsed time, then
   * render(answer); data-state turns "ready" only once render is done.  A
   * newer run aborts the older one.  Problems go to the view's box and next
   * to their field; a failure of the page itself is logged as an error. */
  async run(label, fetch, scope, render) {
    if (this.ctl) this.ctl.abort();
    const ctl = (this.ctl = new AbortController());
    const t0 = performance.now();
    this.problemBox.hidden = true;
    clearFieldErrors(scope);
    this.section.dataset.state = "busy";
    this.status.classList.add("busy");
    const tick = () => {
      this.status.textContent = label + " … " + ((performance.now() - t0) / 1000).toFixed(1) + " s";
    };
    tick();
    clearInterval(this.timer);
    this.timer = setInterval(tick, 100);
    try {
      const out = await fetch(ctl.signal);
      if (ctl.signal.aborted) return undefined;
      if (render) await render(out);
      if (ctl.signal.aborted) return undefined;
      this.finish("done in " + ((performance.now() - t0) / 1000).toFixed(2) + " s", "ready");
      return out;
    } catch (e) {
      if (e.name === "AbortError" || ctl.signal.aborted) return undefined;
      const problem = e.problem || { title: "Error in the page", detail: String(e && e.message) };
      this.showProblem(problem, scope);
      this.finish("failed", "error");
      if (!e.problem) console.error(e);
      return undefined;
    } finally {
      if (this.ctl === ctl) this.ctl = null;
    }
  }

  finish(text, state) {
    clearInterval(this.timer);
    this.status.classList.remove("busy");
    this.status.textContent = text;
    this.section.dataset.state = state;
  }

  showProblem(problem, scope) {
    const box = this.problemBox;
    box.replaceChildren();
    const t = document.createElement("strong");
    t.textContent = problem.title || "Error";
    const d = document.createElement("span");
    d.textContent = problem.detail || "";
    box.append(t, d);
    if (problem.field) {
      const f = document.createElement("span");
      f.className = "hint";
      f.textContent = " (field " + problem.field + ")";
      box.append(f);
    }
    box.hidden = false;
    box.dataset.problemField = problem.field || "";
    showFieldError(scope, problem);
  }
}

/* ---- plots ---- */

const PLOT_CONFIG = {
  responsive: true,
  displaylogo: false,
  modeBarButtonsToRemove: ["select2d", "lasso2d"],
  toImageButtonOptions: { format: "png", scale: 2 },
};

/* Plotly.react, then mark the plot as rendered (data-renders counts). */
export async function draw(div, traces, layout) {
  const base = {
    margin: { l: 64, r: 24, t: 40, b: 56 },
    font: { family: "system-ui, DejaVu Sans, sans-serif", size: 13, color: "#1b2330" },
    paper_bgcolor: "#ffffff",
    plot_bgcolor: "#ffffff",
    legend: { bgcolor: "rgba(255,255,255,0.85)", bordercolor: "#d8dde4", borderwidth: 1 },
    /* Vertical, at the right edge: clear of the title. */
    modebar: { orientation: "v" },
  };
  const full = Object.assign(base, layout);
  /* Titles on the left, clear of the mode bar on the right. */
  if (full.title) full.title = Object.assign({ x: 0.01, xanchor: "left", xref: "paper" }, full.title);
  await Plotly.react(div, traces, full, PLOT_CONFIG);
  div.dataset.renders = String(Number(div.dataset.renders || 0) + 1);
}

export function downloadJSON(name, obj) {
  const blob = new Blob([JSON.stringify(obj, null, 2)], { type: "application/json" });
  const a = document.createElement("a");
  a.href = URL.createObjectURL(blob);
  a.download = name + ".json";
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}

export function downloadPlot(div, format, name) {
  if (!div.data) return;
  Plotly.downloadImage(div, { format, filename: name, width: 1200, height: 900, scale: 1 });
}

/* ---- gait geometry (for drawing only; displacements come from the daemon) ---- */

export function gaitCurve(g, n = 240) {
  const c = g.center || [0, 0];
  const sgn = g.direction === "cw" ? -1 : 1;
  const pts = [];
  if (g.type === "circle" || g.type === "ellipse") {
    const r1 = g.type === "circle" ? g.amplitude : g.radii[0];
    const r2 = g.type === "circle" ? g.amplitude : g.radii[1];
    const rot = g.rotation || 0;
    const ph = g.phase === undefined ? 0 : g.phase;
    for (let i = 0; i <= n; i++) {
      const t = ph + sgn * 2 * Math.PI * (i / n);
      const u = r1 * Math.cos(t), v = r2 * Math.sin(t);
      pts.push([c[0] + Math.cos(rot) * u - Math.sin(rot) * v, c[1] + Math.sin(rot) * u + Math.cos(rot) * v]);
    }
  } else if (g.type === "square") {
    const a = g.half_width;
    let corners = [[a, a], [-a, a], [-a, -a], [a, -a]];
    if (sgn < 0) corners = [corners[0], corners[3], corners[2], corners[1]];
    for (const k of [0, 1, 2, 3, 0]) pts.push([c[0] + corners[k][0], c[1] + corners[k][1]]);
  } else if (g.type === "polyline") {
    for (const p of g.points) pts.push(p);
    if (g.points.length) pts.push(g.points[0]);
  }
  return pts;
}

/* Arrowheads along a closed curve, showing its direction. */
export function arrowTrace(pts, color, name) {
  const x = [], y = [], size = [];
  const n = pts.length - 1;
  if (n < 2) return null;
  for (const f of [0.125, 0.375, 0.625, 0.875]) {
    const i = Math.max(1, Math.round(f * n));
    x.push(pts[i - 1][0], pts[i][0], null);
    y.push(pts[i - 1][1], pts[i][1], null);
    size.push(0, 13, 0);
  }
  return {
    type: "scatter", mode: "markers", x, y, name, showlegend: false, hoverinfo: "skip",
    marker: { symbol: "arrow", angleref: "previous", size, color },
  };
}
