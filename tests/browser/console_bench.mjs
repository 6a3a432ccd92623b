// Browser benchmark of the console (the speed targets of docs/performance.md), not a timed test: prints figures.
// Measures in headless Chromium against a running rescueplan-server:
//  1. three 512 x 512 MovingAI maps dropped on the page: time until the map view has drawn them,
//     then until they are uploaded into a session;
//  2. one 2048 x 2048 map: time to draw, the longest main-thread task (PerformanceObserver
//     "longtask") while opening and drawing it, and the time of one redraw after a zoom;
//  3. playback of a 1,000-step mission (a synthetic driven path on the 2048 map) at 200 steps/s:
//     wall time and animation frame intervals.
// Run by console_bench.sh. Usage: node console_bench.mjs CONSOLE_URL CHROMIUM OUT_DIR
// (OUT_DIR gets bench_2048.png, the 2048 x 2048 map as drawn).
import puppeteer from "puppeteer-core";

const [url, chromium, out] = process.argv.slice(2);
const T = 60000;
const guard = setTimeout(() => { console.error("benchmark over 240 s"); process.exit(1); }, 240000);

// Drops `n` random size x size MovingAI maps (made in the page, seeded) on the drop zone and
// resolves to the ms from the drop until the view drew them.
async function dropMaps(page, n, size) {
  return page.evaluate(async (n, size) => {
    window.__long = 0;
    window.__t0 = Infinity;
    new PerformanceObserver((l) => {
      for (const e of l.getEntries()) if (e.startTime >= window.__t0) window.__long = Math.max(window.__long, e.duration);
    }).observe({ type: "longtask" });
    let seed = 1;
    const rnd = () => ((seed = (seed * 1103515245 + 12345) & 0x7fffffff) / 0x7fffffff);
    const dt = new DataTransfer();
    for (let i = 0; i < n; i++) {
      const rows = [];
      const grid = Array.from({ length: size }, () => new Uint8Array(size));
      for (let k = 0; k < size * size / 400; k++) {
        const r = Math.floor(rnd() * size), c = Math.floor(rnd() * size), h = 2 + Math.floor(rnd() * 12), w = 2 + Math.floor(rnd() * 12);
        if (rnd() < 0.5 || i === 0) for (let y = r; y < Math.min(size, r + h); y++) for (let x = c; x < Math.min(size, c + w); x++) grid[y][x] = 1;
      }
      for (const g of grid) rows.push(Array.from(g, (b) => (b ? "@" : ".")).join(""));
      dt.items.add(new File([`type octile\nheight ${size}\nwidth ${size}\nmap\n${rows.join("\n")}\n`], `bench${i}.map`));
    }
    document.getElementById("clear-maps").click();
    const before = RP.view.info().stats.draws;
    const t0 = performance.now();
    window.__t0 = t0;
    document.getElementById("drop-zone").dispatchEvent(new DragEvent("drop", { dataTransfer: dt, bubbles: true }));
    await new Promise((resolve) => {
      const poll = () => {
        const i = RP.view.info();
        if (i.rows === size && RP.app.state.maps.length === n && i.stats.draws > before && i.stats.baseBuilds > 0) resolve();
        else requestAnimationFrame(poll);
      };
      poll();
    });
    const ms = performance.now() - t0;
    await new Promise((r) => setTimeout(r, 100));  // let the long-task entries arrive
    return { ms, longest: window.__long, baseMs: RP.view.info().stats.lastBaseMs };
  }, n, size);
}

async function upload(page) {
  return page.evaluate(async () => {
    const t0 = performance.now();
    document.getElementById("upload-btn").click();
    await new Promise((resolve) => {
      const poll = () => (RP.app.state.session ? resolve() : setTimeout(poll, 5));
      poll();
    });
    return performance.now() - t0;
  });
}

const browser = await puppeteer.launch({ executablePath: chromium, headless: true, timeout: T,
  args: ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--no-first-run"] });
try {
  const page = await browser.newPage();
  await page.setViewport({ width: 1400, height: 1000 });
  await page.goto(url, { waitUntil: "load", timeout: T });
  await page.waitForSelector("body[data-ready=true]", { timeout: T });

  const three = await dropMaps(page, 3, 512);
  const up3 = await upload(page);
  console.log(`three 512 x 512 maps: drawn ${three.ms.toFixed(0)} ms after the drop (bitmap ${three.baseMs.toFixed(0)} ms, ` +
              `longest task ${three.longest.toFixed(0)} ms); uploaded ${up3.toFixed(0)} ms later; total ${(three.ms + up3).toFixed(0)} ms`);

  const big = await dropMaps(page, 1, 2048);
  console.log(`one 2048 x 2048 map: drawn ${big.ms.toFixed(0)} ms after the drop (bitmap ${big.baseMs.toFixed(0)} ms, ` +
              `longest main-thread task ${big.longest.toFixed(0)} ms)`);
  await page.screenshot({ path: `${out}/bench_2048.png` });
  const up1 = await upload(page);
  console.log(`2048 x 2048 upload (one map, 4 MB of rows): ${up1.toFixed(0)} ms`);
  const redraw = await page.evaluate(async () => {
    RP.view.zoomCentre(2);
    RP.view.drawNow();
    const a = RP.view.info().stats.lastDrawMs;
    RP.view.panBy(100, 50);
    RP.view.drawNow();
    return [a, RP.view.info().stats.lastDrawMs];
  });
  console.log(`2048 x 2048 redraw after zoom ${redraw[0].toFixed(1)} ms, after pan ${redraw[1].toFixed(1)} ms`);

  // 1,000 steps of playback: a synthetic mission (the player does not care where it came from).
  const play = await page.evaluate(async () => {
    RP.view.fit();
    const path = [];
    for (let i = 0; i < 1000; i++) path.push({ row: 10 + (i % 500) * 2, col: 10 + Math.floor(i / 2) });
    const trace = path.map((_, i) => ({ step: i, weights: [1] }));
    Object.assign(RP.mission.sim, { response: { sessionId: "", drivenPath: path, trace, finalWeights: [1] }, step: 0, traceIndex: -2 });
    document.getElementById("sim-slider").max = "999";
    document.getElementById("sim-playback").hidden = false;
    document.getElementById("sim-show").checked = true;
    document.getElementById("sim-speed").value = "200";
    const gaps = [];
    let last = performance.now();
    let run = true;
    const tick = (t) => { gaps.push(t - last); last = t; if (run) requestAnimationFrame(tick); };
    requestAnimationFrame(tick);
    const t0 = performance.now();
    document.getElementById("sim-play").click();
    await new Promise((resolve) => {
      const poll = () => (document.getElementById("sim-step").dataset.step === "999" ? resolve() : setTimeout(poll, 10));
      poll();
    });
    run = false;
    gaps.sort((a, b) => a - b);
    return { ms: performance.now() - t0, frames: gaps.length, p50: gaps[Math.floor(gaps.length / 2)],
             p95: gaps[Math.floor(gaps.length * 0.95)], max: gaps[gaps.length - 1] };
  });
  console.log(`1,000-step playback at 200 steps/s on the 2048 map: ${(play.ms / 1000).toFixed(2)} s, ${play.frames} frames, ` +
              `frame interval p50 ${play.p50.toFixed(1)} ms, p95 ${play.p95.toFixed(1)} ms, max ${play.max.toFixed(1)} ms`);
} finally {
  await browser.close().catch(() => {});
  clearTimeout(guard);
}
