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

  // opts.signal: an AbortSignal (Cancel buttons); an aborted call rejects with status CANCELLED.
  async function call(method, path, body, opts) {
    const headers = { "Content-Type": "application/json" };
    if (token) headers["Authorization"] = "Bearer " + token;
    let res;
    try {
      res = await fetch(path, {
        method, headers, body: body === undefined ? undefined : JSON.stringify(body),
        signal: opts && opts.signal,
      });
    } catch (e) {
      if (e.name === "AbortError") throw new ApiError(0, "CANCELLED", "cancelled by the operator");
      throw new ApiError(0, "UNAVAILABLE", "cannot reach the server: " + e.message);
    }
    let text;
    try {
      text = await res.text();
    } catch (e) {
      if (e.name === "AbortError") throw new ApiError(0, "CANCELLED", "cancelled by the operator");
      throw new ApiError(0, "UNAVAILABLE", "the answer was cut off: " + e.message);
    }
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
    getSession: (id, q) => call("GET", sessionPath(id) +
      (q ? "?" + new URLSearchParams(q).toString() : "")),
    listSessions: (pageToken) => call("GET", "/v1/sessions?page_size=1000" +
      (pageToken ? "&page_token=" + encodeURIComponent(pageToken) : "")),
    token: () => token,
    deleteSession: (id) => call("DELETE", sessionPath(id)),
    upload: (id, messages) => call("POST", sessionPath(id) + "/hypotheses", messages),
    plan: (id, req, signal) => call("POST", sessionPath(id) + ":plan", req, { signal }),
    // Shown only when the server lists the route (GET /v1/capabilities); see app.js observeCell.
    observe: (id, req) => call("POST", sessionPath(id) + ":observe", req),
    simulate: (id, req, signal) => call("POST", sessionPath(id) + ":simulate", req, { signal }),
  };
})();
