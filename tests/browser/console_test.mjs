// Drives the console (server/src/http/console) in headless Chromium through puppeteer-core, against a
// running rescueplan-server: opens two MovingAI maps through the page's file input, shows a bad
// weight's message beside that weight, uploads, clicks start and goal on the one map view (a
// canvas), shows the start == goal message beside start, plans, and checks that the drawn
// planning path has as many cells as the server's response, observes a cell the two maps disagree
// on and checks the belief bars show the posterior, follows the live view of the events stream,
// runs a simulated mission and steps its playback; checks the layer toggles by the canvas'
// pixels, zoom and pan (wheel, drag, keyboard) by the view's transform, the hover readout; then
// attaches to a session another client (this script, with fetch) made, checks its size,
// resolution, origin and the readout's world metres, a blocked goal's warning, the stale mark
// after the other client observes, and finally drops a ROS .yaml + .pgm pair and a text-rows file
// on the page and checks the rows the session got. Screenshots go to OUT_DIR (console.png,
// zoomed.png, attached.png, stale.png, warning.png). Started by console_test.sh (it owns the
// server).
// Usage: node console_test.mjs CONSOLE_URL SOURCE_DIR OUT_DIR CHROMIUM
import puppeteer from "puppeteer-core";
import fs from "node:fs";
import path from "node:path";

const [url, src, out, chromium] = process.argv.slice(2);
const STEP_MS = 30000;
// The whole run is bounded; on expiry the process exits non-zero (console_test.sh cleans up).
const guard = setTimeout(() => { console.error("FAIL: browser test over 180 s"); process.exit(1); }, 180000);

function check(ok, what) {
  if (!ok) throw new Error("check failed: " + what);
  console.log("ok: " + what);
}

// Clicks the centre of cell (row, col) on the map view (the page says where the cell is drawn).
async function clickCell(page, row, col) {
  const p = await page.evaluate((r, c) => RP.view.cellToClient(r, c), row, col);
  await page.mouse.click(p.x, p.y);
}

// Two animation frames: the view draws on the next one after a change.
const frames = (page) => page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
const viewInfo = (page) => page.evaluate(() => RP.view.info());

// The canvas pixel [r, g, b] at the centre of cell (row, col), as drawn now.
async function pixelAt(page, row, col) {
  return page.evaluate((r, c) => {
    RP.view.drawNow();
    const canvas = document.getElementById("map-canvas");
    const p = RP.view.cellToClient(r, c), box = canvas.getBoundingClientRect();
    const k = canvas.width / box.width;
    const d = canvas.getContext("2d").getImageData(Math.floor((p.x - box.left) * k), Math.floor((p.y - box.top) * k), 1, 1).data;
    return [d[0], d[1], d[2]];
  }, row, col);
}
const hex = (h) => [1, 3, 5].map((i) => parseInt(h.slice(i, i + 2), 16));
const near = (a, b, tol = 12) => a.every((x, i) => Math.abs(x - b[i]) <= tol);

// The first cell (row-major) blocked in MovingAI map `a` and free in map `b` (same size).
function firstBlockedFree(a, b) {
  const rows = (file) => fs.readFileSync(file, "utf8").split(/\r?\n/).slice(4);
  const ra = rows(a), rb = rows(b);
  for (let r = 0; r < ra.length; ++r)
    for (let c = 0; c < ra[r].length; ++c)
      if ("@OTW".includes(ra[r][c]) && ".GS".includes((rb[r] || "")[c])) return { row: r, col: c };
  throw new Error(`no cell blocked in ${a} and free in ${b}`);
}

async function setWeight(page, index, value) {
  const sel = `#hyp-rows tr:nth-child(${index + 1}) .hyp-weight`;
  await page.$eval(sel, (input, v) => {
    input.value = v;
    input.dispatchEvent(new Event("change"));
  }, value);
}

const textOf = (page, sel) => page.$eval(sel, (e) => e.textContent);

