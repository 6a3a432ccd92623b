// Drives the console (server/src/http/console) in headless Chromium through puppeteer-core, against a
// running rescueplan-server: opens two MovingAI maps through the page's file input, shows a bad
// weight's message beside that weight, uploads, clicks start and goal, shows the start == goal
// message beside start, plans, and checks that the drawn planning path has as many cells as the
// server's response, observes a cell the two maps disagree on and checks the belief bars show the
// posterior, follows the live view of the events stream, runs a simulated mission and steps its
// playback, saves a screenshot, then drops a ROS .yaml + .pgm pair and a text-rows file on
// the page and checks the rows the session got. Started by console_test.sh (it owns the server).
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

// Clicks the centre of cell (row, col) in hypothesis panel `panel` (1-based).
async function clickCell(page, panel, row, col) {
  const box = await page.$eval(`#panel-${panel} svg.grid`, (svg) => {
    const r = svg.getBoundingClientRect();
    const [, , cols, rows] = svg.getAttribute("viewBox").split(" ").map(Number);
    return { left: r.left, top: r.top, w: r.width / cols, h: r.height / rows };
  });
  await page.mouse.click(box.left + (col + 0.5) * box.w, box.top + (row + 0.5) * box.h);
}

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
  await page.waitForSelector("#live-view .live-robot[data-row='44'][data-col='4']", { timeout: STEP_MS });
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
  await page.waitForSelector(`#live-view .live-robot[data-row='${next.row}'][data-col='${next.col}']`,
                             { timeout: STEP_MS });
  const driven = await page.$eval("#live-view .live-path", (p) => Number(p.dataset.cells));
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
  const robotAt = () => page.$eval("#sim-view .sim-robot", (r) => ({ row: Number(r.dataset.row), col: Number(r.dataset.col) }));
  check(JSON.stringify(await robotAt()) === JSON.stringify(sim.drivenPath[0]), "robot drawn at the start");
  await page.click("#sim-forward");
  await page.click("#sim-forward");
  await page.waitForSelector("#sim-step[data-step='2']", { timeout: STEP_MS });
  check(JSON.stringify(await robotAt()) === JSON.stringify(sim.drivenPath[2]), "two steps: robot at the third cell");
  check(await page.$eval("#sim-view .sim-path", (p) => Number(p.dataset.cells)) === 3, "two steps: 3 cells driven");
  await page.click("#sim-play");
  await page.waitForSelector(`#sim-step[data-step='${last}']`, { timeout: STEP_MS });
  check(JSON.stringify(await robotAt()) === JSON.stringify(sim.drivenPath[last]), "played to the end: robot at the goal");
  check(await page.$eval("#sim-view .sim-path", (p) => Number(p.dataset.cells)) === sim.drivenPath.length,
        "played to the end: the whole driven path drawn");
  const bars = await page.$$eval("#sim-belief .belief-value", (v) => v.map((e) => Number(e.textContent)));
  const trace = sim.trace.filter((t) => t.step <= last).pop();
  check(bars.length === 2 && bars.every((b, i) => Math.abs(b - trace.weights[i]) < 1e-3),
        `mission belief bars show the trace at the last step: ${bars}`);
  check(await textOf(page, "#err-simulate") === "", "no simulate error");
}

async function run(browser) {
  const page = await browser.newPage();
  await page.setViewport({ width: 1400, height: 1000 });
  const pageErrors = [];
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
  check((await page.$$("#panels .panel")).length === 2, "two panels drawn");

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
  await clickCell(page, 1, 44, 4);
  check(await textOf(page, "#start-cell") === "(row 44, col 4)", "start set by a click");
  await clickCell(page, 2, 44, 4);
  await page.click("#plan-btn");
  await page.waitForFunction(() => document.getElementById("err-start").textContent !== "", { timeout: STEP_MS });
  const sameError = await textOf(page, "#err-start");
  check(/start and goal are the same cell/.test(sameError), `start == goal shown beside start: "${sameError}"`);

  // A real goal, then plan.
  await page.click("input[name=click][value=goal]");
  await clickCell(page, 2, 5, 48);
  check(await textOf(page, "#goal-cell") === "(row 5, col 48)", "goal set by a click");
  const responded = page.waitForResponse((r) => r.url().endsWith(":plan") && r.request().method() === "POST",
                                         { timeout: STEP_MS });
  await page.click("#plan-btn");
  const response = await (await responded).json();
  check(response.primary.hasPath && response.primary.planningPath.length > 2, "the plan has a path");
  await page.waitForSelector("#panel-1 .planning-path", { timeout: STEP_MS });
  for (const panel of [1, 2]) {
    const drawn = await page.$eval(`#panel-${panel} .planning-path`,
                                   (p) => p.getAttribute("points").trim().split(/\s+/).length);
    check(drawn === response.primary.planningPath.length,
          `panel ${panel}: drawn planning path has ${drawn} cells, the response ${response.primary.planningPath.length}`);
    const obs = await page.$eval(`#panel-${panel} .obs-path`, (p) => p.getAttribute("points").trim().split(/\s+/).length);
    check(obs === response.primary.hypotheses[panel - 1].obsPath.length, `panel ${panel}: obs path drawn`);
    check((await page.$$(`#panel-${panel} .opt-path`)).length === 1, `panel ${panel}: opt path drawn`);
  }
  const rows = await page.$$eval("#metrics tbody tr", (r) => r.length);
  check(rows === 1 + response.baselines.length, `metrics table: primary and ${response.baselines.length} baselines`);
  check(await textOf(page, "#err-start") === "" && await textOf(page, "#err-plan") === "", "errors cleared");

  // Observe from the start cell a cell blocked in map 1 and free in map 2: at eps 0.1 the bars
  // move from the prior 2/3, 1/3 to 2/3 * 0.9 and 1/3 * 0.1, normalised.
  const seen = firstBlockedFree(path.join(src, "scenarios/base/map1.map"), path.join(src, "scenarios/base/map2.map"));
  await page.click("input[name=click][value=observe]");
  await clickCell(page, 1, seen.row, seen.col);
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
  await page.screenshot({ path: path.join(out, "console.png"), fullPage: true });
  console.log("screenshot: " + path.join(out, "console.png"));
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
  code = 1;
} finally {
  await browser.close().catch(() => {});
  clearTimeout(guard);
}
process.exit(code);
