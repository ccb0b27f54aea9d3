/* app: the dashboard's shell.  The model panel (preset or parameters, body
 * frame and its region), the four views as tabs, the current gait shared by
 * the views, the page state in the URL hash (view, model, frame, frame
 * options, component, gait) so a link reproduces a figure, and the export
 * buttons.  Every number shown comes from the daemon's /v1 endpoints. */
import { call, onKeyChange, forgetKey } from "./api.js";
import { $, num, setIf, downloadJSON, downloadPlot } from "./util.js";
import { HeightView } from "./height.js";
import { GaitsView } from "./gaits.js";
import { SweepView } from "./sweep.js";
import { SwimmerView } from "./swimmer.js";

const VIEWS = ["height", "gaits", "sweep", "swimmer"];
const panel = document.querySelector(".panel");

/* Errors the page itself raises (not problems from the daemon) are logged
 * so the browser tests, which require a clean console, see them. */
window.addEventListener("unhandledrejection", (ev) => console.error("unhandled:", ev.reason));

const ctx = {
  panel,
  models: null,
  view: "height",
  gait: { type: "circle", amplitude: 1, center: [0, 0], phase: Math.PI / 4, direction: "ccw" },
  gaitSource: "default",
  gaitLabel: "",
  listeners: [],

  model() {
    const preset = $("m-preset").value;
    if (preset !== "custom") return { preset };
    const type = $("m-type").value;
    const m = { type, links: [num("m-link-0"), num("m-link-1"), num("m-link-2")].map((v) => (v === undefined ? 1 : v)) };
    if (type === "purcell") {
      setIf(m, "drag_ratio", num("m-drag-ratio"));
      setIf(m, "drag_coefficient", num("m-drag-coefficient"));
    } else {
      setIf(m, "aspect_ratio", num("m-aspect"));
      setIf(m, "fluid_density", num("m-rho-f"));
      setIf(m, "body_density", num("m-rho-b"));
    }
    return m;
  },
  modelType() {
    const p = $("m-preset").value;
    return p === "custom" ? $("m-type").value : p.startsWith("perfect_fluid") ? "perfect_fluid" : "purcell";
  },
  modelLabel() {
    const p = $("m-preset");
    return p.value === "custom" ? "custom " + $("m-type").value : p.options[p.selectedIndex].text;
  },
  /* Link lengths [rear, middle, front] of the chosen model. */
  links() {
    const p = $("m-preset").value;
    if (p === "custom") return [num("m-link-0"), num("m-link-1"), num("m-link-2")].map((v) => (typeof v === "number" ? v : 1));
    const pr = ctx.models && ctx.models.presets.find((x) => x.preset === p);
    return pr ? pr.links : [1, 1, 1];
  },
  aspectRatio() {
    const p = $("m-preset").value;
    if (p === "custom") { const a = num("m-aspect"); return typeof a === "number" ? a : 0.2; }
    const pr = ctx.models && ctx.models.presets.find((x) => x.preset === p);
    return pr && pr.aspect_ratio ? pr.aspect_ratio : 0.2;
  },
  frame() { return $("frame").value; },
  frameOptions() {
    if (ctx.frame() !== "minimum_perturbation") return undefined;
    const fo = {};
    const r1 = [num("fo-r1-lo"), num("fo-r1-hi")], r2 = [num("fo-r2-lo"), num("fo-r2-hi")];
    if (r1[0] !== undefined || r1[1] !== undefined || r2[0] !== undefined || r2[1] !== undefined) {
      const d = ctx.modelType() === "purcell" ? 2.5 : 3;
      fo.region = {
        phi1: [r1[0] === undefined ? -d : r1[0], r1[1] === undefined ? d : r1[1]],
        phi2: [r2[0] === undefined ? -d : r2[0], r2[1] === undefined ? d : r2[1]],
      };
    }
    setIf(fo, "grid", num("fo-grid"));
    return Object.keys(fo).length ? fo : undefined;
  },
  /* model, frame and frame_options, as every endpoint takes them. */
  base() {
    const b = { model: ctx.model(), frame: ctx.frame() };
    return setIf(b, "frame_options", ctx.frameOptions());
  },
  frameLabel() {
    const f = $("frame");
    return f.options[f.selectedIndex].text;
  },
  /* A new current gait; `label` names where it came from (e.g. a PMP
   * solution), shown instead of its shape. */
  setGait(g, source, label) {
    ctx.gait = g;
    ctx.gaitSource = source || "form";
    ctx.gaitLabel = label || "";
    ctx.listeners.forEach((f) => f(g));
    saveURL();
  },
  onGait(f) { ctx.listeners.push(f); },
  showView,
  saveURL,
};

/* ---- model panel ---- */

function updatePanel() {
  const custom = $("m-preset").value === "custom";
  $("m-custom").hidden = !custom;
  const type = ctx.modelType();
  document.querySelectorAll("[data-for-type]").forEach((e) => { e.hidden = e.dataset.forType !== type; });
  $("frame-options").hidden = ctx.frame() !== "minimum_perturbation";
  const d = type === "purcell" ? 2.5 : 3;
  for (const id of ["fo-r1-lo", "fo-r2-lo"]) $(id).placeholder = String(-d);
  for (const id of ["fo-r1-hi", "fo-r2-hi"]) $(id).placeholder = String(d);
}

