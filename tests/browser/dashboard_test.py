#!/usr/bin/python3
"""Browser test of the dashboard: headless Debian Chromium driven by Debian's
python3-selenium (chromium-driver), against two real daemons that
tests/test_dashboard_browser.c started (one plain, one with --api-key).

Every wait is on a signal the page sets (data-state on a view or form,
data-renders on a plot, data-frame on the swimmer, data-* on the body); the
waits' timeouts only guard against a hang, they time nothing.  Numbers shown
by the page are compared with the daemon's own answers to the same requests
(sent here with urllib), exactly: the page must show what the API says.

usage: dashboard_test.py BASE_URL KEYED_BASE_URL API_KEY SCREENSHOT_DIR
Exit status 0 when every check passed; one line per check on stdout.
"""
import json
import os
import sys
import urllib.error
import urllib.parse
import urllib.request

from selenium import webdriver
from selenium.webdriver.chrome.options import Options
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import Select, WebDriverWait

HANG_GUARD_S = 120

failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what, flush=True)
    if not cond:
        failures.append(what)
    return cond


def api(base, method, path, body=None, key=None):
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(base + path, data=data, method=method)
    if body is not None:
        req.add_header("Content-Type", "application/json")
    if key:
        req.add_header("Authorization", "Bearer " + key)
    try:
        with urllib.request.urlopen(req, timeout=HANG_GUARD_S) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read())


def browser():
    o = Options()
    o.binary_location = "/usr/bin/chromium"
    for a in ("--headless=new", "--no-sandbox", "--disable-background-networking",
              "--disable-dev-shm-usage", "--disable-gpu", "--window-size=1280,800",
              "--force-device-scale-factor=1", "--no-first-run", "--disable-extensions",
              "--disable-component-update", "--disable-sync", "--metrics-recording-only"):
        o.add_argument(a)
    o.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    drv = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=o)
    # The page is meant to be readable at 1280 x 800: make that the viewport.
    drv.execute_cdp_cmd("Emulation.setDeviceMetricsOverride",
                        {"width": 1280, "height": 800, "deviceScaleFactor": 1, "mobile": False})
    return drv


def wait(drv, cond, what):
    try:
        return WebDriverWait(drv, HANG_GUARD_S, poll_frequency=0.05).until(lambda d: cond(d))
    except Exception as e:  # noqa: BLE001 - report and go on with the other checks
        check(False, "waiting for " + what + " (" + type(e).__name__ + ")")
        raise


def js(drv, script, *args):
    return drv.execute_script(script, *args)


def attr(drv, elem_id, name):
    return js(drv, "const e = document.getElementById(arguments[0]); return e ? e.getAttribute(arguments[1]) : null;",
              elem_id, name)


def console_errors(drv, allow=()):
    out = []
    for e in drv.get_log("browser"):
        if e.get("level") == "SEVERE" and not any(a in e.get("message", "") for a in allow):
            out.append(e["message"])
    return out


def set_value(drv, elem_id, value):
    el = drv.find_element(By.ID, elem_id)
    el.clear()
    if value != "":
        el.send_keys(str(value))
    js(drv, "arguments[0].dispatchEvent(new Event('change', {bubbles: true}))", el)


def renders(drv, plot_id):
    return int(attr(drv, plot_id, "data-renders") or 0)


def run_and_wait(drv, button_id, state_id, plot_id=None):
    """Click a button and wait until state_id's data-state is ready again
    (and, with plot_id, until that plot rendered once more)."""
    before = renders(drv, plot_id) if plot_id else 0
    drv.find_element(By.ID, button_id).click()
    wait(drv, lambda d: attr(d, state_id, "data-state") in ("ready", "error")
         and (not plot_id or renders(d, plot_id) > before), "#" + state_id + " after #" + button_id)
    return attr(drv, state_id, "data-state")


def tab(drv, name, state_id):
    drv.find_element(By.ID, "tab-" + name).click()
    wait(drv, lambda d: attr(d, state_id, "data-state") in ("ready", "error"), "view " + name)
    return check(attr(drv, state_id, "data-state") == "ready", "view " + name + " rendered without a problem")


def shot(drv, shots, name):
    path = os.path.join(shots, name + ".png")
    drv.save_screenshot(path)
    print("     screenshot " + path)