// A ROS map_server pair (trinary: 254 free, 0 occupied, 205 unknown = blocked) and a text-rows
// map, dropped on the page as files; the session must hold exactly the expected rows.
async function dropRosAndText(page) {
  await page.click("#clear-maps");
  const width = 8, height = 6;
  const pixels = new Array(width * height).fill(254);
  for (let c = 2; c <= 5; c++) pixels[2 * width + c] = 0;
  pixels[4 * width + 6] = 205;
  const expectedRos = ["........", "........", "..####..", "........", "......#.", "........"];
  const text = "; a comment line\n.....T..\n.....@..\nS....W..\n........\n...OO...\n.......G\n";
  const expectedText = [".....#..", ".....#..", ".....#..", "........", "...##...", "........"];
  await page.evaluate(async (pixels, width, height, text) => {
    const header = `P5\n# test image\n${width} ${height}\n255\n`;
    const pgm = new Uint8Array([...new TextEncoder().encode(header), ...pixels]);
    const yaml = "image: room.pgm  # beside the yaml\nresolution: 0.05\norigin: [-1.0, 2.0, 0.0]\n" +
                 "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
    const dt = new DataTransfer();
    dt.items.add(new File([yaml], "room.yaml"));
    dt.items.add(new File([pgm], "room.pgm"));
    dt.items.add(new File([text], "rubble.txt"));
    document.getElementById("drop-zone").dispatchEvent(new DragEvent("drop", { dataTransfer: dt, bubbles: true }));
  }, pixels, width, height, text);
  await page.waitForFunction(() => document.querySelectorAll("#hyp-rows tr").length === 2, { timeout: STEP_MS });
  await page.click("#upload-btn");
  await page.waitForFunction(() => /^session [0-9a-f]{32}/.test(document.getElementById("session-info").textContent),
                             { timeout: STEP_MS });
  const session = await page.evaluate(async () => {
    const id = RP.app.state.session.sessionId;
    return (await (await fetch(`/v1/sessions/${id}?include_rows=true`)).json()).session;
  });
  check(session.rows === height && session.cols === width, "dropped maps: 6 x 8 session");
  check(Math.abs(session.resolution - 0.05) < 1e-12 && session.originX === -1 && session.originY === 2,
        "ROS resolution and origin passed to the session");
  check(JSON.stringify(session.hypotheses[0].rows) === JSON.stringify(expectedRos),
        "ROS pgm read with map_server's trinary rule: " + session.hypotheses[0].rows.join("|"));
  check(JSON.stringify(session.hypotheses[1].rows) === JSON.stringify(expectedText),
        "text rows with MovingAI characters: " + session.hypotheses[1].rows.join("|"));
}

// The live view follows the events stream: the console's own Observe (robot at the start mark)
// shows up as the robot there, then an Observe made by another client (a plain fetch, so only the
// stream can tell the page) moves the robot along the plan, extends the driven path and moves
// the belief bars.
async function liveView(page, planned, contradicting) {
  check(!(await page.$eval("#live-section", (e) => e.hidden)), "live view shown (the server lists /events)");
  const robotIs = (cell) => page.waitForFunction((c) => { const r = RP.view.info().robot; return r && r.row === c.row && r.col === c.col; },
                                                  { timeout: STEP_MS }, cell);
  await robotIs({ row: 44, col: 4 });
  const before = Number(await page.$eval("#live-status", (e) => e.dataset.events));
  check(before >= 2, `live view: the current belief and the console's observe arrived (${before} events)`);
  const next = planned[2];
  const shown = Number(await page.$eval("#belief .belief-value", (e) => e.textContent));
  const other = await page.evaluate(async (cell, blocked) => {
    const id = RP.app.state.session.sessionId;
    const res = await fetch(`/v1/sessions/${id}:observe`, {
      method: "POST", headers: { "Content-Type": "application/json" },
      body: JSON.stringify({ robot: cell, blocked_cells: [blocked] }),
    });
    return res.json();
  }, next, contradicting);
  check(other.belief && other.belief.active, "an Observe by another client answered");
  await robotIs(next);
  const driven = (await viewInfo(page)).drivenCells;
  check(driven === 2, `live view: the driven path has the two robot cells: ${driven}`);
  const after = Number(await page.$eval("#live-status", (e) => e.dataset.events));
  check(after === before + 1, `live view: one more event from the stream (${before} -> ${after})`);
  const w = other.belief.hypotheses[0].weight;
  check(Math.abs(w - shown) > 0.01, `the other client's observation moves the posterior (${shown} -> ${w.toFixed(3)})`);
  await page.waitForFunction((w) => Math.abs(Number(document.querySelector("#belief .belief-value").textContent) - w) < 1e-3,
                             { timeout: STEP_MS }, w);
  check(true, `belief bars follow the stream to ${w.toFixed(3)}`);
}

// A simulated mission in hypothesis 1's world from the start to the goal mark: the playback
// starts at step 0, steps forward by the button, and plays (bounded) to the last move.
async function simulatedMission(page) {
  check(!(await page.$eval("#simulate-section", (e) => e.hidden)), "simulate control shown (the server lists :simulate)");
  await page.select("#sim-truth", "1");
  const responded = page.waitForResponse((r) => r.url().endsWith(":simulate") && r.request().method() === "POST",
                                         { timeout: STEP_MS });
  await page.click("#sim-run");
  const sim = await (await responded).json();
  check(sim.reachedGoal && sim.drivenPath.length > 3, `simulated mission reached the goal in ${sim.steps} moves`);
  const last = sim.drivenPath.length - 1;
  await page.waitForSelector("#sim-step[data-step='0']", { timeout: STEP_MS });
  check(await textOf(page, "#sim-step") === `step 0 of ${last}`, "playback at step 0");
  const robotAt = async () => (await viewInfo(page)).robot;
  check(JSON.stringify(await robotAt()) === JSON.stringify(sim.drivenPath[0]), "robot drawn at the start");
  await page.click("#sim-forward");
  await page.click("#sim-forward");
  await page.waitForSelector("#sim-step[data-step='2']", { timeout: STEP_MS });
  check(JSON.stringify(await robotAt()) === JSON.stringify(sim.drivenPath[2]), "two steps: robot at the third cell");
  check((await viewInfo(page)).drivenCells === 3, "two steps: 3 cells driven");
  await page.click("#sim-play");
  await page.waitForSelector(`#sim-step[data-step='${last}']`, { timeout: STEP_MS });
  check(JSON.stringify(await robotAt()) === JSON.stringify(sim.drivenPath[last]), "played to the end: robot at the goal");
  check((await viewInfo(page)).drivenCells === sim.drivenPath.length,
        "played to the end: the whole driven path drawn");
  const bars = await page.$$eval("#sim-belief .belief-value", (v) => v.map((e) => Number(e.textContent)));
  const trace = sim.trace.filter((t) => t.step <= last).pop();
  check(bars.length === 2 && bars.every((b, i) => Math.abs(b - trace.weights[i]) < 1e-3),
        `mission belief bars show the trace at the last step: ${bars}`);
  check(await textOf(page, "#err-simulate") === "", "no simulate error");
  // Scrubbing: the slider puts the robot at that step.
  const mid = Math.floor(last / 2);
  await page.$eval("#sim-slider", (s, v) => { s.value = String(v); s.dispatchEvent(new Event("input")); }, mid);
  check(JSON.stringify(await robotAt()) === JSON.stringify(sim.drivenPath[mid]) && (await viewInfo(page)).drivenCells === mid + 1,
        `scrubbed to step ${mid}: robot and driven path follow`);
  check(await page.$$eval("#sim-speed option", (o) => o.length) >= 3, "playback speed choices");
}