function modelChanged() {
  updatePanel();
  saveURL();
  views[ctx.view].modelChanged();
  for (const v of VIEWS) if (v !== ctx.view) views[v].stale = true;
}

for (const id of ["m-preset", "m-type", "frame"]) $(id).addEventListener("change", modelChanged);
for (const id of ["m-link-0", "m-link-1", "m-link-2", "m-drag-ratio", "m-drag-coefficient",
                  "m-aspect", "m-rho-f", "m-rho-b", "fo-r1-lo", "fo-r1-hi", "fo-r2-lo", "fo-r2-hi", "fo-grid"])
  $(id).addEventListener("change", modelChanged);

onKeyChange((has) => { $("key-status").hidden = !has; });
$("key-forget").addEventListener("click", () => forgetKey());

/* ---- views and tabs ---- */

const views = {
  height: new HeightView(ctx),
  gaits: new GaitsView(ctx),
  sweep: new SweepView(ctx),
  swimmer: new SwimmerView(ctx),
};
ctx.views = views;
/* For the browser tests and the curious: the page's state and request builders. */
window.gaitdDashboard = ctx;

function showView(name, opts = {}) {
  if (!VIEWS.includes(name)) name = "height";
  ctx.view = name;
  for (const v of VIEWS) {
    const on = v === name;
    $("view-" + v).hidden = !on;
    const tab = $("tab-" + v);
    tab.setAttribute("aria-selected", on ? "true" : "false");
    tab.tabIndex = on ? 0 : -1;
  }
  saveURL();
  views[name].activate(opts);
}

const tabs = [...document.querySelectorAll("[role=tab]")];
tabs.forEach((t, i) => {
  t.addEventListener("click", () => showView(t.dataset.view));
  t.addEventListener("keydown", (ev) => {
    const k = ev.key === "ArrowRight" ? 1 : ev.key === "ArrowLeft" ? -1 : 0;
    if (!k) return;
    const next = tabs[(i + k + tabs.length) % tabs.length];
    next.focus();
    showView(next.dataset.view);
  });
});

/* ---- exports ---- */

document.addEventListener("click", (ev) => {
  const b = ev.target.closest("[data-export]");
  if (!b) return;
  const fmt = b.dataset.export;
  const stem = "gaitd-" + (b.dataset.view || b.dataset.plot.replace("-plot", "")) + "-" + ($("m-preset").value);
  if (fmt === "json") downloadJSON(stem, views[b.dataset.view].exportData());
  else downloadPlot($(b.dataset.plot), fmt, stem);
});

/* ---- URL state ---- */

let restoring = false;

function saveURL() {
  if (restoring) return;
  const q = new URLSearchParams();
  q.set("view", ctx.view);
  const m = ctx.model();
  q.set("model", m.preset ? m.preset : JSON.stringify(m));
  q.set("frame", ctx.frame());
  const fo = ctx.frameOptions();
  if (fo) q.set("frame_options", JSON.stringify(fo));
  for (const v of VIEWS) {
    const s = views[v] && views[v].urlState ? views[v].urlState() : null;
    if (s) for (const [k, val] of Object.entries(s)) q.set(k, val);
  }
  q.set("gait", JSON.stringify(ctx.gait));
  history.replaceState(null, "", "#" + q.toString());
}

function restoreURL() {
  const q = new URLSearchParams(location.hash.slice(1));
  restoring = true;
  try {
    const model = q.get("model");
    if (model) {
      if (model.startsWith("{")) {
        const m = JSON.parse(model);
        $("m-preset").value = "custom";
        if (m.type) $("m-type").value = m.type;
        (m.links || []).forEach((v, i) => { $("m-link-" + i).value = v; });
        const ids = { drag_ratio: "m-drag-ratio", drag_coefficient: "m-drag-coefficient", aspect_ratio: "m-aspect",
                      fluid_density: "m-rho-f", body_density: "m-rho-b" };
        for (const [k, id] of Object.entries(ids)) if (m[k] !== undefined) $(id).value = m[k];
      } else if ([...$("m-preset").options].some((o) => o.value === model)) {
        $("m-preset").value = model;
      }
    }
    const frame = q.get("frame");
    if (frame && [...$("frame").options].some((o) => o.value === frame)) $("frame").value = frame;
    const fo = q.get("frame_options");
    if (fo) {
      const o = JSON.parse(fo);
      if (o.region) {
        [$("fo-r1-lo").value, $("fo-r1-hi").value] = o.region.phi1;
        [$("fo-r2-lo").value, $("fo-r2-hi").value] = o.region.phi2;
      }
      if (o.grid) $("fo-grid").value = o.grid;
    }
    for (const v of VIEWS) if (views[v].restore) views[v].restore(q);
    const g = q.get("gait");
    if (g) ctx.gait = JSON.parse(g);
  } catch (e) {
    console.warn("ignoring a malformed URL state:", e.message);
  } finally {
    restoring = false;
  }
  updatePanel();
  ctx.listeners.forEach((f) => f(ctx.gait));
  return q.get("view") || "height";
}

/* ---- start ---- */

async function start() {
  const view = restoreURL();
  try {
    ctx.models = await call("GET", "/v1/models");
    document.body.dataset.modelsReady = "1";
  } catch (e) {
    const pe = $("panel-error");
    pe.textContent = (e.problem ? e.problem.title + ": " + e.problem.detail : String(e));
    document.body.dataset.modelsReady = "error";
  }
  showView(view, { auto: true });
}

start();
