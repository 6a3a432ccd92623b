// The console's mission views. Live: follows GET /v1/sessions/{id}/events (Server-Sent Events
// fed by WatchSession), read with fetch so the page's token goes along, and draws the robot, the path driven so far (the
// robot cells of the Observe events) and the belief bars as events arrive. Simulated: calls
// :simulate with a truth world (one of the hypotheses or an opened map), start, goal, strategy
// and sensor radius, then plays back the returned driven path and belief trace (play, pause,
// step, slider). Plain JS and SVG; app.js calls init once with its helpers.
"use strict";

window.RP = window.RP || {};

RP.mission = (function () {
  const $ = (id) => document.getElementById(id);
  let app = null;  // {state, renderBelief(box, entries), showError, clearErrors, cellText}
  const live = { source: null, sessionId: null, events: 0, path: [], robot: null, last: "" };
  const sim = { response: null, truthRows: null, step: 0, timer: null, uploadedTruth: null };

  // --- live view --------------------------------------------------------------------------

  function stopLive() {
    if (live.source) live.source.close();
    live.source = null;
  }

  // Reads a Server-Sent Events stream with fetch (EventSource cannot send the Authorization
  // header a server with tokens needs) and calls handlers[event](data) for each event; a failed
  // request, an `event: error` or the end of the stream calls handlers.error(data or null) once.
  // Returns {close()}; closing calls no handler.
  function openStream(url, handlers) {
    const controller = new AbortController();
    const headers = {};
    if (app.token()) headers["Authorization"] = "Bearer " + app.token();
    const dispatch = (block) => {
      let event = "message";
      const data = [];
      for (const line of block.split("\n")) {
        if (line.startsWith("event:")) event = line.slice(6).trim();
        else if (line.startsWith("data:")) data.push(line.slice(5).replace(/^ /, ""));
      }
      if (data.length && handlers[event]) handlers[event](data.join("\n"));  // ":" lines: keep-alive
    };
    (async () => {
      try {
        const res = await fetch(url, { headers, signal: controller.signal });
        if (!res.ok) return handlers.error(await res.text());
        const reader = res.body.getReader();
        const decoder = new TextDecoder();
        let buf = "";
        for (;;) {
          const { value, done } = await reader.read();
          if (done) break;
          buf += decoder.decode(value, { stream: true }).replace(/\r\n/g, "\n");
          let sep;
          while ((sep = buf.indexOf("\n\n")) >= 0) {
            dispatch(buf.slice(0, sep));
            buf = buf.slice(sep + 2);
            if (controller.signal.aborted) return;
          }
        }
      } catch (e) {
        if (controller.signal.aborted) return;
      }
      if (!controller.signal.aborted) handlers.error(null);
    })();
    return { close: () => controller.abort() };
  }

  // Follows the uploaded session's events (with the page's token, if any).
  function follow(session) {
    stopLive();
    Object.assign(live, { sessionId: session ? session.sessionId : null, events: 0, path: [], robot: null, last: "" });
    if (!session) return renderLive();
    live.source = openStream(`/v1/sessions/${encodeURIComponent(session.sessionId)}/events?send_current=true`, {
      belief_changed: (data) => onBelief(JSON.parse(data)),
      plan: (data) => onEvent(JSON.parse(data), "plan"),
      ended: (data) => {
        onEvent(JSON.parse(data), "ended");
        stopLive();
        renderLive();
      },
      error: (data) => {
        // An `event: error` (or an error answer) carries the JSON error; a dropped connection has
        // nothing. Either way the stream is over: no reconnect into a session that may be gone.
        let message = "stream closed";
        try {
          if (data) message = "stream ended: " + JSON.parse(data).error.message;
        } catch (e) {
          message = "stream ended";
        }
        live.last = message;
        stopLive();
        renderLive();
      },
    });
  }

  function onEvent(ev, kind) {
    live.events += 1;
    live.last = `event ${ev.sequence}: ${kind}`;
  }

  function onBelief(ev) {
    onEvent(ev, "belief_changed");
    const b = ev.beliefChanged;
    live.last += ` (${b.reason.replace("BELIEF_CHANGE_REASON_", "").toLowerCase()})`;
    if (b.reason === "BELIEF_CHANGE_REASON_OBSERVE" && b.robot) {
      const prev = live.path[live.path.length - 1];
      if (!prev || prev.row !== b.robot.row || prev.col !== b.robot.col) live.path.push(b.robot);
      live.robot = b.robot;
    }
    if (b.reason === "BELIEF_CHANGE_REASON_MAP_SET_REPLACED" || b.reason === "BELIEF_CHANGE_REASON_RESET") {
      live.path = [];
      live.robot = null;
    }
    const st = app.state;
    st.posterior = { sessionId: ev.sessionId, generation: b.sessionGeneration,
                     hypotheses: (b.belief && b.belief.hypotheses) || [] };
    if (st.session && st.session.sessionId === ev.sessionId) app.renderBelief($("belief"), st.posterior.hypotheses);
    renderLive();
  }

  function renderLive() {
    $("live-status").textContent = live.sessionId
      ? `${live.source ? "following" : "not following"} session ${live.sessionId}: ${live.events} events; ${live.last}`
      : "no session";
    $("live-status").dataset.events = String(live.events);
    const maps = app.state.maps;
    RP.draw.mission($("live-view"), maps.length ? maps[0].rows : null, live.path, live.robot,
                    app.state.marks.start, app.state.marks.goal, "live");
  }

  // --- simulated mission ------------------------------------------------------------------

  function truthOptions() {
    const select = $("sim-truth");
    const keep = select.value;
    select.replaceChildren();
    app.state.maps.forEach((m, i) => select.add(new Option(`hypothesis ${i}: ${m.name}`, String(i))));
    if (sim.uploadedTruth) select.add(new Option(`opened: ${sim.uploadedTruth.name}`, "file"));
    if ([...select.options].some((o) => o.value === keep)) select.value = keep;
  }

  async function openTruth(files) {
    app.clearErrors();
    try {
      const loaded = await RP.maps.readFiles(files);
      if (loaded.length !== 1) throw new Error(`open one truth map, got ${loaded.length}`);
      sim.uploadedTruth = loaded[0];
      truthOptions();
      $("sim-truth").value = "file";
    } catch (e) {
      app.showError(e, "err-sim-truth");
    }
  }

  async function simulate() {
    app.clearErrors();
    pause();
    const st = app.state;
    if (!st.session) return app.showError(new Error("create the session and upload first"), "err-simulate");
    if (!st.marks.start) return app.showError(new Error("start: click a cell on a map"), "err-start");
    if (!st.marks.goal) return app.showError(new Error("goal: click a cell on a map"), "err-goal");
    const choice = $("sim-truth").value;
    const truth = choice === "file" ? sim.uploadedTruth : st.maps[Number(choice)];
    if (!truth) return app.showError(new Error("truth: pick a hypothesis or open a map"), "err-sim-truth");
    try {
      const resp = await RP.api.simulate(st.session.sessionId, {
        truth: { rows: truth.rows }, start: st.marks.start, goal: st.marks.goal,
        strategy: $("sim-strategy").value, sensor_radius: Number($("sim-sensor").value) || 0,
        options: { gamma: Number($("gamma").value) || 0, connectivity: $("connectivity").value },
      });
      sim.response = resp;
      sim.truthRows = truth.rows;
      sim.step = 0;
      $("sim-slider").max = String(Math.max(0, resp.drivenPath.length - 1));
      $("sim-playback").hidden = false;
      $("sim-summary").textContent =
        `${resp.strategyLabel}: ${resp.reachedGoal ? "reached the goal" : "stopped"} after ${resp.steps} moves, ` +
        `driven ${Number(resp.drivenLength).toFixed(2)} m, optimum ${Number(resp.optimalLength).toFixed(2)} m, ` +
        `${resp.replans} replans`;
      renderSim();
    } catch (e) {
      app.showError(e, "err-simulate");
    }
  }

  // The belief after `step` moves: the last trace point at or before it.
  function weightsAt(step) {
    let point = null;
    for (const t of sim.response.trace || []) if (t.step <= step) point = t;
    const hyps = app.state.session ? app.state.session.hypotheses : [];
    const weights = point ? point.weights : sim.response.finalWeights;
    return hyps.map((h, i) => ({ name: h.name, weight: weights[i] || 0 }));
  }

  function renderSim() {
    const resp = sim.response;
    if (!resp) return;
    const path = resp.drivenPath || [];
    const k = Math.min(sim.step, Math.max(0, path.length - 1));
    $("sim-slider").value = String(k);
    $("sim-step").textContent = `step ${k} of ${Math.max(0, path.length - 1)}`;
    $("sim-step").dataset.step = String(k);
    RP.draw.mission($("sim-view"), sim.truthRows, path.slice(0, k + 1), path[k], resp.start, resp.goal, "sim");
    app.renderBelief($("sim-belief"), weightsAt(k));
  }

  function stepTo(k) {
    const last = sim.response ? Math.max(0, sim.response.drivenPath.length - 1) : 0;
    sim.step = Math.max(0, Math.min(last, k));
    renderSim();
    if (sim.step >= last) pause();
  }

  function pause() {
    if (sim.timer) clearInterval(sim.timer);
    sim.timer = null;
    $("sim-play").textContent = "play";
  }

  function playPause() {
    if (sim.timer) return pause();
    if (!sim.response) return;
    if (sim.step >= sim.response.drivenPath.length - 1) sim.step = 0;
    $("sim-play").textContent = "pause";
    sim.timer = setInterval(() => stepTo(sim.step + 1), 120);
  }

  // --- wiring -----------------------------------------------------------------------------

  function init(helpers, capabilities) {
    app = helpers;
    const has = (suffix) => capabilities.some((p) => p.endsWith(suffix));
    $("live-section").hidden = !has("/events");
    $("simulate-section").hidden = !has(":simulate");
    $("sim-run").addEventListener("click", simulate);
    $("sim-play").addEventListener("click", playPause);
    $("sim-back").addEventListener("click", () => { pause(); stepTo(sim.step - 1); });
    $("sim-forward").addEventListener("click", () => { pause(); stepTo(sim.step + 1); });
    $("sim-slider").addEventListener("input", (e) => { pause(); stepTo(Number(e.target.value)); });
    $("sim-truth-file").addEventListener("change", (e) => { openTruth(e.target.files); e.target.value = ""; });
  }

  // app.js calls this after every render: a new session starts a new live stream.
  function update() {
    const session = app.state.session;
    if (!$("live-section").hidden && (session ? session.sessionId : null) !== live.sessionId) follow(session);
    else renderLive();
    truthOptions();
    if (!session || (sim.response && sim.response.sessionId !== session.sessionId)) {
      pause();
      sim.response = null;
      $("sim-playback").hidden = true;
      $("sim-view").replaceChildren();
      $("sim-belief").replaceChildren();
      $("sim-summary").textContent = "";
    }
  }

  return { init, update, live, sim };
})();