def try_models(drv):
    """Swagger UI's Try it out on GET /v1/models; the status shown."""
    op = [e for e in drv.find_elements(By.CSS_SELECTOR, ".opblock.opblock-get")
          if e.find_element(By.CSS_SELECTOR, ".opblock-summary-path").text.strip() == "/v1/models"][0]
    op.find_element(By.CSS_SELECTOR, ".opblock-summary").click()
    wait(drv, lambda d: op.find_elements(By.CSS_SELECTOR, ".try-out__btn"), "the Try it out button")
    op.find_element(By.CSS_SELECTOR, ".try-out__btn").click()
    wait(drv, lambda d: op.find_elements(By.CSS_SELECTOR, ".execute"), "the Execute button")
    op.find_element(By.CSS_SELECTOR, ".execute").click()
    wait(drv, lambda d: op.find_elements(By.CSS_SELECTOR, ".live-responses-table tbody .response-col_status"), "the live response")
    return op.find_element(By.CSS_SELECTOR, ".live-responses-table tbody .response-col_status").text.strip()


def geo_pixel(geo, p1, p2):
    """The pixel (from the plot element's top-left) of data point (p1, p2)
    in a geometry the page published (plotGeometry in gaits.js): linear axes,
    y counted from the top."""
    x, y = geo["x"], geo["y"]
    return (x["offset"] + (p1 - x["range"][0]) / (x["range"][1] - x["range"][0]) * x["length"],
            y["offset"] + (y["range"][1] - p2) / (y["range"][1] - y["range"][0]) * y["length"])


def geo_data(geo, px, py):
    """The data point at pixel (px, py) of the plot element: geo_pixel's inverse."""
    x, y = geo["x"], geo["y"]
    return (x["range"][0] + (px - x["offset"]) / x["length"] * (x["range"][1] - x["range"][0]),
            y["range"][1] - (py - y["offset"]) / y["length"] * (y["range"][1] - y["range"][0]))


