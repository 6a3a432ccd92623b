// The console's one map view: a <canvas> that draws the session's hypotheses as one bitmap
// (ImageData, one pixel per cell, scaled with drawImage and no smoothing) and the plan, marks and
// robot as vector overlays in screen pixels, so line widths and markers stay readable from an
// 8 x 6 room to a 2048 x 2048 map. Layers are toggled by the toolbar (app.js wires it); pan and
// zoom by wheel, drag, pinch and keyboard (+ - arrows, 0 or f to fit, Enter = click the cell
// under the crosshair). Cell (row r, col c) covers [c, c+1] x [r, r+1] in cell units; world
// metres are x = origin_x + (c + 0.5) * resolution, y = origin_y + (rows - r - 0.5) * resolution
// (origin is the grid's lower-left corner, row 0 is the top row).
// Palette: Okabe-Ito (colour-blind safe), heat map a single-hue yellow -> brown ramp that also
// reads by lightness alone.
"use strict";

window.RP = window.RP || {};

RP.view = (function () {
  const C = {
    fused: "#0072B2", repair: "#D55E00", optimal: "#0072B2", start: "#009E73", goal: "#56B4E9",
    robot: "#CC79A7", driven: "#CC79A7", fixed: [0, 0, 0], blocked: [110, 110, 110],
    knownFree: [0, 158, 115], knownBlocked: [0, 77, 64], free: [255, 255, 255],
  };
  // Heat ramp of P(blocked) in (0, 1): pale yellow -> Okabe-Ito orange -> dark brown.
  const RAMP = [[0, [255, 244, 190]], [0.5, [230, 159, 0]], [1, [110, 45, 0]]];
  function rampColour(p) {
    for (let k = 1; k < RAMP.length; k++) {
      if (p <= RAMP[k][0]) {
        const [p0, a] = RAMP[k - 1], [p1, b] = RAMP[k];
        const t = (p - p0) / (p1 - p0);
        return [0, 1, 2].map((j) => Math.round(a[j] + (b[j] - a[j]) * t));
      }
    }
    return RAMP[RAMP.length - 1][1];
  }
  const LUT = new Uint8Array(256 * 3);
  for (let i = 0; i < 256; i++) LUT.set(rampColour(i / 255), i * 3);

  const model = {
    rows: 0, cols: 0, resolution: 1, originX: 0, originY: 0,
    hyps: [],          // [{name, blocked: Uint8Array(rows * cols)}]
    weights: [],       // Current weight per hypothesis (posterior when a belief is active)
    weightKind: "prior",
    count: null,       // Uint8Array: in how many hypotheses a cell is blocked
    known: null,       // Uint8Array: 0 unknown, 1 known free, 2 known blocked (or null)
  };
  const overlay = { plan: null, start: null, goal: null, robot: null, driven: [], robotLabel: "" };
  const layers = { base: "heat", fixed: true, known: true, fused: true, repairs: true,
                   optimal: false, robot: true };
  const view = { scale: 1, tx: 0, ty: 0, fitted: false };
  let canvas = null, ctx = null, wrap = null, base = null, baseDirty = true, frame = 0;
  let onCell = () => {}, onHover = () => {}, onViewChange = () => {};
  let hover = null, crosshair = false;
  const stats = { draws: 0, baseBuilds: 0, lastBaseMs: 0, lastDrawMs: 0 };

  // --- model ------------------------------------------------------------------------------

  // Text rows ('#' blocked) to one byte per cell.
  function blockedOf(rows) {
    const nr = rows.length, nc = nr ? rows[0].length : 0;
    const out = new Uint8Array(nr * nc);
    for (let r = 0; r < nr; r++) {
      const row = rows[r], o = r * nc;
      for (let c = 0; c < nc; c++) if (row.charCodeAt(c) === 35) out[o + c] = 1;
    }
    return out;
  }

  function knownOf(rows) {
    if (!rows || rows.length === 0) return null;
    const nr = rows.length, nc = rows[0].length;
    const out = new Uint8Array(nr * nc);
    for (let r = 0; r < nr; r++) {
      const row = rows[r], o = r * nc;
      for (let c = 0; c < nc; c++) {
        const ch = row.charCodeAt(c);
        out[o + c] = ch === 46 ? 1 : ch === 35 ? 2 : 0;
      }
    }
    return out;
  }

  // maps: [{name, weight, blocked}] all of one size; geometry {resolution, originX, originY}.
  function setMaps(maps, geometry) {
    const first = maps[0];
    const rows = first ? first.rows.length : 0, cols = first ? first.rows[0].length : 0;
    const sizeChanged = rows !== model.rows || cols !== model.cols;
    Object.assign(model, { rows, cols, resolution: geometry.resolution || 1,
                           originX: geometry.originX || 0, originY: geometry.originY || 0 });
    model.hyps = maps.map((m) => ({ name: m.name, blocked: m.blocked || (m.blocked = blockedOf(m.rows)) }));
    model.weights = maps.map((m) => Number(m.weight) || 0);
    model.weightKind = "prior";
    const n = rows * cols, count = new Uint8Array(n);
    for (const h of model.hyps) {
      const b = h.blocked;
      for (let k = 0; k < n; k++) count[k] += b[k];
    }
    model.count = count;
    if (sizeChanged) { model.known = null; view.fitted = false; hover = null; }
    if (!/^hyp:(\d+)$/.test(layers.base) || Number(layers.base.slice(4)) >= maps.length)
      if (layers.base !== "none") layers.base = "heat";
    baseDirty = true;
    request();
  }

  function setWeights(weights, kind) {
    const w = weights.map(Number);
    if (w.length === model.weights.length && w.every((x, i) => x === model.weights[i]) &&
        kind === model.weightKind) return;
    model.weights = w;
    model.weightKind = kind;
    if (layers.base === "heat") baseDirty = true;
    request();
  }

  function setKnown(knownRows) {
    model.known = knownRows && knownRows.length === model.rows ? knownOf(knownRows) : null;
    baseDirty = true;
    request();
  }

  function setOverlay(o) { Object.assign(overlay, o); request(); }
  function setLayer(name, value) {
    if (layers[name] === value) return;
    layers[name] = value;
    if (["base", "fixed", "known"].includes(name)) baseDirty = true;
    request();
  }

  // P(blocked) of cell k under the current weights (sum of the weights of the hypotheses where
  // it is blocked, over the sum of all weights).
  function probability(k) {
    let p = 0, total = 0;
    model.hyps.forEach((h, i) => { total += model.weights[i]; if (h.blocked[k]) p += model.weights[i]; });
    return total > 0 ? p / total : 0;
  }

  // --- the bitmap -------------------------------------------------------------------------

  function buildBase() {
    const t0 = performance.now();
    const { rows, cols, hyps, count, known } = model;
    const n = rows * cols, nh = hyps.length;
    if (!base) base = document.createElement("canvas");
    base.width = Math.max(1, cols);
    base.height = Math.max(1, rows);
    const bctx = base.getContext("2d");
    const img = bctx.createImageData(base.width, base.height);
    const px = img.data;
    const single = /^hyp:(\d+)$/.exec(layers.base);
    const hb = single ? hyps[Number(single[1])].blocked : null;
    let total = 0;
    for (const w of model.weights) total += w;
    // Heat: P(blocked) quantised to 0..255 through the LUT; sum weights per cell by hypothesis.
    let heat = null;
    if (layers.base === "heat" && nh > 0) {
      heat = new Float32Array(n);
      hyps.forEach((h, i) => {
        const w = total > 0 ? model.weights[i] / total : 0;
        if (w === 0) return;
        const b = h.blocked;
        for (let k = 0; k < n; k++) if (b[k]) heat[k] += w;
      });
    }
    for (let k = 0, o = 0; k < n; k++, o += 4) {
      let r = 255, g = 255, b = 255;
      const fixed = nh > 0 && count[k] === nh;
      if (fixed && layers.fixed) { r = g = b = 0; }
      else if (heat) {
        const p = heat[k];
        if (p > 1e-9) {
          const j = Math.min(255, Math.max(1, Math.round(p * 255))) * 3;
          r = LUT[j]; g = LUT[j + 1]; b = LUT[j + 2];
        }
      } else if (hb && hb[k]) {
        [r, g, b] = C.blocked;
      }
      if (known && layers.known && known[k]) {
        if (known[k] === 2) [r, g, b] = C.knownBlocked;
        else { r = Math.round(r * 0.55 + C.knownFree[0] * 0.45); g = Math.round(g * 0.55 + C.knownFree[1] * 0.45);
               b = Math.round(b * 0.55 + C.knownFree[2] * 0.45); }
      }
      px[o] = r; px[o + 1] = g; px[o + 2] = b; px[o + 3] = 255;
    }
    bctx.putImageData(img, 0, 0);
    baseDirty = false;
    stats.baseBuilds += 1;
    stats.lastBaseMs = performance.now() - t0;
  }

  // --- transform --------------------------------------------------------------------------

  function size() {
    const r = wrap.getBoundingClientRect();
    return { w: Math.max(1, r.width), h: Math.max(1, r.height) };
  }
  function fitScale() {
    const { w, h } = size();
    return Math.min(w / Math.max(1, model.cols), h / Math.max(1, model.rows)) * 0.96;
  }
  function clampScale(s) {
    const fit = fitScale();
    return Math.min(Math.max(s, Math.min(fit, 1) / 4, fit / 4), Math.max(64, fit * 2));
  }
  function fit() {
    if (!wrap || model.rows === 0) return;
    const { w, h } = size();
    view.scale = fitScale();
    view.tx = (w - model.cols * view.scale) / 2;
    view.ty = (h - model.rows * view.scale) / 2;
    view.fitted = true;
    request();
    onViewChange();
  }
  // Zoom by `factor` keeping the screen point (x, y) (CSS px in the canvas) fixed.
  function zoomAt(factor, x, y) {
    if (model.rows === 0) return;
    const s = clampScale(view.scale * factor);
    const k = s / view.scale;
    view.tx = x - (x - view.tx) * k;
    view.ty = y - (y - view.ty) * k;
    view.scale = s;
    request();
    onViewChange();
  }
  function zoomCentre(factor) { const { w, h } = size(); zoomAt(factor, w / 2, h / 2); }
  function panBy(dx, dy) { view.tx += dx; view.ty += dy; request(); onViewChange(); }

  function cellAtPoint(x, y) {
    const col = Math.floor((x - view.tx) / view.scale), row = Math.floor((y - view.ty) / view.scale);
    return row >= 0 && row < model.rows && col >= 0 && col < model.cols ? { row, col } : null;
  }
  // Screen (client) coordinates of a cell's centre, for tests and tooltips.
  function cellToClient(row, col) {
    const r = canvas.getBoundingClientRect();
    return { x: r.left + view.tx + (col + 0.5) * view.scale, y: r.top + view.ty + (row + 0.5) * view.scale };
  }

  // --- drawing ----------------------------------------------------------------------------

  function request() {
    if (!frame && canvas) frame = requestAnimationFrame(draw);
  }

  const clamp = (x, lo, hi) => Math.max(lo, Math.min(hi, x));

  function polyline(cells, colour, width, dash, casing) {
    if (!cells || cells.length < 2) return;
    const s = view.scale;
    ctx.beginPath();
    cells.forEach((p, i) => {
      const x = view.tx + (p.col + 0.5) * s, y = view.ty + (p.row + 0.5) * s;
      if (i === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
    });
    ctx.lineJoin = "round";
    ctx.lineCap = "round";
    if (casing) {
      ctx.setLineDash([]);
      ctx.strokeStyle = "rgba(255,255,255,0.9)";
      ctx.lineWidth = width + 3;
      ctx.stroke();
    }
    ctx.setLineDash(dash || []);
    ctx.strokeStyle = colour;
    ctx.lineWidth = width;
    ctx.stroke();
    ctx.setLineDash([]);
  }

  function marker(cell, colour, shape, radius) {
    if (!cell) return;
    const x = view.tx + (cell.col + 0.5) * view.scale, y = view.ty + (cell.row + 0.5) * view.scale;
    ctx.beginPath();
    if (shape === "circle") ctx.arc(x, y, radius, 0, 2 * Math.PI);
    else if (shape === "diamond") {
      ctx.moveTo(x, y - radius * 1.25); ctx.lineTo(x + radius * 1.25, y);
      ctx.lineTo(x, y + radius * 1.25); ctx.lineTo(x - radius * 1.25, y); ctx.closePath();
    } else ctx.rect(x - radius, y - radius, 2 * radius, 2 * radius);
    ctx.fillStyle = colour;
    ctx.fill();
    ctx.lineWidth = Math.max(1.5, radius / 4);
    ctx.strokeStyle = "#000";
    ctx.stroke();
  }

  function draw() {
    frame = 0;
    if (!canvas) return;
    const t0 = performance.now();
    const dpr = window.devicePixelRatio || 1;
    const { w, h } = size();
    if (canvas.width !== Math.round(w * dpr) || canvas.height !== Math.round(h * dpr)) {
      canvas.width = Math.round(w * dpr);
      canvas.height = Math.round(h * dpr);
    }
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.fillStyle = "#d9dde1";
    ctx.fillRect(0, 0, w, h);
    if (model.rows === 0) {
      ctx.fillStyle = "#37474f";
      ctx.font = "15px sans-serif";
      ctx.fillText("Open maps or attach to a session to see them here.", 20, 30);
      stats.draws += 1;
      return;
    }
    if (!view.fitted) { view.fitted = true; const s = fitScale(); view.scale = s;
                        view.tx = (w - model.cols * s) / 2; view.ty = (h - model.rows * s) / 2; onViewChange(); }
    if (baseDirty) buildBase();
    const s = view.scale, mw = model.cols * s, mh = model.rows * s;
    // Cells as crisp squares when zoomed in; averaged when a pixel covers several cells (a
    // 2048-cell map in a 700 px view), so density reads instead of aliasing.
    ctx.imageSmoothingEnabled = s < 1;
    if (layers.base !== "none" || layers.fixed || layers.known) ctx.drawImage(base, view.tx, view.ty, mw, mh);
    else { ctx.fillStyle = "#fff"; ctx.fillRect(view.tx, view.ty, mw, mh); }
    // Cell grid lines once a cell is big enough to aim at.
    if (s >= 12) {
      const c0 = Math.max(0, Math.floor(-view.tx / s)), c1 = Math.min(model.cols, Math.ceil((w - view.tx) / s));
      const r0 = Math.max(0, Math.floor(-view.ty / s)), r1 = Math.min(model.rows, Math.ceil((h - view.ty) / s));
      ctx.beginPath();
      for (let c = c0; c <= c1; c++) { const x = Math.round(view.tx + c * s) + 0.5; ctx.moveTo(x, view.ty + r0 * s); ctx.lineTo(x, view.ty + r1 * s); }
      for (let r = r0; r <= r1; r++) { const y = Math.round(view.ty + r * s) + 0.5; ctx.moveTo(view.tx + c0 * s, y); ctx.lineTo(view.tx + c1 * s, y); }
      ctx.strokeStyle = "rgba(0,0,0,0.12)";
      ctx.lineWidth = 1;
      ctx.stroke();
    }
    ctx.strokeStyle = "#37474f";
    ctx.lineWidth = 1;
    ctx.strokeRect(view.tx - 0.5, view.ty - 0.5, mw + 1, mh + 1);

    // Widths follow the zoom (a third of a cell) within bounds that stay readable.
    const main = clamp(s * 0.35, 2.5, 9), thin = clamp(s * 0.2, 1.5, 5), rad = clamp(s * 0.45, 5, 16);
    const plan = overlay.plan, primary = plan && plan.primary && plan.primary.hasPath ? plan.primary : null;
    const single = /^hyp:(\d+)$/.exec(layers.base), only = single ? Number(single[1]) : -1;
    if (plan && layers.optimal)
      (plan.hypotheses || []).forEach((ref, i) => {
        if (only < 0 || only === i) polyline(ref.optPath, C.optimal, thin, [thin * 0.5, thin * 1.8]);
      });
    if (primary && layers.repairs)
      (primary.hypotheses || []).forEach((o, i) => {
        if (only < 0 || only === i) polyline(o.obsPath, C.repair, thin, [thin * 3, thin * 2]);
      });
    if (primary && layers.fused) polyline(primary.planningPath, C.fused, main, null, true);
    if (layers.robot) polyline(overlay.driven, C.driven, main, null, true);
    marker(overlay.start, C.start, "circle", rad);
    marker(overlay.goal, C.goal, "diamond", rad);
    // The robot last: it is what the operator follows, and it often stands on the start.
    if (layers.robot && overlay.robot) marker(overlay.robot, C.robot, "square", rad * 0.8);
    if (hover && s >= 3) {
      ctx.lineWidth = 2;
      ctx.strokeStyle = "#000";
      ctx.strokeRect(view.tx + hover.col * s, view.ty + hover.row * s, s, s);
      ctx.strokeStyle = "#fff";
      ctx.lineWidth = 1;
      ctx.strokeRect(view.tx + hover.col * s + 2, view.ty + hover.row * s + 2, Math.max(0, s - 4), Math.max(0, s - 4));
    }
    if (crosshair) {
      ctx.strokeStyle = "#000";
      ctx.lineWidth = 1.5;
      ctx.beginPath();
      ctx.moveTo(w / 2 - 12, h / 2); ctx.lineTo(w / 2 + 12, h / 2);
      ctx.moveTo(w / 2, h / 2 - 12); ctx.lineTo(w / 2, h / 2 + 12);
      ctx.stroke();
    }
    // Scale bar: a round number of metres about 100 px long.
    const metresPerPx = model.resolution / s;
    const target = 100 * metresPerPx, pow = Math.pow(10, Math.floor(Math.log10(target)));
    const len = [1, 2, 5, 10].map((m) => m * pow).find((m) => m >= target * 0.7) || pow;
    const barPx = len / metresPerPx;
    ctx.fillStyle = "rgba(255,255,255,0.85)";
    ctx.fillRect(8, h - 30, barPx + 70, 22);
    ctx.fillStyle = "#000";
    ctx.fillRect(14, h - 16, barPx, 3);
    ctx.font = "12px sans-serif";
    ctx.fillText(`${+len.toPrecision(3)} m`, 20 + barPx, h - 13);
    stats.draws += 1;
    stats.lastDrawMs = performance.now() - t0;
    canvas.dataset.draws = String(stats.draws);
  }

  // --- input ------------------------------------------------------------------------------

  function local(ev) {
    const r = canvas.getBoundingClientRect();
    return { x: ev.clientX - r.left, y: ev.clientY - r.top };
  }

  function setHover(cell) {
    const same = (a, b) => (a && b ? a.row === b.row && a.col === b.col : a === b);
    if (same(cell, hover)) return;
    hover = cell;
    onHover(cell);
    request();
  }

  function init(el, handlers) {
    wrap = el;
    canvas = el.querySelector("canvas");
    ctx = canvas.getContext("2d");
    onCell = handlers.onCell || onCell;
    onHover = handlers.onHover || onHover;
    onViewChange = handlers.onViewChange || onViewChange;
    const pointers = new Map();
    let drag = null, pinch = null;
    canvas.addEventListener("wheel", (ev) => {
      ev.preventDefault();
      const p = local(ev);
      const dy = ev.deltaMode === 1 ? ev.deltaY * 33 : ev.deltaY;
      zoomAt(Math.exp(-dy * 0.0015), p.x, p.y);
    }, { passive: false });
    canvas.addEventListener("pointerdown", (ev) => {
      canvas.setPointerCapture(ev.pointerId);
      pointers.set(ev.pointerId, local(ev));
      crosshair = false;
      if (pointers.size === 1) drag = { start: local(ev), last: local(ev), moved: false };
      if (pointers.size === 2) {
        const [a, b] = [...pointers.values()];
        pinch = { dist: Math.hypot(a.x - b.x, a.y - b.y), mid: { x: (a.x + b.x) / 2, y: (a.y + b.y) / 2 } };
        drag = null;
      }
    });
    canvas.addEventListener("pointermove", (ev) => {
      const p = local(ev);
      if (pointers.has(ev.pointerId)) pointers.set(ev.pointerId, p);
      if (pinch && pointers.size === 2) {
        const [a, b] = [...pointers.values()];
        const dist = Math.hypot(a.x - b.x, a.y - b.y), mid = { x: (a.x + b.x) / 2, y: (a.y + b.y) / 2 };
        panBy(mid.x - pinch.mid.x, mid.y - pinch.mid.y);
        if (pinch.dist > 0) zoomAt(dist / pinch.dist, mid.x, mid.y);
        pinch = { dist, mid };
        return;
      }
      if (drag) {
        if (Math.hypot(p.x - drag.start.x, p.y - drag.start.y) > 4) drag.moved = true;
        if (drag.moved) { panBy(p.x - drag.last.x, p.y - drag.last.y); canvas.classList.add("panning"); }
        drag.last = p;
      }
      setHover(cellAtPoint(p.x, p.y));
    });
    const up = (ev) => {
      const wasClick = drag && !drag.moved && pointers.size === 1;
      pointers.delete(ev.pointerId);
      if (pointers.size < 2) pinch = null;
      canvas.classList.remove("panning");
      if (wasClick && ev.type === "pointerup") {
        const p = local(ev), cell = cellAtPoint(p.x, p.y);
        if (cell) onCell(cell);
      }
      drag = null;
    };
    canvas.addEventListener("pointerup", up);
    canvas.addEventListener("pointercancel", up);
    canvas.addEventListener("pointerleave", () => { if (!drag) setHover(null); });
    wrap.addEventListener("keydown", (ev) => {
      if (ev.target !== wrap) return;
      const step = ev.shiftKey ? 200 : 50;
      const keys = {
        "+": () => zoomCentre(1.25), "=": () => zoomCentre(1.25), "-": () => zoomCentre(0.8),
        "_": () => zoomCentre(0.8), "0": fit, "f": fit,
        ArrowLeft: () => panBy(step, 0), ArrowRight: () => panBy(-step, 0),
        ArrowUp: () => panBy(0, step), ArrowDown: () => panBy(0, -step),
        Enter: () => { const { w, h } = size(); const c = cellAtPoint(w / 2, h / 2); if (c) onCell(c); },
      };
      const f = keys[ev.key];
      if (!f) return;
      ev.preventDefault();
      crosshair = true;
      f();
      const { w, h } = size();
      setHover(cellAtPoint(w / 2, h / 2));
      request();
    });
    wrap.addEventListener("focus", () => { crosshair = true; request(); });
    wrap.addEventListener("blur", () => { crosshair = false; request(); });
    new ResizeObserver(() => request()).observe(wrap);
    request();
  }

  // What is drawn, for the console's readout and for tests.
  function info() {
    const plan = overlay.plan, primary = plan && plan.primary && plan.primary.hasPath ? plan.primary : null;
    return {
      rows: model.rows, cols: model.cols, scale: view.scale, tx: view.tx, ty: view.ty,
      layers: { ...layers }, weights: model.weights.slice(), weightKind: model.weightKind,
      planningCells: primary && layers.fused ? primary.planningPath.length : 0,
      repairCells: primary && layers.repairs ? (primary.hypotheses || []).map((o) => o.obsPath.length) : [],
      robot: layers.robot ? overlay.robot : null, drivenCells: layers.robot ? overlay.driven.length : 0,
      stats: { ...stats },
    };
  }

  return {
    init, setMaps, setWeights, setKnown, setOverlay, setLayer, fit, zoomCentre, panBy,
    cellToClient, cellAtPoint, probability, info, blockedOf, model, layers, colours: C,
    redraw: request, drawNow: () => { if (frame) cancelAnimationFrame(frame); frame = 0; draw(); },
  };
})();
