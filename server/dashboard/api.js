/* api: calls to the daemon's public /v1 endpoints (same origin), with the
 * API key.  When the daemon runs with --api-key, the first 401 opens a
 * dialog asking for the key once; it is kept in localStorage and sent as
 * "Authorization: Bearer".  A refused key shows the 401 problem's detail in
 * the dialog.  Every failure is thrown as an ApiError carrying the RFC 9457
 * problem (title, detail, field) for the views to show. */

const KEY_STORE = "gaitd.apiKey";

export class ApiError extends Error {
  constructor(problem, status) {
    super(problem.detail || problem.title || "request failed");
    this.problem = problem;
    this.status = status;
  }
}

function storedKey() {
  try { return window.localStorage.getItem(KEY_STORE); } catch (e) { return null; }
}

/* A key is kept only once the daemon accepted it. */
function storeKey(k) {
  try {
    if (k) window.localStorage.setItem(KEY_STORE, k);
    else window.localStorage.removeItem(KEY_STORE);
  } catch (e) { /* private mode: the key lives for this page only */ }
  memoryKey = k;
  keyListeners.forEach((f) => f(!!k));
}

let memoryKey = storedKey();
const keyListeners = [];
export function onKeyChange(f) { keyListeners.push(f); f(!!memoryKey); }
export function forgetKey() { storeKey(null); }

/* One dialog for every request that met a 401 at the same time. */
let pendingKey = null;

function askForKey(problem, hadKey) {
  if (pendingKey) return pendingKey;
  const dlg = document.getElementById("key-dialog");
  const input = document.getElementById("key-input");
  const err = document.getElementById("key-error");
  const form = document.getElementById("key-form");
  const cancel = document.getElementById("key-cancel");
  err.textContent = hadKey ? "The key was refused: " + (problem.detail || problem.title)
                           : (problem.detail || "");
  input.value = "";
  document.body.dataset.keyPrompt = hadKey ? "refused" : "asked";
  pendingKey = new Promise((resolve) => {
    const done = (value) => {
      form.removeEventListener("submit", onSubmit);
      cancel.removeEventListener("click", onCancel);
      dlg.removeEventListener("cancel", onCancel);
      if (dlg.open) dlg.close();
      pendingKey = null;
      delete document.body.dataset.keyPrompt;
      resolve(value);
    };
    const onSubmit = (ev) => {
      ev.preventDefault();
      const v = input.value.trim();
      if (v) done(v);
    };
    const onCancel = (ev) => { ev.preventDefault(); done(null); };
    form.addEventListener("submit", onSubmit);
    cancel.addEventListener("click", onCancel);
    dlg.addEventListener("cancel", onCancel);
    if (!dlg.open) dlg.showModal();
    input.focus();
  });
  return pendingKey;
}

async function parseBody(resp) {
  const text = await resp.text();
  try { return JSON.parse(text); } catch (e) { return { _text: text }; }
}

/* GET or POST `path` (a /v1 path) with a JSON body; resolves to the parsed
 * answer, rejects with ApiError (or AbortError when `signal` aborts). */
export async function call(method, path, body, signal) {
  for (;;) {
    const headers = { Accept: "application/json" };
    if (body !== undefined) headers["Content-Type"] = "application/json";
    const key = memoryKey;
    if (key) headers.Authorization = "Bearer " + key;
    let resp;
    try {
      resp = await fetch(path, {
        method, headers, signal,
        body: body === undefined ? undefined : JSON.stringify(body),
      });
    } catch (e) {
      if (e.name === "AbortError") throw e;
      throw new ApiError({ title: "Network error", detail: "the daemon did not answer (" + e.message + ")" }, 0);
    }
    const data = await parseBody(resp);
    if (resp.ok) {
      if (key && key !== storedKey()) storeKey(key);
      return data;
    }
    const problem = data && data.title ? data
      : { title: "HTTP " + resp.status, detail: (data && data._text) || resp.statusText };
    if (resp.status === 401) {
      const next = await askForKey(problem, !!key);
      if (next) { memoryKey = next; continue; }
      if (key) storeKey(null);
    }
    throw new ApiError(problem, resp.status);
  }
}
