/* gaitd API docs: start Swagger UI on the daemon's own openapi.yaml (a
 * relative URL, so any host and port works) with nothing fetched from
 * elsewhere (no online validator).  "Try it out" requests carry the API key
 * the dashboard stored in this browser, unless Swagger UI's own Authorize
 * dialog set one. */
(function () {
  "use strict";
  var KEY = "gaitd.apiKey";
  var stored = null;
  try { stored = window.localStorage.getItem(KEY); } catch (e) { stored = null; }
  if (stored) {
    document.getElementById("key-note").textContent =
      "requests send the API key stored by the dashboard";
  }
  window.ui = SwaggerUIBundle({
    url: "../openapi.yaml",
    dom_id: "#swagger-ui",
    deepLinking: true,
    validatorUrl: null,
    tryItOutEnabled: false,
    presets: [SwaggerUIBundle.presets.apis],
    layout: "BaseLayout",
    requestInterceptor: function (req) {
      var k = null;
      try { k = window.localStorage.getItem(KEY); } catch (e) { k = null; }
      var h = req.headers || (req.headers = {});
      if (k && !h.Authorization && !h.authorization && !h["X-API-Key"]) {
        h.Authorization = "Bearer " + k;
      }
      return req;
    },
    onComplete: function () {
      document.body.setAttribute("data-docs-ready", "1");
    }
  });
})();