def test_plain(drv, base, shots):
    drv.get(base + "/")
    path = urllib.parse.urlsplit(drv.current_url).path
    check(path == "/dashboard/", "GET / lands on /dashboard/ (" + path + ")")
    wait(drv, lambda d: js(d, "return document.body.dataset.modelsReady") in ("1", "error"), "the model catalogue")
    check(js(drv, "return document.body.dataset.modelsReady") == "1", "GET /v1/models from the page")
    wait(drv, lambda d: attr(d, "view-height", "data-state") in ("ready", "error"), "the first map")
    check(attr(drv, "view-height", "data-state") == "ready", "the default map rendered")
    check(not console_errors(drv), "no console errors on load: %s" % console_errors(drv))

    # 1. Purcell H_x in minimum-perturbation coordinates on +-4 (region and
    # grid), 41 x 31 nodes: one closed loop and four junctions (README).
    Select(drv.find_element(By.ID, "m-preset")).select_by_value("purcell")
    Select(drv.find_element(By.ID, "frame")).select_by_value("minimum_perturbation")
    for i, v in (("fo-r1-lo", -4), ("fo-r1-hi", 4), ("fo-r2-lo", -4), ("fo-r2-hi", 4)):
        set_value(drv, i, v)
    for i, v in (("h-g1-from", -4), ("h-g1-to", 4), ("h-g1-count", 41),
                 ("h-g2-from", -4), ("h-g2-to", 4), ("h-g2-count", 31)):
        set_value(drv, i, v)
    Select(drv.find_element(By.ID, "h-comp")).select_by_value("x")
    run_and_wait(drv, "h-run", "view-height", "height-plot")
    plot = json.loads(js(drv, """
        const gd = document.getElementById('height-plot');
        return JSON.stringify(gd.data.map(t => ({type: t.type, meta: t.meta, x: t.x, y: t.y, z: t.z})));"""))
    req = {"model": {"preset": "purcell"}, "frame": "minimum_perturbation",
           "frame_options": {"region": {"phi1": [-4, 4], "phi2": [-4, 4]}},
           "grid": {"phi1": {"from": -4, "to": 4, "count": 41}, "phi2": {"from": -4, "to": 4, "count": 31}},
           "components": ["x"], "zero_level": True}
    st, ans = api(base, "POST", "/v1/height-functions", req)
    check(st == 200, "POST /v1/height-functions answers 200")
    heat = [t for t in plot if t["type"] == "heatmap"][0]
    check(len(heat["z"]) == 31 and all(len(r) == 41 for r in heat["z"]),
          "the heat map has the 41 x 31 grid asked for (%d rows)" % len(heat["z"]))
    check(heat["x"] == ans["phi1"] and heat["y"] == ans["phi2"], "the map's axes are the API's phi1, phi2")
    check(heat["z"] == ans["height"]["x"], "the map's values equal the API's height.x exactly")
    loops = [t for t in plot if (t.get("meta") or {}).get("kind") == "loop"]
    junc = [t for t in plot if (t.get("meta") or {}).get("kind") == "junctions"]
    api_loops = [c for c in ans["zero_level"]["x"]["curves"] if c["closed"]]
    api_junc = ans["zero_level"]["x"]["junctions"]
    check(len(loops) == len(api_loops) == 1, "closed zero-level loops: page %d, API %d" % (len(loops), len(api_loops)))
    njunc = len(junc[0]["x"]) if junc else 0
    check(njunc == len(api_junc) == 4, "junctions: page %d, API %d" % (njunc, len(api_junc)))
    check([t["meta"]["integral"] for t in loops] == [c["integral"] for c in api_loops],
          "the loop's integral on hover is the API's")
    shot(drv, shots, "height")

    # A validation error is shown next to the field it names.  (Chromium
    # logs the 422 answer itself as a console error: the only one allowed.)
    errs = console_errors(drv)
    check(not errs, "no console errors while drawing the map: %s" % errs)
    set_value(drv, "h-g1-count", "many")
    run_and_wait(drv, "h-run", "view-height")
    box = drv.find_element(By.CSS_SELECTOR, "#view-height .problem")
    field = box.get_attribute("data-problem-field")
    check(attr(drv, "view-height", "data-state") == "error" and box.is_displayed() and field == "/grid/phi1/count",
          "a non-numeric node count shows the problem (field %r): %r" % (field, box.text))
    msg = js(drv, """const e = document.querySelector('.field-error[data-field-for="/grid/phi1/count"]');
                     return e ? [e.textContent, e.closest('.field').contains(document.getElementById('h-g1-count'))] : null;""")
    check(msg is not None and msg[1] and msg[0] in box.text and
          drv.find_element(By.ID, "h-g1-count").get_attribute("aria-invalid") == "true",
          "the detail is shown next to the φ1 nodes input: %r" % (msg,))
    set_value(drv, "h-g1-count", 41)
    run_and_wait(drv, "h-run", "view-height", "height-plot")
    check(not drv.find_elements(By.CSS_SELECTOR, ".field-error.generated"), "the error goes once the input is fixed")
    errs = console_errors(drv, allow=("/v1/height-functions - Failed to load resource: the server responded with a status of 422",))
    check(not errs, "no console errors but the 422 answer: %s" % errs)

    # 2. Optimal gait (no bound) and a polyline drawn by clicking.
    tab(drv, "gaits", "gait-map")
    # Opening the view computes the displacement of the form's gait, whose
    # table then pushes the optimal-gait form down: a click aimed at its
    # button before that can land on the table.  Click once it is drawn.
    wait(drv, lambda d: attr(d, "gait-form", "data-state") in ("ready", "error")
         and attr(d, "disp-table", "data-request"), "the displacement of the form's gait")
    run_and_wait(drv, "og-run", "og-form", "gait-plot")
    shown = [float(e.get_attribute("data-value")) for e in drv.find_elements(By.CSS_SELECTOR, "#og-table td.og-x")]
    st, og = api(base, "POST", "/v1/optimal-gait", {"model": {"preset": "purcell"}})
    check(st == 200 and len(og["solutions"]) >= 1, "POST /v1/optimal-gait finds a solution")
    check(shown == [s["displacement"]["x"] for s in og["solutions"]],
          "the optimal X shown equals the API's: %s" % shown)
    drv.find_element(By.ID, "g-clear").click()
    check(drv.find_element(By.ID, "g-draw").get_attribute("aria-pressed") == "true", "drawing mode is on")
    targets = [(1.5, 1.0), (-1.0, 1.5), (-1.5, -1.0), (1.0, -1.5)]
    # The plot's geometry may change between reading it and the click (a
    # legend entry after the first point, the displacement table after the
    # third): the page converts each click with the geometry of that moment
    # and records both in data-last-click.  Each click is aimed with the
    # geometry the page last published (data-layout); the point must be the
    # aimed pixel's data coordinates in the geometry the page used, computed
    # here independently of Plotly.  Unshifted, that is the target itself.
    clicked, shifted = [], 0
    for k, (p1, p2) in enumerate(targets):
        geo = json.loads(attr(drv, "gait-plot", "data-layout"))
        px, py = geo_pixel(geo, p1, p2)
        off = (int(round(px - geo["width"] / 2)), int(round(py - geo["height"] / 2)))
        ActionChains(drv).move_to_element_with_offset(drv.find_element(By.ID, "gait-plot"), off[0], off[1]).click().perform()
        wait(drv, lambda d: len([l for l in d.find_element(By.ID, "g-points").get_attribute("value").split("\n") if l.strip()]) == k + 1
             and json.loads(attr(d, "gait-plot", "data-last-click") or '{"n": 0}')["n"] == k + 1,
             "point %d added by the click" % (k + 1))
        rec = json.loads(attr(drv, "gait-plot", "data-last-click"))
        used = rec["layout"]
        shifted += used != geo
        # Selenium aims at the element's centre (as it is at the click) plus the offset.
        aimed = (used["width"] / 2 + off[0], used["height"] / 2 + off[1])
        got = (rec["client"][0] - used["left"], rec["client"][1] - used["top"])
        want = geo_data(used, aimed[0], aimed[1])
        clicked.append((rec, aimed, got, want, (p1, p2) if used == geo else want))
    wait(drv, lambda d: attr(d, "gait-form", "data-state") in ("ready", "error")
         and len(json.loads(attr(d, "disp-table", "data-request") or '{"gait":{"points":[]}}')["gait"].get("points", [])) == 4,
         "the displacement of the 4-point polyline")
    sent = json.loads(attr(drv, "disp-table", "data-request"))
    pts = sent["gait"]["points"]
    check(sent["gait"]["type"] == "polyline" and len(pts) == 4, "the page sent the clicked polyline")
    check(all(abs(g[0] - a[0]) <= 1 and abs(g[1] - a[1]) <= 1 for _, a, g, _, _ in clicked),
          "each click reached the page at the pixel aimed at: %s" % [(c[1], c[2]) for c in clicked])
    check(all(abs(p[0] - t[0]) < 0.05 and abs(p[1] - t[1]) < 0.05 and abs(p[0] - w[0]) < 0.05 and abs(p[1] - w[1]) < 0.05
              and [float(v) for v in rec["text"].split(",")] == p
              for p, (rec, _, _, w, t) in zip(pts, clicked)),
          "the clicked points land where clicked: %s (%d of 4 clicks on a shifted layout; aimed at %s)"
          % (pts, shifted, [c[4] for c in clicked]))
    st, disp = api(base, "POST", "/v1/displacement", {
        "model": {"preset": "purcell"}, "frame": "minimum_perturbation",
        "frame_options": {"region": {"phi1": [-4, 4], "phi2": [-4, 4]}},
        "gait": {"type": "polyline", "points": pts, "interpolation": "linear"},
        "methods": ["exact", "bvi", "cbvi"]})
    check(st == 200, "POST /v1/displacement of the same points answers 200")
    cells = {(e.find_element(By.XPATH, "..").get_attribute("data-method"), e.get_attribute("data-comp")):
             float(e.get_attribute("data-value"))
             for e in drv.find_elements(By.CSS_SELECTOR, "#disp-table td[data-comp]")}
    want = {}
    for m in ("exact", "bvi", "cbvi"):
        for c in ("x", "y", "theta"):
            want[(m, c)] = disp[m][c]
            want[("error_" + m, c)] = disp["error"][m][c] if m != "exact" else None
    want = {k: v for k, v in want.items() if v is not None}
    check(all(cells.get(k) == v for k, v in want.items()),
          "the exact, BVI and cBVI displacement and errors shown equal the API's (exact x %r)" % cells.get(("exact", "x")))
    drv.find_element(By.ID, "g-draw").click()
    shot(drv, shots, "gaits")

    # 3. Sweep of circles in the middle frame (the README's Fig. 2 numbers).
    Select(drv.find_element(By.ID, "frame")).select_by_value("middle")
    drv.find_element(By.ID, "tab-sweep").click()
    set_value(drv, "s-from", 0.1)
    set_value(drv, "s-to", 5)
    set_value(drv, "s-count", 50)
    run_and_wait(drv, "s-run", "view-sweep", "sweep-plot")
    sreq = json.loads(attr(drv, "sweep-table", "data-request"))
    st, sw = api(base, "POST", "/v1/sweep", sreq)
    first = drv.find_elements(By.CSS_SELECTOR, "#sweep-table tbody tr")[0]
    check(st == 200 and sw["extrema"], "POST /v1/sweep finds extrema")
    check(float(first.get_attribute("data-amplitude")) == sw["extrema"][0]["amplitude"]
          and float(first.get_attribute("data-x")) == sw["extrema"][0]["x"],
          "the first extremum shown equals the API's (a = %s, x = %s)" % (first.get_attribute("data-amplitude"), first.get_attribute("data-x")))
    check(abs(sw["extrema"][0]["x"] + 0.2468561794) < 1e-9, "and it is the README's minimum -0.2468561794")
    shot(drv, shots, "sweep")
    # Clicking the extremum's row draws that circle on the map.
    first.find_element(By.TAG_NAME, "button").click()
    wait(drv, lambda d: attr(d, "gait-form", "data-state") in ("ready", "error")
         and json.loads(attr(d, "disp-table", "data-request"))["gait"].get("type") == "circle", "the picked circle on the map")
    g = json.loads(attr(drv, "disp-table", "data-request"))["gait"]
    check(g["amplitude"] == sw["extrema"][0]["amplitude"], "the picked gait is the extremum's circle")

    # 4. The swimmer: frames advance while playing.
    tab(drv, "swimmer", "view-swimmer")
    f0 = attr(drv, "swim-plot", "data-frame")
    drv.find_element(By.ID, "swim-play").click()
    wait(drv, lambda d: attr(d, "swim-plot", "data-frame") != f0, "a first animation frame")
    f1 = attr(drv, "swim-plot", "data-frame")
    wait(drv, lambda d: attr(d, "swim-plot", "data-frame") not in (f0, f1), "a second animation frame")
    f2 = attr(drv, "swim-plot", "data-frame")
    check(len({f0, f1, f2}) == 3, "swimmer frames advance: %s, %s, %s" % (f0, f1, f2))
    drv.find_element(By.ID, "swim-play").click()
    js(drv, "const s = document.getElementById('swim-s'); s.value = 60; s.dispatchEvent(new Event('input'));")
    wait(drv, lambda d: attr(d, "swim-plot", "data-frame") == "60", "the slider's frame")
    check(True, "the slider scrubs s")
    shot(drv, shots, "swimmer")

    # Every plot exports PNG and SVG, every view the JSON it was drawn from.
    for plot_id in ("height-plot", "gait-plot", "sweep-plot", "swim-plot"):
        kinds = drv.execute_async_script("""
            const done = arguments[arguments.length - 1], gd = document.getElementById(arguments[0]);
            Promise.all(['png', 'svg'].map(f => Plotly.toImage(gd, {format: f, width: 800, height: 600})))
              .then(urls => done(urls.map(u => u.slice(0, 22))), e => done(String(e)));""", plot_id)
        check(isinstance(kinds, list) and kinds[0].startswith("data:image/png") and kinds[1].startswith("data:image/svg"),
              "%s exports PNG and SVG: %s" % (plot_id, kinds))
    for view, endpoint in (("height", "POST /v1/height-functions"), ("sweep", "POST /v1/sweep"),
                           ("swimmer", "POST /v1/displacement")):
        ex = json.loads(js(drv, "return JSON.stringify(window.gaitdDashboard.views[arguments[0]].exportData())", view))
        check(ex["endpoint"] == endpoint and ex["request"] and ex["answer"], "the %s view exports its request and answer" % view)
    ex = json.loads(js(drv, "return JSON.stringify(window.gaitdDashboard.views.gaits.exportData())"))
    check(bool(ex["map"]["answer"] and ex["displacement"]["answer"] and ex["gait"]),
          "the gaits view exports its map, the displacement and the gait")

    # URL state: a fresh load of the page's URL restores view, model, frame and gait.
    url = drv.current_url
    drv.get("about:blank")
    drv.get(url)
    wait(drv, lambda d: attr(d, "view-swimmer", "data-state") in ("ready", "error"), "the restored swimmer view")
    check(attr(drv, "view-swimmer", "data-state") == "ready"
          and drv.find_element(By.ID, "frame").get_attribute("value") == "middle"
          and js(drv, "return window.gaitdDashboard.gait.type") == "circle",
          "the URL restores view, frame and gait")
    check(drv.find_element(By.ID, "h-g2-count").get_attribute("value") == "31"
          and drv.find_element(By.ID, "s-count").get_attribute("value") == "50",
          "and the settings of the map and the sweep")

    # The API docs.
    drv.get(base + "/docs")
    wait(drv, lambda d: js(d, "return document.body.dataset.docsReady") == "1", "Swagger UI")
    wait(drv, lambda d: d.find_elements(By.CSS_SELECTOR, ".opblock"), "the operations of openapi.yaml")
    check(len(drv.find_elements(By.CSS_SELECTOR, ".opblock")) >= 6, "/docs lists the operations")
    # "Try it out" on GET /v1/models reaches this daemon (relative server URL).
    status = try_models(drv)
    # 304 when the browser revalidates the catalogue the dashboard fetched before.
    check(status[:3] in ("200", "304"), "/docs' Try it out gets an answer from GET /v1/models (%r)" % status)
    shot(drv, shots, "docs")
    errs = console_errors(drv)
    check(not errs, "no console errors in the whole session: %s" % errs)


