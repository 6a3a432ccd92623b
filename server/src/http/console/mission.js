// The console's mission views, drawn on the one map view (view.js, robot layer). Live: follows
// GET /v1/sessions/{id}/events (Server-Sent Events fed by WatchSession), read with fetch so the
// page's token goes along; every Observe, from this page or any other client, moves the robot,
// extends the driven path and hands the belief to app.js (posterior, known cells, stale mark).
// Simulated: calls :simulate (busy state, Cancel) with a truth world (one of the hypotheses or an
// opened map), start, goal, strategy and sensor radius, then plays back the driven path and the
// belief trace: play/pause, step, a speed in steps per second, and a slider to scrub.
"use strict";

window.RP = window.RP || {};

RP.mission = (function () {
  const $ = (id) => document.getElementById(id);
  let app = null;
  const live = { source: null, sessionId: null, events: 0, path: [], robot: null, last: "" };
  const sim = { response: null, truthRows: null, step: 0, playing: false, raf: 0, acc: 0, t: 0,
                uploadedTruth: null, traceIndex: -2, sessionId: null };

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

  // Follows the shown session's events (with the page's token, if any).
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
    renderLive();
  }

  function onEvent(ev, kind) {
    live.events += 1;
    live.last = `event ${ev.sequence}: ${kind} at ${new Date(Number(ev.unixMs)).toLocaleTimeString()}`;
  }

  function onBelief(ev) {
    onEvent(ev, "belief_changed");
    const b = ev.beliefChanged;
    live.last += ` (${b.reason.replace("BELIEF_CHANGE_REASON_", "").toLowerCase()}, belief generation ${b.belief ? b.belief.generation : "?"})`;
    if (b.reason === "BELIEF_CHANGE_REASON_OBSERVE" && b.robot) {
      const prev = live.path[live.path.length - 1];
      if (!prev || prev.row !== b.robot.row || prev.col !== b.robot.col) live.path.push(b.robot);
      live.robot = b.robot;
      $("sim-show").checked = false;  // the map shows the live robot again
    }
    if (b.reason === "BELIEF_CHANGE_REASON_MAP_SET_REPLACED" || b.reason === "BELIEF_CHANGE_REASON_RESET") {
      live.path = [];
      live.robot = null;
    }
    app.onStreamBelief(ev);
    renderLive();
  }

  function showingSim() { return !!sim.response && $("sim-show").checked; }

  function renderLive() {
    const status = $("live-status");
    status.textContent = live.sessionId
      ? `${live.source ? "following" : "not following"} ${live.sessionId.slice(0, 8)}…: ${live.events} events, ` +
        `${live.path.length} robot cells; ${live.last}`
      : "no session";
    status.dataset.events = String(live.events);
    status.dataset.following = live.source ? "true" : "false";
    if (!showingSim()) RP.view.setOverlay({ robot: live.robot, driven: live.path });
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

  function clearSim() {
    pause();
    sim.response = null;
    $("sim-playback").hidden = true;
    $("sim-belief").replaceChildren();
    $("sim-summary").textContent = "";
    renderLive();
  }

  // A session change drops the old simulation and its busy label.
  function dropSim() {
    clearSim();
    $("sim-busy").textContent = "";
  }

  async function simulate() {
    app.clearErrors();
    pause();
    const st = app.state;
    if (!st.session) return app.showError(new Error("create the session and upload first"), "err-simulate");
    if (!st.marks.start) return app.showError(new Error("start: click a cell on the map"), "err-start");
    if (!st.marks.goal) return app.showError(new Error("goal: click a cell on the map"), "err-goal");
    const choice = $("sim-truth").value;
    const truth = choice === "file" ? sim.uploadedTruth : st.maps[Number(choice)];
    if (!truth) return app.showError(new Error("truth: pick a hypothesis or open a map"), "err-sim-truth");
    clearSim();
    const busy = app.startBusy("simulating", $("sim-run"), $("sim-cancel"), $("sim-busy"));
    try {
      const resp = await RP.api.simulate(st.session.sessionId, {
        truth: { rows: truth.rows }, start: st.marks.start, goal: st.marks.goal,
        strategy: $("sim-strategy").value, sensor_radius: Number($("sim-sensor").value) || 0,
        options: { gamma: Number($("gamma").value) || 0, connectivity: $("connectivity").value },
      }, busy.controller.signal);
      busy.done(`simulated in ${app.num(busy.seconds(), 2)} s`);
      sim.response = resp;
      sim.truthRows = truth.rows;
      sim.step = 0;
      sim.traceIndex = -2;
      $("sim-slider").max = String(Math.max(0, resp.drivenPath.length - 1));
      $("sim-playback").hidden = false;
      $("sim-show").checked = true;
      $("sim-summary").textContent =
        `${resp.strategyLabel}: ${resp.reachedGoal ? "reached the goal" : "stopped"} after ${resp.steps} moves; ` +
        `driven ${app.metres(resp.drivenLength)}, optimum ${app.metres(resp.optimalLength)} ` +
        `(ratio ${app.num(resp.ratio, 3)}), ${resp.replans} replans, planning ${app.num(resp.planningSeconds * 1000, 0)} ms`;
      renderSim();
    } catch (e) {
      if (e.status === "CANCELLED") busy.done(`cancelled after ${app.num(busy.seconds(), 1)} s`);
      else { busy.done(""); app.showError(e, "err-simulate"); }
    }
  }

  // Index of the last trace point at or before `step` (binary search; the trace is in step order).
  function traceAt(step) {
    const t = sim.response.trace || [];
    let lo = 0, hi = t.length - 1, best = -1;
    while (lo <= hi) {
      const mid = (lo + hi) >> 1;
      if (t[mid].step <= step) { best = mid; lo = mid + 1; } else hi = mid - 1;
    }
    return best;
  }

  function renderSim() {
    const resp = sim.response;
    if (!resp) return;
    const path = resp.drivenPath || [];
    const last = Math.max(0, path.length - 1);
    const k = Math.min(sim.step, last);
    $("sim-slider").value = String(k);
    $("sim-step").textContent = `step ${k} of ${last}`;
    $("sim-step").dataset.step = String(k);
    if (showingSim()) RP.view.setOverlay({ robot: path[k] || null, driven: path.slice(0, k + 1) });
    const ti = traceAt(k);
    if (ti !== sim.traceIndex) {  // The bars only change when the trace point does.
      sim.traceIndex = ti;
      const hyps = app.state.session ? app.state.session.hypotheses : [];
      const weights = ti >= 0 ? resp.trace[ti].weights : resp.finalWeights;
      app.renderBelief($("sim-belief"), hyps.map((h, i) => ({ name: h.name, weight: weights[i] || 0 })));
    }
  }

  function stepTo(k) {
    const last = sim.response ? Math.max(0, sim.response.drivenPath.length - 1) : 0;
    sim.step = Math.max(0, Math.min(last, k));
    renderSim();
    if (sim.step >= last) pause();
  }

  function pause() {
    if (sim.raf) cancelAnimationFrame(sim.raf);
    sim.raf = 0;
    sim.playing = false;
    $("sim-play").textContent = "play";
  }

  // Playback at the chosen steps per second, on animation frames (several steps per frame when
  // the rate is above the frame rate), so a 1,000-move mission plays in seconds and stays smooth.
  function frame(t) {
    const rate = Number($("sim-speed").value) || 25;
    sim.acc += ((t - sim.t) / 1000) * rate;
    sim.t = t;
    const n = Math.floor(sim.acc);
    if (n > 0) { sim.acc -= n; stepTo(sim.step + n); }
    if (sim.playing) sim.raf = requestAnimationFrame(frame);
  }

  function playPause() {
    if (sim.playing) return pause();
    if (!sim.response) return;
    if (sim.step >= sim.response.drivenPath.length - 1) sim.step = 0;
    $("sim-show").checked = true;
    $("sim-play").textContent = "pause";
    sim.playing = true;
    sim.acc = 0;
    sim.t = performance.now();
    sim.raf = requestAnimationFrame(frame);
  }

  // --- wiring -----------------------------------------------------------------------------

  function init(helpers, capabilities) {
    app = helpers;
    const has = (suffix) => capabilities.some((p) => p.endsWith(suffix));
    $("live-section").hidden = !has("/events");
    $("simulate-section").hidden = !has(":simulate");
    $("sim-section").hidden = !has(":simulate");
    $("sim-run").addEventListener("click", simulate);
    $("sim-play").addEventListener("click", playPause);
    $("sim-back").addEventListener("click", () => { pause(); stepTo(sim.step - 1); });
    $("sim-forward").addEventListener("click", () => { pause(); stepTo(sim.step + 1); });
    $("sim-slider").addEventListener("input", (e) => { pause(); stepTo(Number(e.target.value)); });
    $("sim-show").addEventListener("change", () => { if (showingSim()) renderSim(); else renderLive(); });
    $("sim-truth-file").addEventListener("change", (e) => { openTruth(e.target.files); e.target.value = ""; });
  }

  // app.js calls this after every render: a new session starts a new live stream.
  function update() {
    const session = app.state.session;
    if (!$("live-section").hidden && (session ? session.sessionId : null) !== live.sessionId) follow(session);
    else renderLive();
    truthOptions();
    const id = session ? session.sessionId : null;
    if (id !== sim.sessionId) { sim.sessionId = id; dropSim(); }
  }

  return { init, update, live, sim };
})();
