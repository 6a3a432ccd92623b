// The console page: open maps, name and weigh them, create a session and upload, click start and
// goal, plan, and show the panels (draw.js), the metrics table and the belief. Server errors are
// shown next to the field their message names (fieldForMessage).
"use strict";

window.RP = window.RP || {};

RP.app = (function () {
  const $ = (id) => document.getElementById(id);
  const state = {
    maps: [],          // [{name, weight, rows, resolution?, origin_x?, origin_y?}]
    session: null,     // SessionInfo of the uploaded session (null: not uploaded yet)
    marks: { start: null, goal: null },
    plan: null,        // The last PlanResponse
    capabilities: [],  // Route paths the server offers (GET /v1/capabilities)
    posterior: null,   // {sessionId, generation, hypotheses} of the last Observe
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

  // --- maps -------------------------------------------------------------------------------

  async function addFiles(files) {
    clearErrors();
    let loaded;
    try {
      loaded = await RP.maps.readFiles(files);
    } catch (e) {
      showError(e, "err-files");
      return;
    }
    for (const m of loaded) {
      const ref = state.maps[0] || loaded[0];
      if (m.rows.length !== ref.rows.length || m.rows[0].length !== ref.rows[0].length) {
        showError(new Error(`${m.name}: ${m.rows.length} x ${m.rows[0].length} cells, but the ` +
                            `maps have ${ref.rows.length} rows x ${ref.rows[0].length} cols`), "err-files");
        return;
      }
    }
    loaded.forEach((m) => state.maps.push({ weight: 1, ...m }));
    state.session = null;
    state.plan = null;
    renderAll();
  }

  function renderHypotheses() {
    const body = $("hyp-rows");
    body.replaceChildren();
    state.maps.forEach((m, i) => {
      const tr = document.createElement("tr");
      tr.innerHTML = `<td>${i}</td><td><input class="hyp-name" type="text"></td>` +
        `<td><input class="hyp-weight" type="text" inputmode="decimal"><span class="field-error" ` +
        `id="err-hyp-${i}"></span></td><td><button type="button" class="hyp-remove">remove</button></td>`;
      const name = tr.querySelector(".hyp-name"), weight = tr.querySelector(".hyp-weight");
      name.value = m.name;
      weight.value = String(m.weight);
      name.addEventListener("change", () => { m.name = name.value; state.session = null; });
      weight.addEventListener("change", () => { m.weight = weight.value; state.session = null; });
      tr.querySelector(".hyp-remove").addEventListener("click", () => {
        state.maps.splice(i, 1);
        state.session = null;
        state.plan = null;
        renderAll();
      });
      body.appendChild(tr);
    });
    const first = state.maps[0];
    $("grid-size").textContent = first ? `${first.rows.length} rows x ${first.rows[0].length} cols` : "";
  }

  // --- session and upload -----------------------------------------------------------------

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
    try {
      // A new upload gets a new session (the geometry may have changed); the old one goes.
      if (state.session) RP.api.deleteSession(state.session.sessionId).catch(() => {});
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
      state.plan = null;
      renderAll();
    } catch (e) {
      showError(e, "err-upload");
    }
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

  async function plan() {
    clearErrors();
    if (!state.session) return showError(new Error("create the session and upload first"), "err-upload");
    if (!state.marks.start) return showError(new Error("start: click a cell on a map"), "err-start");
    if (!state.marks.goal) return showError(new Error("goal: click a cell on a map"), "err-goal");
    try {
      state.plan = await RP.api.plan(state.session.sessionId, planRequest());
      renderAll();
    } catch (e) {
      showError(e, "err-plan");
    }
  }

  function onCell(cell) {
    const mode = document.querySelector("input[name=click]:checked").value;
    if (mode === "observe") { $("observe-cell").textContent = cellText(cell); state.observeAt = cell; return; }
    state.marks[mode] = cell;
    if (mode === "start") document.querySelector("input[name=click][value=goal]").checked = true;
    renderAll();
  }

  // Observe: shown only when the server lists the :observe route. The robot stands at
  // the start mark (else at the observed cell); the posterior is kept for this session's map set.
  async function observeCell() {
    clearErrors();
    if (!state.session || !state.observeAt) return showError(new Error("click a cell to observe"), "err-observe");
    const key = $("observe-kind").value === "blocked" ? "blocked_cells" : "free_cells";
    try {
      const resp = await RP.api.observe(state.session.sessionId,
                                        { robot: state.marks.start || state.observeAt, [key]: [state.observeAt] });
      state.posterior = { sessionId: resp.sessionId, generation: resp.sessionGeneration,
                          hypotheses: (resp.belief && resp.belief.hypotheses) || [] };
      renderBelief($("belief"), state.posterior.hypotheses);
    } catch (e) {
      showError(e, "err-observe");
    }
  }

  // --- tables -----------------------------------------------------------------------------

  const cellText = (c) => (c ? `(row ${c.row}, col ${c.col})` : "not set");
  const num = (x, d) => (x === undefined || x === null ? "" : Number(x).toFixed(d));

  function renderMetrics() {
    const table = $("metrics");
    table.replaceChildren();
    if (!state.plan) return;
    const head = ["strategy", "path", "L_p (m)", "L_w (m)", "R (%)", "G (%)", "CP mean (%)",
                  "CEV (w)", "turns", "expansions", "time (ms)"];
    const tr = table.createTHead().insertRow();
    head.forEach((h) => { const th = document.createElement("th"); th.textContent = h; tr.appendChild(th); });
    const body = table.createTBody();
    [state.plan.primary, ...(state.plan.baselines || [])].forEach((r, k) => {
      const row = body.insertRow();
      if (k === 0) row.className = "primary";
      const s = r.summary || {};
      const cells = r.hasPath
        ? [r.label, "yes", num(s.planningLength, 2), num(s.weightedLength, 2),
           num(s.redundancyPercent, 2), num(s.gapPercent, 2), num(s.closenessMeanPercent, 1),
           num(s.cevWeighted, 3), r.planningTurns ? r.planningTurns.turns : "",
           r.expansions, num(r.seconds * 1000, 1)]
        : [r.label, `no: ${r.statusMessage}`, "", "", "", "", "", "", "", r.expansions, num(r.seconds * 1000, 1)];
      cells.forEach((v) => { row.insertCell().textContent = String(v); });
    });
    $("metrics-caption").textContent =
      `clairvoyant bound B = ${num(state.plan.clairvoyantBound, 2)} m, repair ${state.plan.repair}, ` +
      `${state.plan.connectivity}; ${state.plan.cevSet}`;
  }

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
      row.querySelector(".belief-bar span").style.width = `${Math.max(0, Math.min(1, w)) * 100}%`;
      row.querySelector(".belief-value").textContent = w.toFixed(3);
      box.appendChild(row);
    }
  }

  function renderAll() {
    renderHypotheses();
    const weights = state.session ? state.session.hypotheses : null;
    const maps = state.maps.map((m, i) => ({ ...m, weight: weights && weights[i] ? weights[i].weight : Number(m.weight) || 0 }));
    RP.draw.render($("panels"), maps, state.plan, state.marks, onCell);
    RP.draw.legend($("legend"), maps, state.plan);
    $("start-cell").textContent = cellText(state.marks.start);
    $("goal-cell").textContent = cellText(state.marks.goal);
    $("session-info").textContent = state.session
      ? `session ${state.session.sessionId}: ${state.session.hypotheses.length} hypotheses, ` +
        `generation ${state.session.generation}, ${state.session.fixedCells} fixed and ` +
        `${state.session.randomCells} random obstacle cells` : "not uploaded";
    $("plan-note").textContent = state.plan && state.plan.note ? state.plan.note : "";
    renderMetrics();
    const p = state.posterior;
    const posterior = p && state.session && p.sessionId === state.session.sessionId &&
                      String(p.generation) === String(state.session.generation) ? p.hypotheses : null;
    if (posterior || weights) renderBelief($("belief"), posterior || weights); else $("belief").replaceChildren();
    RP.mission.update();
  }

  // --- wiring -----------------------------------------------------------------------------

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
    $("clear-maps").addEventListener("click", () => { state.maps = []; state.session = null; state.plan = null; renderAll(); });
    $("upload-btn").addEventListener("click", upload);
    $("plan-btn").addEventListener("click", plan);
    $("observe-btn").addEventListener("click", observeCell);
    let token = "";
    $("token").addEventListener("change", (e) => { token = e.target.value.trim(); RP.api.setToken(token); });
    try {
      const caps = await RP.api.capabilities();
      state.capabilities = caps.routes.map((r) => r.path);
    } catch (e) {
      state.capabilities = [];
    }
    $("observe-section").hidden = !state.capabilities.some((p) => p.endsWith(":observe"));
    RP.mission.init({ state, renderBelief, showError, clearErrors, cellText, token: () => token },
                    state.capabilities);
    document.body.dataset.ready = "true";
    renderAll();
  }

  document.addEventListener("DOMContentLoaded", init);
  return { state, fieldForMessage };
})();
