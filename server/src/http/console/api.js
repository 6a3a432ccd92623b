// The console's calls to the server's HTTP/JSON API (same origin; docs/http.md). Every
// call resolves to the response's JSON, or rejects with an ApiError carrying the error body's
// HTTP code, gRPC status name and message.
"use strict";

window.RP = window.RP || {};

RP.api = (function () {
  class ApiError extends Error {
    constructor(code, status, message) {
      super(message);
      this.code = code;
      this.status = status;
    }
  }

  // An optional bearer token (docs/deploy.md, "TLS and tokens"), kept for this page only.
  let token = "";

  async function call(method, path, body) {
    const headers = { "Content-Type": "application/json" };
    if (token) headers["Authorization"] = "Bearer " + token;
    let res;
    try {
      res = await fetch(path, {
        method, headers, body: body === undefined ? undefined : JSON.stringify(body),
      });
    } catch (e) {
      throw new ApiError(0, "UNAVAILABLE", "cannot reach the server: " + e.message);
    }
    const text = await res.text();
    let json = null;
    try { json = text ? JSON.parse(text) : {}; } catch (e) { json = null; }
    if (!res.ok) {
      const err = json && json.error ? json.error : {};
      throw new ApiError(res.status, err.status || "UNKNOWN", err.message || text || res.statusText);
    }
    if (json === null) throw new ApiError(res.status, "UNKNOWN", "the server sent no JSON");
    return json;
  }

  const sessionPath = (id) => "/v1/sessions/" + encodeURIComponent(id);
  return {
    ApiError,
    setToken: (t) => { token = t; },
    capabilities: () => call("GET", "/v1/capabilities"),
    createSession: (req) => call("POST", "/v1/sessions", req),
    getSession: (id) => call("GET", sessionPath(id)),
    deleteSession: (id) => call("DELETE", sessionPath(id)),
    upload: (id, messages) => call("POST", sessionPath(id) + "/hypotheses", messages),
    plan: (id, req) => call("POST", sessionPath(id) + ":plan", req),
    // Shown only when the server lists the route (GET /v1/capabilities); see app.js observeCell.
    observe: (id, req) => call("POST", sessionPath(id) + ":observe", req),
    simulate: (id, req) => call("POST", sessionPath(id) + ":simulate", req),
  };
})();
