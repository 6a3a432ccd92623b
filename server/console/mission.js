// The console's mission views. Live: follows GET /v1/sessions/{id}/events (Server-Sent Events
// fed by WatchSession) with an EventSource, and draws the robot, the path driven so far (the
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

  // Opens the stream for the uploaded session (EventSource cannot send an Authorization header:
  // with a token set, the page says so instead of following).
  function follow(session) {
    stopLive();
    Object.assign(live, { sessionId: session ? session.sessionId : null, events: 0, path: [], robot: null, last: "" });
    if (!session) return renderLive();
    if (app.token()) {
      live.last = "the live view needs a page without a token (EventSource sends no Authorization header)";
      return renderLive();
    }
    const source = new EventSource(`/v1/sessions/${encodeURIComponent(session.sessionId)}/events?send_current=true`);
    live.source = source;
    source.addEventListener("belief_changed", (e) => onBelief(JSON.parse(e.data)));
    source.addEventListener("plan", (e) => onEvent(JSON.parse(e.data), "plan"));
    source.addEventListener("ended", (e) => {
      onEvent(JSON.parse(e.data), "ended");
      stopLive();
      renderLive();
    });
    source.addEventListener("error", (e) => {
      // An `event: error` from the server carries data; a dropped connection has none. Either
      // way the stream is over: no automatic reconnect into a session that may be gone.
      live.last = e.data ? "stream ended: " + JSON.parse(e.data).error.message : "stream closed";
      stopLive();
      renderLive();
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