// Layers by the canvas' pixels: the fused path's blue goes and comes back with its toggle; a cell
// blocked in map 1 only is warm in the heat map, grey in map 1 alone, white in map 2 alone; a
// fixed cell is black with the fixed layer and not without; the observed cell shows as known.
async function layers(page, response, seen) {
  await page.evaluate(() => RP.view.fit());
  await page.click("#layer-robot");
  check((await viewInfo(page)).robot === null && (await viewInfo(page)).drivenCells === 0, "robot layer off: no robot drawn");
  const path = response.primary.planningPath, mid = path[Math.floor(path.length / 2)];
  const blue = hex("#0072B2");
  check(near(await pixelAt(page, mid.row, mid.col), blue), `fused path drawn in Okabe-Ito blue at ${JSON.stringify(mid)}`);
  await page.click("#layer-fused");
  const off = await pixelAt(page, mid.row, mid.col);
  check(!near(off, blue) && (await viewInfo(page)).planningCells === 0, `fused layer off: the path is gone (${off})`);
  await page.click("#layer-fused");
  check(near(await pixelAt(page, mid.row, mid.col), blue), "fused layer on again");
  for (const id of ["#layer-fused", "#layer-repairs"]) await page.click(id);
  check((await viewInfo(page)).repairCells.length === 0, "repairs layer off");

  // A cell blocked in map 1, free in map 2, not observed, away from the start and goal marks.
  const cell = await page.evaluate(() => {
    const m = RP.app.state.maps, cols = m[0].rows[0].length, known = RP.view.model.known, marks = RP.app.state.marks;
    const far = (r, c, p) => !p || Math.abs(r - p.row) + Math.abs(c - p.col) > 3;
    for (let r = 0; r < m[0].rows.length; r++)
      for (let c = 0; c < cols; c++) {
        const k = r * cols + c;
        if (m[0].blocked[k] && !m[1].blocked[k] && (!known || !known[k]) && far(r, c, marks.start) && far(r, c, marks.goal))
          return { row: r, col: c };
      }
    return null;
  });
  const heat = await pixelAt(page, cell.row, cell.col);
  check(heat[0] > heat[2] + 60 && !near(heat, [255, 255, 255]), `heat map: ${JSON.stringify(cell)} (blocked in map1 only) is warm ${heat}`);
  await page.select("#layer-base", "hyp:0");
  check(near(await pixelAt(page, cell.row, cell.col), [110, 110, 110]), "map1 alone: that cell is blocked (grey)");
  await page.select("#layer-base", "hyp:1");
  check(near(await pixelAt(page, cell.row, cell.col), [255, 255, 255]), "map2 alone: that cell is free (white)");
  await page.select("#layer-base", "heat");
  const fixed = await page.evaluate(() => {
    const m = RP.app.state.maps, cols = m[0].rows[0].length, marks = RP.app.state.marks;
    for (let k = 0; k < m[0].blocked.length; k++)
      if (RP.view.model.count[k] === m.length) {
        const r = Math.floor(k / cols), c = k % cols;
        if (Math.abs(r - marks.start.row) + Math.abs(c - marks.start.col) > 3) return { row: r, col: c };
      }
    return null;
  });
  check(near(await pixelAt(page, fixed.row, fixed.col), [0, 0, 0], 4), `fixed cell ${JSON.stringify(fixed)} black`);
  await page.click("#layer-fixed");
  check(!near(await pixelAt(page, fixed.row, fixed.col), [0, 0, 0], 4), "fixed layer off: the fixed cell is drawn as P(blocked) = 1");
  await page.click("#layer-fixed");
  check(near(await pixelAt(page, seen.row, seen.col), [0, 77, 64]), `the observed cell ${JSON.stringify(seen)} drawn as known blocked`);
  await page.click("#layer-known");
  check(!near(await pixelAt(page, seen.row, seen.col), [0, 77, 64]), "known layer off: drawn from the hypotheses");
  for (const id of ["#layer-known", "#layer-fused", "#layer-repairs", "#layer-robot"]) await page.click(id);
  check((await viewInfo(page)).planningCells === path.length, "every layer back on");
}

