// The console page: open maps (or attach to a session of the tenant), name and weigh them,
// create a session and upload, click start and goal on the one map view (view.js), plan with a
// busy state and Cancel, and show the side panel: hover readout, session facts, belief, the
// plan's notes and warnings, metrics with units. Server errors are shown next to the field their
// message names (fieldForMessage). The belief follows the session's events (mission.js); a plan
// made before the belief moved is marked stale.
"use strict";

window.RP = window.RP || {};

RP.app = (function () {
  const $ = (id) => document.getElementById(id);
  const state = {
    maps: [],          // [{name, weight, rows, blocked, resolution?, origin_x?, origin_y?}]
    session: null,     // SessionInfo of the shown session (null: not uploaded or attached yet)
    marks: { start: null, goal: null },
    plan: null,        // The last PlanResponse (null after an error, a cancel or a new map set)
    planBelief: null,  // Belief generation the shown plan was made with
    stale: null,       // {from, to} once the belief moved after the plan
    capabilities: [],  // Route paths the server offers (GET /v1/capabilities)
    belief: null,      // The latest BeliefInfo seen (session, Observe answer or event)
    posterior: null,   // {sessionId, generation, hypotheses} of the latest belief
    busy: null,        // {what, controller, t0, timer} while a Plan is running
    observeAt: null,
  };

  // --- errors next to their field ---------------------------------------------------------

  // Which field a server message is about: the earliest mention wins, so "start and goal are
  // the same cell" goes to start and "goal ... not reachable from start" to goal. Hypothesis
  // numbers are 0-based, as the server writes them.
  const FIELD_RULES = [
    [/\bhypothesis (\d+)/, (m) => `err-hyp-${m[1]}`],
    [/\bweights?\b/, () => "err-weights"],
    [/\bstart\b/, () => "err-start"],
    [/\bgoal\b/, () => "err-goal"],
    [/\bgamma\b/, () => "err-gamma"],
    [/\brepair\b/, () => "err-repair"],
    [/\bconnectivity\b/, () => "err-connectivity"],
    [/\bmap_index\b/, () => "err-map-index"],
    [/\bstrategy\b/, () => "err-strategy"],
    [/\b(rows|cols)\b/, () => "err-files"],
  ];
  function fieldForMessage(message, fallback) {
    let best = null;
    for (const [re, id] of FIELD_RULES) {
      const m = re.exec(message);
      if (m && (best === null || m.index < best.index) && $(id(m))) best = { index: m.index, id: id(m) };
    }
    return best ? best.id : fallback;
  }
  function clearErrors() {
    document.querySelectorAll(".field-error").forEach((e) => { e.textContent = ""; });
    document.querySelectorAll(".invalid").forEach((e) => e.classList.remove("invalid"));
  }
  function showError(err, fallback) {
    const text = err.status ? `${err.status}: ${err.message}` : err.message;
    const target = $(fieldForMessage(err.message || "", fallback));
    target.textContent = text;
    const input = target.previousElementSibling;
    if (input) input.classList.add("invalid");
    return target.id;
  }

  // --- numbers with units -----------------------------------------------------------------

  const cellText = (c) => (c ? `(row ${c.row}, col ${c.col})` : "not set");
  const num = (x, d) => (x === undefined || x === null || !Number.isFinite(Number(x)) ? "–" : Number(x).toFixed(d));
  // Metres with as many decimals as the resolution needs (0.05 m cells: 2 decimals).
  function metres(x) {
    const res = state.session ? state.session.resolution : (state.maps[0] && state.maps[0].resolution) || 1;
    const d = Math.min(6, Math.max(1, Math.ceil(-Math.log10(res)) + 1));
    return `${num(x, d)} m`;
  }
  function geometry() {
    const s = state.session, m = state.maps[0] || {};
    return s ? { resolution: s.resolution || 1, originX: s.originX || 0, originY: s.originY || 0 }
             : { resolution: m.resolution || 1, originX: m.origin_x || 0, originY: m.origin_y || 0 };
  }
  function world(cell) {
    const g = geometry(), rows = state.maps[0] ? state.maps[0].rows.length : 0;
    return { x: g.originX + (cell.col + 0.5) * g.resolution, y: g.originY + (rows - cell.row - 0.5) * g.resolution };
  }

  // --- maps -------------------------------------------------------------------------------

  function mapsChanged() {
    state.maps.forEach((m) => { if (!m.blocked) m.blocked = RP.view.blockedOf(m.rows); });
    RP.view.setMaps(state.maps, geometry());
    const base = $("layer-base"), keep = base.value;
    base.replaceChildren(new Option("P(blocked) heat map", "heat"));
    state.maps.forEach((m, i) => base.add(new Option(`hypothesis ${i}: ${m.name}`, `hyp:${i}`)));
    base.add(new Option("none", "none"));
    base.value = [...base.options].some((o) => o.value === keep) ? keep : "heat";
    RP.view.setLayer("base", base.value);
  }

  async function addFiles(files) {
    clearErrors();
    let loaded;
    try {
      loaded = await RP.maps.readFiles(files);
    } catch (e) {
      showError(e, "err-files");
      return;
    }
    if (state.session && state.session.attached) { state.maps = []; state.session = null; }
    for (const m of loaded) {
      const ref = state.maps[0] || loaded[0];
      if (m.rows.length !== ref.rows.length || m.rows[0].length !== ref.rows[0].length) {
        showError(new Error(`${m.name}: ${m.rows.length} x ${m.rows[0].length} cells, but the ` +
                            `maps have ${ref.rows.length} rows x ${ref.rows[0].length} cols`), "err-files");
        return;
      }
    }
    loaded.forEach((m) => state.maps.push({ weight: 1, ...m }));
    forgetSessionMarks();
    state.session = null;
    forgetPlan();
    state.belief = null;
    mapsChanged();
    renderAll();
  }

  function renderHypotheses() {
    const body = $("hyp-rows");
    body.replaceChildren();
    state.maps.forEach((m, i) => {
      const tr = document.createElement("tr");
      tr.innerHTML = `<td>${i}</td><td><input class="hyp-name" type="text" aria-label="name of hypothesis ${i}"></td>` +
        `<td><input class="hyp-weight" type="text" inputmode="decimal" aria-label="weight of hypothesis ${i}">` +
        `<span class="field-error" id="err-hyp-${i}"></span></td>` +
        `<td><button type="button" class="hyp-remove" aria-label="remove hypothesis ${i}">remove</button></td>`;
      const name = tr.querySelector(".hyp-name"), weight = tr.querySelector(".hyp-weight");
      name.value = m.name;
      weight.value = String(m.weight);
      name.addEventListener("change", () => { m.name = name.value; state.session = null; renderAll(); });
      weight.addEventListener("change", () => { m.weight = weight.value; state.session = null; renderAll(); });
      tr.querySelector(".hyp-remove").addEventListener("click", () => {
        state.maps.splice(i, 1);
        state.session = null;
        forgetPlan();
        mapsChanged();
        renderAll();
      });
      body.appendChild(tr);
    });
    const first = state.maps[0];
    $("grid-size").textContent = first ? `${first.rows.length} rows x ${first.rows[0].length} cols` : "";
  }

  // --- session, upload and attach ---------------------------------------------------------

  async function upload() {
    clearErrors();
    if (state.maps.length === 0) {
      showError(new Error("open at least one map first"), "err-files");
      return;
    }
    const bad = state.maps.findIndex((m) => !Number.isFinite(Number(m.weight)) || String(m.weight).trim() === "");
    if (bad >= 0) {
      showError(new Error(`hypothesis ${bad}: weight must be a number, got '${state.maps[bad].weight}'`), "err-upload");
      return;
    }
    const first = state.maps[0];
    const btn = $("upload-btn");
    btn.disabled = true;
    try {
      // A new upload gets a new session (the geometry may have changed); the old one goes,
      // unless it was attached (it belongs to another client).
      if (state.session && !state.session.attached) RP.api.deleteSession(state.session.sessionId).catch(() => {});
      state.session = null;
      const created = await RP.api.createSession({
        rows: first.rows.length, cols: first.rows[0].length,
        resolution: first.resolution || 1, origin_x: first.origin_x || 0,
        origin_y: first.origin_y || 0, label: "console",
      });
      const id = created.session.sessionId;
      const messages = state.maps.map((m) => ({
        hypothesis: { name: m.name, weight: Number(m.weight), rows: m.rows },
      }));
      messages[0].mode = "UPLOAD_MODE_REPLACE";
      messages[0].normalise_weights = $("normalise").checked;
      const uploaded = await RP.api.upload(id, messages);
      state.session = uploaded.session;
      state.session.hypotheses.forEach((h, i) => { if (state.maps[i]) state.maps[i].weight = h.weight; });
      state.belief = null;
      setBelief(state.session.belief, "upload");
      forgetPlan();
      RP.view.setMaps(state.maps, geometry());
      renderAll();
      listSessions();
    } catch (e) {
      showError(e, "err-upload");
    } finally {
      btn.disabled = false;
    }
  }

  async function listSessions() {
    const select = $("session-list"), keep = select.value;
    try {
      const all = [];
      let token = "";
      for (let page = 0; page < 10; page++) {
        const resp = await RP.api.listSessions(token);
        all.push(...(resp.sessions || []));
        token = resp.nextPageToken;
        if (!token) break;
      }
      select.replaceChildren();
      if (all.length === 0) select.add(new Option("(no sessions)", ""));
      for (const s of all) {
        const text = `${s.label || "(no label)"} · ${s.sessionId.slice(0, 8)} · ${s.rows} x ${s.cols} cells · ` +
                     `${s.hypotheses.length} hyp · ${num(s.resolution, 3)} m/cell`;
        select.add(new Option(text, s.sessionId));
      }
      if ([...select.options].some((o) => o.value === keep)) select.value = keep;
      else if (state.session) select.value = state.session.sessionId;
      select.dataset.count = String(all.length);
      $("err-sessions").textContent = "";
    } catch (e) {
      $("err-sessions").textContent = `${e.status}: ${e.message}`;
    }
  }

  // Shows a session made anywhere (another client, the CLI): its maps come from GetSession with
  // rows, its belief and known cells with it; mission.js then follows its events.
  async function attach(id) {
    clearErrors();
    if (!id) return void ($("err-sessions").textContent = "pick a session first");
    const btn = $("attach-btn");
    btn.disabled = true;
    try {
      const resp = await RP.api.getSession(id, { include_rows: true, include_known_rows: true });
      loadSession(resp.session);
      state.marks = { start: null, goal: null };
      renderAll();
      RP.view.fit();
    } catch (e) {
      $("err-sessions").textContent = `${e.status}: ${e.message}`;
    } finally {
      btn.disabled = false;
    }
  }

  function loadSession(session) {
    forgetSessionMarks();
    state.session = { ...session, attached: true };
    state.maps = session.hypotheses.map((h) => ({ name: h.name, weight: h.weight, rows: h.rows || [] }));
    state.maps.forEach((m) => { m.resolution = session.resolution; m.origin_x = session.originX; m.origin_y = session.originY; });
    if (state.maps.some((m) => m.rows.length !== session.rows)) state.maps = [];
    forgetPlan();
    mapsChanged();
    state.belief = null;
    setBelief(session.belief, "attach");
    RP.view.setKnown(session.belief && session.belief.knownRows);
  }

  // The map set changed under us (an upload by another client): load it again.
  async function reloadSession() {
    if (!state.session) return;
    try {
      const resp = await RP.api.getSession(state.session.sessionId, { include_rows: true, include_known_rows: true });
      const attached = state.session.attached;
      loadSession(resp.session);
      state.session.attached = attached;
      renderAll();
    } catch (e) {
      $("err-sessions").textContent = `${e.status}: ${e.message}`;
    }
  }

  // Known cells (the overlay of every observation) come from GetSession; one call in flight.
  let knownBusy = false, knownAgain = false;
  async function refreshKnown() {
    if (!state.session) return;
    if (knownBusy) { knownAgain = true; return; }
    knownBusy = true;
    try {
      const id = state.session.sessionId;
      const resp = await RP.api.getSession(id, { include_known_rows: true });
      if (state.session && state.session.sessionId === id) {
        RP.view.setKnown(resp.session.belief && resp.session.belief.knownRows);
        Object.assign(state.session, { expiresUnixMs: resp.session.expiresUnixMs });
      }
    } catch (e) {
      // The stream tells us when the session goes.
    } finally {
      knownBusy = false;
      if (knownAgain) { knownAgain = false; refreshKnown(); }
    }
  }

  // --- belief and staleness ---------------------------------------------------------------

  // A new BeliefInfo from anywhere (upload, attach, Observe answer, events stream).
  function setBelief(belief, source) {
    if (!belief) return;
    const gen = Number(belief.generation);
    if (state.belief && Number(state.belief.generation) > gen) return;  // an older answer
    state.belief = belief;
    state.posterior = state.session ? { sessionId: state.session.sessionId, generation: gen,
                                        hypotheses: belief.hypotheses || [] } : null;
    if (state.plan && state.planBelief !== null && gen !== state.planBelief && !state.busy)
      state.stale = { from: state.planBelief, to: gen, source };
    const weights = belief.active ? (belief.hypotheses || []).map((h) => h.weight)
                                  : state.maps.map((m) => Number(m.weight) || 0);
    if (weights.length === state.maps.length) RP.view.setWeights(weights, belief.active ? "posterior" : "prior");
  }

  function onStreamBelief(ev) {
    const b = ev.beliefChanged;
    if (!state.session || ev.sessionId !== state.session.sessionId) return;
    if (b.reason === "BELIEF_CHANGE_REASON_MAP_SET_REPLACED" &&
        String(b.sessionGeneration) !== String(state.session.generation)) {
      reloadSession();
      return;
    }
    setBelief(b.belief, b.reason === "BELIEF_CHANGE_REASON_OBSERVE" ? "an observation" : "a belief change");
    if (b.reason !== "BELIEF_CHANGE_REASON_CURRENT") refreshKnown();
    renderSide();
  }

  function forgetPlan() {
    state.plan = null;
    state.planBelief = null;
    state.stale = null;
  }

  // A different map set (opened, attached, reloaded): nothing of the old one stays.
  function forgetSessionMarks() {
    state.observeAt = null;
    $("observe-cell").textContent = "not set";
    $("plan-busy").textContent = "";
  }

  // --- plan -------------------------------------------------------------------------------

  function planRequest() {
    return {
      start: state.marks.start, goal: state.marks.goal,
      strategy: $("strategy").value, map_index: Number($("map-index").value) || 0,
      include_baselines: $("baselines").checked,
      options: { gamma: Number($("gamma").value) || 0, repair: $("repair").value,
                 connectivity: $("connectivity").value },
    };
  }

  // Busy state of a long call: the button disabled, Cancel enabled, the elapsed time shown.
  function startBusy(what, button, cancel, label) {
    const controller = new AbortController();
    const t0 = performance.now();
    button.disabled = true;
    cancel.disabled = false;
    document.body.classList.add("busy");
    const tick = () => { label.textContent = `${what}… ${((performance.now() - t0) / 1000).toFixed(1)} s`; };
    tick();
    const timer = setInterval(tick, 100);
    const onCancel = () => controller.abort();
    cancel.addEventListener("click", onCancel);
    return {
      controller,
      done(text) {
        clearInterval(timer);
        cancel.removeEventListener("click", onCancel);
        button.disabled = false;
        cancel.disabled = true;
        document.body.classList.remove("busy");
        label.textContent = text === undefined ? `${((performance.now() - t0) / 1000).toFixed(2)} s` : text;
      },
      seconds: () => (performance.now() - t0) / 1000,
    };
  }

  async function plan() {
    clearErrors();
    if (!state.session) return showError(new Error("create the session and upload first"), "err-upload");
    if (!state.marks.start) return showError(new Error("start: click a cell on the map"), "err-start");
    if (!state.marks.goal) return showError(new Error("goal: click a cell on the map"), "err-goal");
    // Nothing of the previous plan stays while this one runs or after it fails.
    forgetPlan();
    const busy = startBusy("planning", $("plan-btn"), $("plan-cancel"), $("plan-busy"));
    state.busy = busy;
    renderAll();
    try {
      const resp = await RP.api.plan(state.session.sessionId, planRequest(), busy.controller.signal);
      state.plan = resp;
      state.planBelief = resp.belief ? Number(resp.belief.beliefGeneration)
                                     : state.belief ? Number(state.belief.generation) : 0;
      busy.done(`planned in ${num(busy.seconds(), 2)} s`);
    } catch (e) {
      forgetPlan();
      if (e.status === "CANCELLED") busy.done(`cancelled after ${num(busy.seconds(), 1)} s`);
      else { busy.done(""); showError(e, "err-plan"); }
    } finally {
      state.busy = null;
    }
    renderAll();
  }

  function onCell(cell) {
    const mode = document.querySelector("input[name=click]:checked").value;
    if (mode === "observe") { $("observe-cell").textContent = cellText(cell); state.observeAt = cell; return; }
    state.marks[mode] = cell;
    if (mode === "start") document.querySelector("input[name=click][value=goal]").checked = true;
    renderAll();
  }

  // Observe: shown only when the server lists the :observe route. The robot stands at
  // the start mark (else at the observed cell).
  async function observeCell() {
    clearErrors();
    if (!state.session || !state.observeAt) return showError(new Error("click a cell to observe"), "err-observe");
    const key = $("observe-kind").value === "blocked" ? "blocked_cells" : "free_cells";
    try {
      const resp = await RP.api.observe(state.session.sessionId,
                                        { robot: state.marks.start || state.observeAt, [key]: [state.observeAt] });
      setBelief(resp.belief, "this page's observation");
      refreshKnown();
      renderSide();
    } catch (e) {
      showError(e, "err-observe");
    }
  }

  // --- warnings ---------------------------------------------------------------------------

  // Hypotheses in which `cell` is blocked, with their share of the current weight.
  function blockedIn(cell) {
    if (!cell || state.maps.length === 0) return null;
    const cols = state.maps[0].rows[0].length, k = cell.row * cols + cell.col;
    const names = [];
    state.maps.forEach((m, i) => { if (m.blocked && m.blocked[k]) names.push(`${i}: ${m.name}`); });
    return { names, p: RP.view.probability(k), of: state.maps.length };
  }

  function markWarnings() {
    const out = [];
    for (const which of ["start", "goal"]) {
      const b = blockedIn(state.marks[which]);
      if (b && b.names.length)
        out.push(`${which} ${cellText(state.marks[which])} is blocked in ${b.names.length} of ${b.of} ` +
                 `maps (${b.names.join(", ")}; P(blocked) = ${num(b.p, 2)})`);
    }
    return out;
  }

  const USE = {
    HYPOTHESIS_USE_NEGLIGIBLE: "negligible posterior",
    HYPOTHESIS_USE_ROBOT_CELL_BLOCKED: "the robot's cell is blocked in it",
    HYPOTHESIS_USE_GOAL_UNREACHABLE: "the goal cannot be reached in it (with the known cells)",
  };
  function planWarnings(p) {
    const out = [];
    if (p.belief) {
      const b = p.belief;
      if (b.beliefFallback) out.push(`no usable hypothesis: planned on the known world (${b.fallbackReason})`);
      if (b.strategyFallback) out.push(`the requested strategy had no path; planned by ${b.planner}`);
      const left = (b.hypotheses || []).filter((h) => h.use && h.use !== "HYPOTHESIS_USE_USED");
      for (const h of left) {
        const m = state.maps[h.index];
        out.push(`hypothesis ${h.index}${m ? ": " + m.name : ""} left out of the plan: ${USE[h.use] || h.use}`);
      }
    }
    if (p.primary && !p.primary.hasPath) out.push(`${p.primary.label}: no path (${p.primary.statusMessage})`);
    for (const r of p.baselines || []) if (!r.hasPath) out.push(`baseline ${r.label}: no path`);
    return out;
  }

  // --- side panel -------------------------------------------------------------------------

  // Belief bars into `box`: [{name, weight}] (prior weights from the session; the posterior
  // after an Observe or a live event; a simulated mission's trace).
  function renderBelief(box, entries) {
    box.replaceChildren();
    for (const h of entries) {
      const w = Number(h.posteriorWeight !== undefined ? h.posteriorWeight : h.weight);
      const row = document.createElement("div");
      row.className = "belief-row";
      row.innerHTML = `<span class="belief-name"></span><span class="belief-bar"><span></span></span>` +
                      `<span class="belief-value"></span>`;
      row.querySelector(".belief-name").textContent = h.name;
      row.querySelector(".belief-name").title = h.name;
      row.querySelector(".belief-bar span").style.width = `${Math.max(0, Math.min(1, w)) * 100}%`;
      row.querySelector(".belief-value").textContent = w.toFixed(3);
      box.appendChild(row);
    }
  }

  function facts(dl, pairs) {
    dl.replaceChildren();
    for (const [k, v, id] of pairs) {
      const dt = document.createElement("dt"), dd = document.createElement("dd");
      dt.textContent = k;
      dd.textContent = v;
      if (id) dd.id = id;
      dl.append(dt, dd);
    }
  }

  function renderSession() {
    const s = state.session;
    $("session-info").textContent = s
      ? `session ${s.sessionId}${s.attached ? " (attached)" : ""}: ${s.hypotheses.length} hypotheses, ` +
        `generation ${s.generation}, ${s.fixedCells} fixed and ${s.randomCells} random obstacle cells`
      : state.maps.length ? "not uploaded" : "no maps: open files or attach to a session";
    if (!s) return facts($("session-facts"), []);
    const b = state.belief || {};
    const res = s.resolution || 1;
    const info = RP.view.info();
    facts($("session-facts"), [
      ["label", s.label || "(none)"],
      ["size", `${s.rows} rows x ${s.cols} cols (${num(s.cols * res, 2)} m x ${num(s.rows * res, 2)} m)`, "fact-size"],
      ["resolution", `${+Number(res).toPrecision(6)} m/cell`, "fact-resolution"],
      ["origin", `x ${metres(s.originX || 0)}, y ${metres(s.originY || 0)} (lower-left corner)`, "fact-origin"],
      ["hypotheses", `${s.hypotheses.length}`, "fact-hypotheses"],
      ["map set generation", `${s.generation}`, "fact-generation"],
      ["belief generation", b.generation !== undefined ? `${b.generation}${b.active ? " (active)" : " (prior)"}` : "–", "fact-belief-generation"],
      ["known cells", b.knownCells !== undefined ? `${b.knownCells} (${b.knownFreeCells} free, ${b.knownBlockedCells} blocked)` : "–"],
      ["mismatch eps", `${num(s.mismatchFactor, 3)} (probability)`],
      ["expires", s.expiresUnixMs ? `in ${Math.max(0, Math.round((Number(s.expiresUnixMs) - Date.now()) / 60000))} min` : "–"],
      ["map redraws", `${info.stats.baseBuilds} bitmaps, ${info.stats.draws} frames (this page)`],
    ]);
  }

  function renderPlan() {
    const p = state.plan;
    $("plan-note").textContent = p && p.note ? p.note : "";
    const warnings = $("plan-warnings");
    warnings.replaceChildren();
    for (const w of p ? planWarnings(p) : []) {
      const li = document.createElement("li");
      li.textContent = w;
      warnings.appendChild(li);
    }
    warnings.dataset.count = String(warnings.children.length);
    const table = $("metrics");
    table.replaceChildren();
    $("metrics-caption").textContent = "";
    if (!p) return facts($("plan-summary"), []);
    const r = p.primary, s = r.summary || {};
    const pairs = [["strategy", r.label + (r.autoPick ? ` (picked ${r.autoPick})` : "")]];
    if (r.hasPath) {
      pairs.push(["L_p planning", metres(s.planningLength)], ["L_w expected", metres(s.weightedLength)]);
      if (!p.belief) {
        pairs.push(["B clairvoyant", metres(p.clairvoyantBound)], ["R redundancy", `${num(s.redundancyPercent, 1)} %`],
                   ["G gap to B", `${num(s.gapPercent, 1)} %`], ["CP mean", `${num(s.closenessMeanPercent, 1)} %`],
                   ["CEV weighted", `${num(s.cevWeighted, 3)} (0-1)`]);
      }
      pairs.push(["path", `${r.planningPath.length} cells, ${r.planningTurns ? r.planningTurns.turns : 0} turns`]);
    }
    pairs.push(["search", `${r.expansions} expansions, ${num(r.seconds * 1000, 1)} ms`],
               ["call", `${num(p.serverSeconds * 1000, 1)} ms on the server`]);
    if (p.belief) pairs.push(["under belief", `generation ${p.belief.beliefGeneration}, planner ${p.belief.planner}`]);
    facts($("plan-summary"), pairs);
    const head = ["strategy", "L_p (m)", "L_w (m)", "G (%)", "time (ms)"];
    const tr = table.createTHead().insertRow();
    head.forEach((h) => { const th = document.createElement("th"); th.textContent = h; tr.appendChild(th); });
    const body = table.createTBody();
    [p.primary, ...(p.baselines || [])].forEach((x, k) => {
      const row = body.insertRow();
      if (k === 0) row.className = "primary";
      const m = x.summary || {};
      const cells = x.hasPath
        ? [x.label, num(m.planningLength, 2), num(m.weightedLength, 2), p.belief ? "–" : num(m.gapPercent, 1), num(x.seconds * 1000, 1)]
        : [x.label, "no path", "", "", num(x.seconds * 1000, 1)];
      cells.forEach((v) => { row.insertCell().textContent = String(v); });
      if (!x.hasPath) row.title = x.statusMessage;
    });
    const moves = `${String(p.connectivity).replace("CONNECTIVITY_", "").toLowerCase()}-connected`;
    const caption = $("metrics-caption");
    caption.textContent = p.belief ? `planned under the belief from the start cell; ${moves}` :
      `B = ${metres(p.clairvoyantBound)}; repair ${String(p.repair).replace("REPAIR_RULE_", "").toLowerCase()}, ${moves}`;
    caption.title = p.cevSet ? `CEV: ${p.cevSet}` : "";
  }

  function renderStale() {
    const mark = $("stale-mark");
    const st = state.stale;
    mark.hidden = !st;
    mark.dataset.stale = st ? "true" : "false";
    mark.textContent = st ? `Plan is stale: ${st.source} moved the belief (generation ${st.from} → ${st.to}). Plan again.` : "";
    $("plan-section").classList.toggle("stale", !!st);
  }

  function renderHover(cell) {
    const box = $("hover");
    if (!cell || state.maps.length === 0) {
      box.replaceChildren();
      const s = document.createElement("span");
      s.className = "muted";
      s.textContent = "hover the map";
      box.appendChild(s);
      delete box.dataset.row;
      return;
    }
    const w = world(cell), cols = state.maps[0].rows[0].length, k = cell.row * cols + cell.col;
    const info = RP.view.info(), known = RP.view.model.known;
    const kind = info.weightKind;
    box.dataset.row = String(cell.row);
    box.dataset.col = String(cell.col);
    box.dataset.x = String(w.x);
    box.dataset.y = String(w.y);
    const lines = [
      ["cell", `row ${cell.row}, col ${cell.col}`, "hover-cell"],
      ["world", `x ${metres(w.x)}, y ${metres(w.y)}`, "hover-world"],
      ["P(blocked)", `${num(RP.view.probability(k), 3)} (${kind} weights)`, "hover-p"],
      ["known", known ? ["unknown", "observed free", "observed blocked"][known[k]] : "nothing observed", "hover-known"],
    ];
    box.replaceChildren();
    const dl = document.createElement("dl");
    facts(dl, lines);
    box.appendChild(dl);
    const table = document.createElement("table");
    table.id = "hover-hyps";
    const head = table.createTHead().insertRow();
    ["map", `${kind} w`, "cell"].forEach((h) => { const th = document.createElement("th"); th.textContent = h; head.appendChild(th); });
    const body = table.createTBody();
    state.maps.forEach((m, i) => {
      const row = body.insertRow();
      row.insertCell().textContent = `${i}: ${m.name}`;
      row.insertCell().textContent = num(info.weights[i], 3);
      const c = row.insertCell();
      c.textContent = m.blocked[k] ? "blocked" : "free";
      c.className = m.blocked[k] ? "blocked" : "free";
    });
    box.appendChild(table);
  }

  function renderLegend() {
    const C = RP.view.colours, L = RP.view.layers;
    const box = $("legend");
    box.replaceChildren();
    const rgb = (a) => `rgb(${a.join(",")})`;
    const items = [];
    if (L.base === "heat") items.push(["ramp", "P(blocked) 0 → 1"]);
    else if (L.base !== "none") items.push(["box", "blocked in this map", rgb(C.blocked)]);
    if (L.fixed) items.push(["box", "fixed (blocked in all)", rgb(C.fixed)]);
    if (L.known) items.push(["box", "observed free", "rgb(140,205,185)"], ["box", "observed blocked", rgb(C.knownBlocked)]);
    if (L.fused) items.push(["line", "fused path", C.fused]);
    if (L.repairs) items.push(["dash", "repairs (obs paths)", C.repair]);
    if (L.optimal) items.push(["dot", "optimal per map", C.optimal]);
    if (L.robot) items.push(["robot", "robot + driven path", C.robot]);
    items.push(["start", "start", C.start], ["goal", "goal", C.goal]);
    for (const [kind, label, colour] of items) {
      const item = document.createElement("span");
      item.className = "legend-item";
      const sw = document.createElement("span");
      sw.className = `swatch ${kind}`;
      if (colour) sw.style.setProperty("--c", colour);
      item.append(sw, document.createTextNode(label));
      box.appendChild(item);
    }
  }

  function renderSide() {
    renderSession();
    const s = state.session;
    const b = state.belief;
    const entries = b && b.active && b.hypotheses && b.hypotheses.length === state.maps.length ? b.hypotheses
      : s ? s.hypotheses : state.maps.map((m) => ({ name: m.name, weight: Number(m.weight) || 0 }));
    $("belief-kind").textContent = b && b.active ? "(posterior)" : "(prior weights)";
    renderBelief($("belief"), entries);
    renderStale();
    renderPlan();
  }

  function renderAll() {
    renderHypotheses();
    $("start-cell").textContent = cellText(state.marks.start);
    $("goal-cell").textContent = cellText(state.marks.goal);
    const warn = markWarnings();
    $("mark-warning").textContent = warn.join("; ");
    RP.view.setOverlay({ plan: state.plan, start: state.marks.start, goal: state.marks.goal });
    renderSide();
    renderLegend();
    RP.mission.update();
  }

  // --- wiring -----------------------------------------------------------------------------

  function wireToolbar() {
    $("layer-base").addEventListener("change", (e) => { RP.view.setLayer("base", e.target.value); renderLegend(); });
    for (const name of ["fixed", "known", "fused", "repairs", "optimal", "robot"])
      $(`layer-${name}`).addEventListener("change", (e) => { RP.view.setLayer(name, e.target.checked); renderLegend(); });
    $("zoom-in").addEventListener("click", () => RP.view.zoomCentre(1.5));
    $("zoom-out").addEventListener("click", () => RP.view.zoomCentre(1 / 1.5));
    $("zoom-fit").addEventListener("click", () => RP.view.fit());
  }

  async function init() {
    $("file-input").addEventListener("change", (e) => { addFiles(e.target.files); e.target.value = ""; });
    const drop = $("drop-zone");
    drop.addEventListener("dragover", (e) => { e.preventDefault(); drop.classList.add("over"); });
    drop.addEventListener("dragleave", () => drop.classList.remove("over"));
    drop.addEventListener("drop", (e) => {
      e.preventDefault();
      drop.classList.remove("over");
      addFiles(e.dataTransfer.files);
    });
    // The whole page takes dropped files too (the map view is the biggest target).
    document.body.addEventListener("dragover", (e) => e.preventDefault());
    document.body.addEventListener("drop", (e) => {
      if (drop.contains(e.target) || !e.dataTransfer || !e.dataTransfer.files.length) return;
      e.preventDefault();
      addFiles(e.dataTransfer.files);
    });
    $("clear-maps").addEventListener("click", () => {
      state.maps = []; state.session = null; state.belief = null; forgetPlan(); mapsChanged(); renderAll();
    });
    $("upload-btn").addEventListener("click", upload);
    $("plan-btn").addEventListener("click", plan);
    $("observe-btn").addEventListener("click", observeCell);
    $("sessions-refresh").addEventListener("click", listSessions);
    $("attach-btn").addEventListener("click", () => attach($("session-list").value));
    let token = "";
    $("token").addEventListener("change", (e) => { token = e.target.value.trim(); RP.api.setToken(token); listSessions(); });
    RP.view.init($("map-wrap"), {
      onCell,
      onHover: renderHover,
      onViewChange: () => { $("zoom-level").textContent = `${+RP.view.info().scale.toPrecision(3)} px/cell`; },
    });
    wireToolbar();
    $("zoom-level").textContent = "– px/cell";
    try {
      const caps = await RP.api.capabilities();
      state.capabilities = caps.routes.map((r) => r.path);
    } catch (e) {
      state.capabilities = [];
    }
    $("observe-section").hidden = !state.capabilities.some((p) => p.endsWith(":observe"));
    RP.mission.init({ state, renderBelief, showError, clearErrors, cellText, startBusy, num, metres,
                      onStreamBelief, token: () => token }, state.capabilities);
    mapsChanged();
    renderAll();
    listSessions();
    document.body.dataset.ready = "true";
    RP.view.fit();
  }

  document.addEventListener("DOMContentLoaded", init);
  return { state, fieldForMessage, attach, listSessions, world };
})();