def test_keyed(drv, keyed, key, shots):
    st, prob = api(keyed, "GET", "/v1/models")
    check(st == 401, "the keyed daemon refuses a request without the key")
    drv.get(keyed + "/dashboard/")
    wait(drv, lambda d: js(d, "return document.body.dataset.keyPrompt") == "asked", "the API-key prompt")
    check(prob["detail"] in drv.find_element(By.ID, "key-error").text, "the prompt shows the 401 detail")
    drv.find_element(By.ID, "key-input").send_keys("wrong-" + key)
    drv.find_element(By.ID, "key-ok").click()
    wait(drv, lambda d: js(d, "return document.body.dataset.keyPrompt") == "refused", "the refused-key prompt")
    check(prob["detail"] in drv.find_element(By.ID, "key-error").text,
          "a wrong key shows the 401 problem's detail: %r" % drv.find_element(By.ID, "key-error").text)
    shot(drv, shots, "api-key")
    drv.find_element(By.ID, "key-input").send_keys(key)
    drv.find_element(By.ID, "key-ok").click()
    wait(drv, lambda d: js(d, "return document.body.dataset.modelsReady") in ("1", "error"), "the catalogue with the key")
    check(js(drv, "return document.body.dataset.modelsReady") == "1", "the right key is accepted")
    wait(drv, lambda d: attr(d, "view-height", "data-state") in ("ready", "error"), "the keyed map")
    check(attr(drv, "view-height", "data-state") == "ready", "the map renders with the key")
    check(js(drv, "return localStorage.getItem('gaitd.apiKey')") == key, "the key is kept in local storage")
    drv.refresh()
    wait(drv, lambda d: js(d, "return document.body.dataset.modelsReady") in ("1", "error"), "the reload")
    check(js(drv, "return document.body.dataset.keyPrompt") is None and
          js(drv, "return document.body.dataset.modelsReady") == "1", "after a reload the key is not asked again")
    # The docs send the key the dashboard stored.
    drv.get(keyed + "/docs/")
    wait(drv, lambda d: js(d, "return document.body.dataset.docsReady") == "1", "Swagger UI with a key")
    wait(drv, lambda d: d.find_elements(By.CSS_SELECTOR, ".opblock"), "the keyed operations")
    status = try_models(drv)
    check(status[:3] in ("200", "304"), "/docs' Try it out sends the stored key (%r)" % status)
    errs = console_errors(drv, allow=("status of 401",))
    check(not errs, "no console errors other than the 401 answers: %s" % errs)


def main(argv):
    if len(argv) != 5:
        sys.stderr.write(__doc__)
        return 2
    base, keyed, key, shots = argv[1:]
    os.makedirs(shots, exist_ok=True)
    drv = browser()
    try:
        for name, fn in (("plain", lambda: test_plain(drv, base, shots)),
                         ("keyed", lambda: test_keyed(drv, keyed, key, shots))):
            try:
                fn()
            except Exception as e:  # noqa: BLE001 - a failed step fails the test, the rest still runs
                check(False, "%s session raised %s: %s" % (name, type(e).__name__, str(e).splitlines()[0] if str(e) else ""))
                try:
                    shot(drv, shots, "failure-" + name)
                    print("     console: %s" % console_errors(drv))
                except Exception:  # noqa: BLE001
                    pass
    finally:
        drv.quit()
    print("browser: %d failed check(s)" % len(failures))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