// Zoom and pan: the wheel zooms about the cursor (the cell under it stays), a drag pans by the
// mouse's move and sets no mark, + - arrows and 0 work on the focused map; the readout shows
// the hovered cell with world metres and each map's value.
async function navigation(page, seen) {
  await page.evaluate(() => RP.view.fit());
  const box = await page.$eval("#map-canvas", (c) => { const r = c.getBoundingClientRect(); return { x: r.left, y: r.top, w: r.width, h: r.height }; });
  const fitted = await viewInfo(page);
  const at = await page.evaluate((r, c) => RP.view.cellToClient(r, c), 44, 6);
  const under = () => page.evaluate((x, y) => RP.view.cellAtPoint(x, y), at.x - box.x, at.y - box.y);
  const cell0 = await under();
  await page.mouse.move(at.x, at.y);
  await page.mouse.wheel({ deltaY: -400 });
  await page.waitForFunction((s) => RP.view.info().scale > s * 1.5, { timeout: STEP_MS }, fitted.scale);
  const zoomed = await viewInfo(page);
  check(JSON.stringify(await under()) === JSON.stringify(cell0),
        `wheel zoom ${fitted.scale.toFixed(2)} -> ${zoomed.scale.toFixed(2)} px/cell keeps ${JSON.stringify(cell0)} under the cursor`);
  await page.mouse.wheel({ deltaY: -400 });
  await page.waitForFunction((s) => RP.view.info().scale > s * 1.5, { timeout: STEP_MS }, zoomed.scale);
  const startText = await textOf(page, "#start-cell"), goalText = await textOf(page, "#goal-cell");
  const z = await viewInfo(page);
  await page.mouse.down();
  await page.mouse.move(at.x + 120, at.y - 60, { steps: 6 });
  await page.mouse.up();
  const d = await viewInfo(page);
  check(Math.abs(d.tx - z.tx - 120) < 1.5 && Math.abs(d.ty - z.ty + 60) < 1.5, `drag pans by (120, -60) px: (${(d.tx - z.tx).toFixed(1)}, ${(d.ty - z.ty).toFixed(1)})`);
  check(await textOf(page, "#start-cell") === startText && await textOf(page, "#goal-cell") === goalText, "a drag sets no mark");
  await frames(page);
  await page.screenshot({ path: path.join(out, "zoomed.png") });
  console.log("screenshot: " + path.join(out, "zoomed.png"));
  await page.focus("#map-wrap");
  await page.keyboard.press("-");
  const k1 = await viewInfo(page);
  check(Math.abs(k1.scale - d.scale * 0.8) < 1e-6, "keyboard -: zoom out");
  await page.keyboard.press("+");
  const k2a = await viewInfo(page);
  check(Math.abs(k2a.scale - d.scale) < 1e-6, "keyboard +: zoom in");
  await page.keyboard.press("ArrowLeft");
  const k2 = await viewInfo(page);
  check(Math.abs(k2.tx - k2a.tx - 50) < 1e-6 && k2.ty === k2a.ty, "keyboard ArrowLeft pans 50 px");
  await page.keyboard.press("ArrowUp");
  check((await viewInfo(page)).ty > k2.ty, "keyboard ArrowUp pans");
  await page.click("#zoom-in");
  check((await viewInfo(page)).scale > k2.scale, "zoom-in button");
  await page.keyboard.press("Tab");
  await page.focus("#map-wrap");
  await page.keyboard.press("0");
  // Pinch: two touch points moving apart zoom in about their midpoint.
  const f0 = await viewInfo(page);
  const cdp = await page.createCDPSession();
  const cx = box.x + box.w / 2, cy = box.y + box.h / 2;
  const touch = (type, d) => cdp.send("Input.dispatchTouchEvent", { type, touchPoints: type === "touchEnd" ? [] :
    [{ x: cx - d, y: cy, id: 1 }, { x: cx + d, y: cy, id: 2 }] });
  await touch("touchStart", 40);
  for (const d of [60, 80, 100, 120]) await touch("touchMove", d);
  await touch("touchEnd", 0);
  await cdp.detach();
  const pinched = await viewInfo(page);
  check(pinched.scale > f0.scale * 2, `pinch zooms in: ${f0.scale.toFixed(2)} -> ${pinched.scale.toFixed(2)} px/cell`);
  await page.focus("#map-wrap");
  await page.keyboard.press("0");
  const back = await viewInfo(page);
  check(Math.abs(back.scale - fitted.scale) < 1e-6 && Math.abs(back.tx - fitted.tx) < 1e-6, "keyboard 0: fit to the view again");

  // The hover readout of the observed cell (blocked in map1, free in map2; resolution 1 m, origin 0).
  const p = await page.evaluate((r, c) => RP.view.cellToClient(r, c), seen.row, seen.col);
  await page.mouse.move(p.x, p.y);
  await page.waitForFunction((c) => document.getElementById("hover").dataset.row === String(c.row) &&
                             document.getElementById("hover").dataset.col === String(c.col), { timeout: STEP_MS }, seen);
  const h = await page.evaluate(() => ({
    x: Number(document.getElementById("hover").dataset.x), y: Number(document.getElementById("hover").dataset.y),
    world: document.getElementById("hover-world").textContent, p: document.getElementById("hover-p").textContent,
    known: document.getElementById("hover-known").textContent,
    maps: [...document.querySelectorAll("#hover-hyps tbody tr")].map((r) => [...r.cells].map((c) => c.textContent)),
    w: RP.view.info().weights,
  }));
  check(h.x === seen.col + 0.5 && h.y === 50 - seen.row - 0.5 && h.world === `x ${h.x.toFixed(1)} m, y ${h.y.toFixed(1)} m`,
        `readout world metres: ${h.world}`);
  check(h.maps.length === 2 && h.maps[0][2] === "blocked" && h.maps[1][2] === "free", `readout per map: ${JSON.stringify(h.maps)}`);
  const pBlocked = h.w[0] / (h.w[0] + h.w[1]);
  check(h.p.startsWith(pBlocked.toFixed(3)) && /posterior/.test(h.p) && Number(h.maps[0][1]) === Number(h.w[0].toFixed(3)),
        `readout P(blocked) ${h.p} and posterior weight ${h.maps[0][1]}`);
  check(h.known === "observed blocked", "readout: the cell is known blocked");
}

// Another client: plain fetch from this script (not the page).
async function other(method, p, body) {
  const res = await fetch(new URL(p, url), { method, headers: { "Content-Type": "application/json" },
                                             body: body === undefined ? undefined : JSON.stringify(body) });
  const json = await res.json();
  if (!res.ok) throw new Error(`${method} ${p}: ${res.status} ${JSON.stringify(json)}`);
  return json;
}

// Attach to a session another client made: 12 x 16 cells of 0.25 m at origin (10, -5); mapA
// (weight 0.8) has a wall and a block at (2, 12), mapB (0.2) is open; both have fixed cells.
async function attachFlow(page) {
  const rows = 12, cols = 16;
  const grid = (blocked) => Array.from({ length: rows }, (_, r) =>
    Array.from({ length: cols }, (_, c) => (blocked(r, c) ? "#" : ".")).join(""));
  const fixed = (r, c) => r === 6 && c >= 3 && c <= 5;
  const mapA = grid((r, c) => fixed(r, c) || (c === 8 && r <= 9) || (r === 2 && c === 12));
  const mapB = grid(fixed);
  const created = await other("POST", "/v1/sessions", { rows, cols, resolution: 0.25, origin_x: 10, origin_y: -5, label: "field-robot" });
  const id = created.session.sessionId;
  await other("POST", `/v1/sessions/${id}/hypotheses`, [
    { mode: "UPLOAD_MODE_REPLACE", normalise_weights: true, hypothesis: { name: "mapA", weight: 4, rows: mapA } },
    { hypothesis: { name: "mapB", weight: 1, rows: mapB } }]);
  await page.click("#sessions-refresh");
  await page.waitForFunction((id) => [...document.querySelectorAll("#session-list option")].some((o) => o.value === id),
                             { timeout: STEP_MS }, id);
  const option = await page.$eval(`#session-list option[value='${id}']`, (o) => o.textContent);
  check(/field-robot/.test(option) && /12 x 16 cells/.test(option) && /2 hyp/.test(option) && /0\.250 m\/cell/.test(option),
        `the other client's session is listed: "${option}"`);
  await page.select("#session-list", id);
  await page.click("#attach-btn");
  await page.waitForFunction((id) => document.getElementById("session-info").textContent.startsWith(`session ${id} (attached)`),
                             { timeout: STEP_MS }, id);
  const factsText = await page.evaluate(() => ({
    size: document.getElementById("fact-size").textContent, res: document.getElementById("fact-resolution").textContent,
    origin: document.getElementById("fact-origin").textContent, hyps: document.getElementById("fact-hypotheses").textContent,
    gen: document.getElementById("fact-belief-generation").textContent,
  }));
  check(factsText.size === "12 rows x 16 cols (4.00 m x 3.00 m)" && factsText.res === "0.25 m/cell" &&
        factsText.origin.startsWith("x 10.00 m, y -5.00 m") && factsText.hyps === "2" && /^\d+ \(prior\)$/.test(factsText.gen),
        `attached session's facts: ${JSON.stringify(factsText)}`);
  const v = await viewInfo(page);
  check(v.rows === rows && v.cols === cols, "the map view shows the attached 12 x 16 maps");
  await page.waitForFunction(() => document.getElementById("live-status").dataset.following === "true" &&
                             Number(document.getElementById("live-status").dataset.events) >= 1, { timeout: STEP_MS });
  check(true, "following the attached session's events");
  const bars = await page.$$eval("#belief .belief-value", (e) => e.map((x) => Number(x.textContent)));
  check(bars.length === 2 && Math.abs(bars[0] - 0.8) < 1e-3 && Math.abs(bars[1] - 0.2) < 1e-3, `belief bars 0.8, 0.2: ${bars}`);

  // Readout in world metres: cell (2, 12) centre is x = 10 + 12.5 * 0.25, y = -5 + (12 - 2 - 0.5) * 0.25.
  const p = await page.evaluate(() => RP.view.cellToClient(2, 12));
  await page.mouse.move(p.x, p.y);
  await page.waitForFunction(() => document.getElementById("hover").dataset.row === "2", { timeout: STEP_MS });
  const h = await page.evaluate(() => ({ x: Number(document.getElementById("hover").dataset.x), y: Number(document.getElementById("hover").dataset.y),
    world: document.getElementById("hover-world").textContent, p: document.getElementById("hover-p").textContent,
    maps: [...document.querySelectorAll("#hover-hyps tbody tr")].map((r) => [...r.cells].map((c) => c.textContent)) }));
  check(Math.abs(h.x - 13.125) < 1e-9 && Math.abs(h.y + 2.625) < 1e-9 && /^x 13\.1[23] m, y -2\.6[23] m$/.test(h.world),
        `readout at (2, 12): ${h.world}`);
  check(h.p.startsWith("0.800 (prior") && h.maps[0][2] === "blocked" && h.maps[1][2] === "free" && h.maps[0][1] === "0.800",
        `readout at (2, 12): P ${h.p}, ${JSON.stringify(h.maps)}`);

  // A plan, then a goal on mapA's block: the mark warns at once, the server refuses the prior plan
  // (shown beside goal) and nothing of the earlier plan stays.
  await page.click("input[name=click][value=start]");
  await clickCell(page, 11, 0);
  await clickCell(page, 0, 15);
  const planned = () => page.waitForResponse((r) => r.url().endsWith(":plan") && r.request().method() === "POST", { timeout: STEP_MS });
  let resp = planned();
  await page.click("#plan-btn");
  let plan = await (await resp).json();
  check(plan.primary && plan.primary.hasPath, "attached session: planned from (11, 0) to (0, 15)");
  await page.waitForFunction(() => document.querySelectorAll("#metrics tbody tr").length > 0, { timeout: STEP_MS });
  await page.click("input[name=click][value=goal]");
  await clickCell(page, 2, 12);
  const markWarning = await textOf(page, "#mark-warning");
  check(/goal \(row 2, col 12\) is blocked in 1 of 2 maps \(0: mapA; P\(blocked\) = 0\.80\)/.test(markWarning),
        `the mark warns of the blocked goal: "${markWarning}"`);
  resp = planned();
  await page.click("#plan-btn");
  await resp;
  await page.waitForFunction(() => document.getElementById("err-goal").textContent !== "", { timeout: STEP_MS });
  const goalError = await textOf(page, "#err-goal");
  check(/blocked in/.test(goalError), `the server's refusal shown beside goal: "${goalError}"`);
  const leftover = await page.evaluate(() => ({ rows: document.querySelectorAll("#metrics tr").length,
    caption: document.getElementById("metrics-caption").textContent, summary: document.getElementById("plan-summary").textContent,
    cells: RP.view.info().planningCells }));
  check(leftover.rows === 0 && leftover.caption === "" && leftover.summary === "" && leftover.cells === 0,
        `nothing left over from the earlier plan: ${JSON.stringify(leftover)}`);

  // Plan again, then another client observes: the plan is marked stale.
  await clickCell(page, 0, 15);
  resp = planned();
  await page.click("#plan-btn");
  await resp;
  await page.waitForFunction(() => RP.view.info().planningCells > 0, { timeout: STEP_MS });
  check(await page.$eval("#stale-mark", (e) => e.hidden), "a fresh plan is not stale");
  await other("POST", `/v1/sessions/${id}:observe`, { robot: { row: 11, col: 0 }, free_cells: [{ row: 11, col: 1 }, { row: 10, col: 1 }] });
  await page.waitForFunction(() => !document.getElementById("stale-mark").hidden, { timeout: STEP_MS });
  const stale = await textOf(page, "#stale-mark");
  check(/Plan is stale: an observation moved the belief \(generation \d+ → \d+\)/.test(stale), `stale mark: "${stale}"`);
  await page.waitForFunction(() => { const r = RP.view.info().robot; return r && r.row === 11 && r.col === 0; }, { timeout: STEP_MS });
  check(true, "the other client's robot drawn at (11, 0)");
  await frames(page);
  await page.screenshot({ path: path.join(out, "stale.png") });
  console.log("screenshot: " + path.join(out, "stale.png"));

  // Under the belief the blocked goal is planned, leaving mapA out: the warning says so.
  await clickCell(page, 2, 12);
  resp = planned();
  await page.click("#plan-btn");
  plan = await (await resp).json();
  check(plan.belief && plan.primary.hasPath, "under the belief the goal on mapA's block is planned (on mapB)");
  await page.waitForFunction(() => document.querySelectorAll("#plan-warnings li").length > 0, { timeout: STEP_MS });
  const warnings = await page.$$eval("#plan-warnings li", (l) => l.map((x) => x.textContent));
  check(warnings.some((w) => /hypothesis 0: mapA left out of the plan: the goal cannot be reached/.test(w)),
        `the blocked goal's warning is shown: ${JSON.stringify(warnings)}`);
  check(await page.$eval("#stale-mark", (e) => e.hidden), "the new plan is not stale");
  check(/blocked in 1 of 2 maps/.test(await textOf(page, "#mark-warning")), "the mark's warning stays beside the goal");
  await frames(page);
  await page.screenshot({ path: path.join(out, "warning.png") });
  console.log("screenshot: " + path.join(out, "warning.png"));
}

// Busy state and Cancel: the Plan call is held back (request interception) so the page shows
// its busy state; Cancel aborts it and nothing of the earlier plan is left.
async function busyAndCancel(page) {
  await page.setRequestInterception(true);
  let held = null;
  const onRequest = (r) => {
    if (r.url().endsWith(":plan") && !held) { held = r; return; }
    r.continue().catch(() => {});
  };
  page.on("request", onRequest);
  try {
    await page.click("#plan-btn");
    await page.waitForFunction(() => document.getElementById("plan-btn").disabled &&
                               !document.getElementById("plan-cancel").disabled &&
                               /^planning… \d+\.\d s$/.test(document.getElementById("plan-busy").textContent), { timeout: STEP_MS });
    check(true, "busy: Plan disabled, Cancel enabled, elapsed seconds shown");
    const during = await page.evaluate(() => ({ cells: RP.view.info().planningCells, rows: document.querySelectorAll("#metrics tr").length,
                                                warnings: document.querySelectorAll("#plan-warnings li").length }));
    check(during.cells === 0 && during.rows === 0 && during.warnings === 0, `the earlier plan is gone while the new one runs: ${JSON.stringify(during)}`);
    await page.click("#plan-cancel");
    await page.waitForFunction(() => /^cancelled after \d+\.\d s$/.test(document.getElementById("plan-busy").textContent) &&
                               !document.getElementById("plan-btn").disabled && document.getElementById("plan-cancel").disabled,
                               { timeout: STEP_MS });
    check(await textOf(page, "#err-plan") === "" && (await viewInfo(page)).planningCells === 0, "Cancel: the call aborted, no error, no plan");
  } finally {
    page.off("request", onRequest);
    if (held) await held.abort().catch(() => {});
    await page.setRequestInterception(false);
  }
}

const pageErrors = [];
async function run(browser) {
  const page = await browser.newPage();
  await page.setViewport({ width: 1400, height: 1000 });
  page.on("pageerror", (e) => pageErrors.push(e.message));
  // Nothing may be fetched from anywhere but the server itself.
  const origin = new URL(url).origin;
  const foreign = [];
  page.on("request", (r) => { if (!r.url().startsWith(origin)) foreign.push(r.url()); });
  await page.goto(url, { waitUntil: "load", timeout: STEP_MS });
  await page.waitForSelector("body[data-ready=true]", { timeout: STEP_MS });
  check(!(await page.$eval("#observe-section", (e) => e.hidden)), "observe control shown (the server lists :observe)");

  // Two maps through the file input.
  const input = await page.$("#file-input");
  await input.uploadFile(path.join(src, "scenarios/base/map1.map"), path.join(src, "scenarios/base/map2.map"));
  await page.waitForFunction(() => document.querySelectorAll("#hyp-rows tr").length === 2, { timeout: STEP_MS });
  await page.waitForFunction(() => RP.view.info().rows === 50 && RP.view.info().stats.baseBuilds > 0, { timeout: STEP_MS });
  check((await page.$$("canvas")).length === 1, "one map view (one canvas) for both maps");
  check(await page.$$eval("#layer-base option", (o) => o.map((x) => x.value).join(",")) === "heat,hyp:0,hyp:1,none",
        "map layer: heat map, each hypothesis, none");

  // A bad weight: the server's message appears beside hypothesis 1's weight.
  await setWeight(page, 1, "-1");
  await page.click("#upload-btn");
  await page.waitForFunction(() => document.getElementById("err-hyp-1").textContent !== "", { timeout: STEP_MS });
  const weightError = await textOf(page, "#err-hyp-1");
  check(/INVALID_ARGUMENT/.test(weightError) && /weight must be finite and in \(0, /.test(weightError),
        `bad weight shown beside hypothesis 1: "${weightError}"`);
  check(await textOf(page, "#err-upload") === "", "nothing in the general upload error");

  await setWeight(page, 1, "0.5");
  await page.click("#upload-btn");
  await page.waitForFunction(() => /^session [0-9a-f]{32}/.test(document.getElementById("session-info").textContent),
                             { timeout: STEP_MS });
  check(await page.$$eval(".belief-row", (r) => r.length) === 2, "two belief bars");
  const belief = await page.$$eval(".belief-value", (v) => v.map((e) => Number(e.textContent)));
  check(Math.abs(belief[0] - 2 / 3) < 1e-3 && Math.abs(belief[1] - 1 / 3) < 1e-3,
        `belief from the normalised weights 1 and 0.5: ${belief}`);

  // start == goal: the message appears beside start.
  await clickCell(page, 44, 4);
  check(await textOf(page, "#start-cell") === "(row 44, col 4)", "start set by a click");
  await clickCell(page, 44, 4);
  await page.click("#plan-btn");
  await page.waitForFunction(() => document.getElementById("err-start").textContent !== "", { timeout: STEP_MS });
  const sameError = await textOf(page, "#err-start");
  check(/start and goal are the same cell/.test(sameError), `start == goal shown beside start: "${sameError}"`);

  // A real goal, then plan.
  await page.click("input[name=click][value=goal]");
  await clickCell(page, 5, 48);
  check(await textOf(page, "#goal-cell") === "(row 5, col 48)", "goal set by a click");
  const responded = page.waitForResponse((r) => r.url().endsWith(":plan") && r.request().method() === "POST",
                                         { timeout: STEP_MS });
  await page.click("#plan-btn");
  const response = await (await responded).json();
  check(response.primary.hasPath && response.primary.planningPath.length > 2, "the plan has a path");
  await page.waitForFunction(() => RP.view.info().planningCells > 0, { timeout: STEP_MS });
  const drawnInfo = await viewInfo(page);
  check(drawnInfo.planningCells === response.primary.planningPath.length,
        `drawn planning path has ${drawnInfo.planningCells} cells, the response ${response.primary.planningPath.length}`);
  check(JSON.stringify(drawnInfo.repairCells) === JSON.stringify(response.primary.hypotheses.map((h) => h.obsPath.length)),
        `each map's repair (obs path) drawn: ${drawnInfo.repairCells}`);
  check(!(await page.$eval("#plan-busy", (e) => e.textContent)).includes("…") &&
        !(await page.$eval("#plan-btn", (b) => b.disabled)) && await page.$eval("#plan-cancel", (b) => b.disabled),
        "busy state over: Plan enabled, Cancel disabled");
  const rows = await page.$$eval("#metrics tbody tr", (r) => r.length);
  check(rows === 1 + response.baselines.length, `metrics table: primary and ${response.baselines.length} baselines`);
  check(await textOf(page, "#err-start") === "" && await textOf(page, "#err-plan") === "", "errors cleared");

  // Observe from the start cell a cell blocked in map 1 and free in map 2: at eps 0.1 the bars
  // move from the prior 2/3, 1/3 to 2/3 * 0.9 and 1/3 * 0.1, normalised.
  const seen = firstBlockedFree(path.join(src, "scenarios/base/map1.map"), path.join(src, "scenarios/base/map2.map"));
  await page.click("input[name=click][value=observe]");
  await clickCell(page, seen.row, seen.col);
  check(await textOf(page, "#observe-cell") === `(row ${seen.row}, col ${seen.col})`, "observed cell set by a click");
  const observed = page.waitForResponse((r) => r.url().endsWith(":observe") && r.request().method() === "POST",
                                        { timeout: STEP_MS });
  await page.click("#observe-btn");
  const observation = await (await observed).json();
  check(observation.belief && observation.belief.active, "Observe answered with an active belief");
  const w1 = (2 / 3) * 0.9 / ((2 / 3) * 0.9 + (1 / 3) * 0.1);
  await page.waitForFunction((w) => Math.abs(Number(document.querySelector(".belief-value").textContent) - w) < 1e-3,
                             { timeout: STEP_MS }, w1);
  const posterior = await page.$$eval(".belief-value", (v) => v.map((e) => Number(e.textContent)));
  check(Math.abs(posterior[0] - w1) < 1e-3 && Math.abs(posterior[1] - (1 - w1)) < 1e-3,
        `belief bars show the posterior ${w1.toFixed(3)}, ${(1 - w1).toFixed(3)}: ${posterior}`);
  check(await textOf(page, "#err-observe") === "", "no observe error");
  await liveView(page, response.primary.planningPath,
                 firstBlockedFree(path.join(src, "scenarios/base/map2.map"), path.join(src, "scenarios/base/map1.map")));
  await simulatedMission(page);
  await page.click("input[name=click][value=start]");
  await frames(page);
  await page.screenshot({ path: path.join(out, "console.png"), fullPage: true });
  console.log("screenshot: " + path.join(out, "console.png"));
  await layers(page, response, seen);
  await navigation(page, seen);
  await attachFlow(page);
  await busyAndCancel(page);
  await dropRosAndText(page);
  check(pageErrors.length === 0, "no JavaScript errors: " + pageErrors.join("; "));
  check(foreign.length === 0, "nothing fetched from elsewhere: " + foreign.join(" "));
}

const browser = await puppeteer.launch({
  executablePath: chromium,
  headless: true,
  // --no-sandbox: CI runs as root, where Chromium's sandbox cannot start.
  args: ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--no-first-run"],
  timeout: STEP_MS,
});
let code = 0;
try {
  await run(browser);
  console.log("PASS");
} catch (e) {
  console.error("FAIL: " + (e && e.stack ? e.stack : e));
  if (pageErrors.length) console.error("JavaScript errors on the page: " + pageErrors.join("; "));
  code = 1;
} finally {
  await browser.close().catch(() => {});
  clearTimeout(guard);
}
process.exit(code);
