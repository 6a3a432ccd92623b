// SVG panels of the console, one per hypothesis, with the look of `rescueplan render`
// (client/src/render_svg.cpp): fixed obstacles black, random ones grey, the planning path dashed
// purple, each hypothesis' obs_path in a warm colour and its opt_path in a cool one, start red,
// goal blue. One SVG unit is one cell: cell (row r, col c) is the square [c, c+1] x [r, r+1].
"use strict";

window.RP = window.RP || {};

RP.draw = (function () {
  const OBS = ["#e65100", "#c62828", "#f9a825", "#6d4c41", "#ff8f00", "#bf360c", "#8d6e63", "#f06292"];
  const OPT = ["#2e7d32", "#0277bd", "#00838f", "#558b2f", "#283593", "#00695c", "#1e88e5", "#43a047"];
  const PLANNING = "#6a1b9a", FIXED = "#000000", RANDOM = "#9e9e9e";
  const START = "#e53935", GOAL = "#1e40ff";
  const NS = "http://www.w3.org/2000/svg";

  function el(tag, attrs, parent) {
    const e = document.createElementNS(NS, tag);
    for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, String(v));
    if (parent) parent.appendChild(e);
    return e;
  }

  // Cells blocked in every hypothesis, as one boolean per cell.
  function fixedCells(maps) {
    const rows = maps[0].rows.length, cols = maps[0].rows[0].length;
    const fixed = new Uint8Array(rows * cols);
    for (let r = 0; r < rows; r++)
      for (let c = 0; c < cols; c++)
        fixed[r * cols + c] = maps.every((m) => m.rows[r][c] === "#") ? 1 : 0;
    return fixed;
  }

  function obstacles(svg, map, fixed) {
    const g = el("g", { "shape-rendering": "crispEdges" }, svg);
    const cols = map.rows[0].length;
    map.rows.forEach((row, r) => {
      let c = 0;
      while (c < cols) {
        const kind = row[c] !== "#" ? 0 : fixed[r * cols + c] ? 1 : 2;
        let e = c + 1;
        while (e < cols && (row[e] !== "#" ? 0 : fixed[r * cols + e] ? 1 : 2) === kind) e++;
        if (kind !== 0)
          el("rect", { x: c, y: r, width: e - c, height: 1, fill: kind === 1 ? FIXED : RANDOM }, g);
        c = e;
      }
    });
  }

  function polyline(svg, cells, colour, width, dashed, cls) {
    if (!cells || cells.length === 0) return;
    const attrs = {
      class: cls, fill: "none", stroke: colour, "stroke-width": width,
      "stroke-linejoin": "round", "stroke-linecap": "round", "data-cells": cells.length,
      points: cells.map((p) => `${p.col + 0.5},${p.row + 0.5}`).join(" "),
    };
    if (dashed) attrs["stroke-dasharray"] = `${width * 2.5},${width * 1.5}`;
    el("polyline", attrs, svg);
  }

  function dot(svg, cell, colour, cls) {
    if (!cell) return;
    el("circle", { class: cls, cx: cell.col + 0.5, cy: cell.row + 0.5, r: 0.6, fill: colour,
                   stroke: "#ffffff", "stroke-width": 0.15 }, svg);
  }

  // The cell under a mouse event, or null outside the grid.
  function cellAt(svg, event, rows, cols) {
    const pt = svg.createSVGPoint();
    pt.x = event.clientX;
    pt.y = event.clientY;
    const p = pt.matrixTransform(svg.getScreenCTM().inverse());
    const cell = { row: Math.floor(p.y), col: Math.floor(p.x) };
    return cell.row >= 0 && cell.row < rows && cell.col >= 0 && cell.col < cols ? cell : null;
  }

  const fmt = (x, d) => Number(x).toFixed(d);

  // Draws every hypothesis into `container`. `plan` is a PlanResponse (or null), `marks` holds
  // the chosen start and goal cells, `onCell(cell)` is called on a click inside a grid.
  function render(container, maps, plan, marks, onCell) {
    container.replaceChildren();
    if (maps.length === 0) return;
    const rows = maps[0].rows.length, cols = maps[0].rows[0].length;
    const fixed = fixedCells(maps);
    const pixels = Math.max(2, Math.min(12, Math.floor(480 / Math.max(rows, cols))));
    const primary = plan && plan.primary && plan.primary.hasPath ? plan.primary : null;
    maps.forEach((map, i) => {
      const box = document.createElement("figure");
      box.className = "panel";
      box.id = `panel-${i + 1}`;
      const title = document.createElement("figcaption");
      let text = `${map.name}  (w = ${fmt(map.weight, 3)})`;
      if (primary && primary.hypotheses[i])
        text += `  obs ${fmt(primary.hypotheses[i].obsLength, 2)} m, ` +
                `opt ${fmt(primary.hypotheses[i].optLength, 2)} m`;
      title.textContent = text;
      box.appendChild(title);
      const svg = el("svg", { viewBox: `0 0 ${cols} ${rows}`, width: cols * pixels,
                              height: rows * pixels, class: "grid" });
      el("rect", { x: 0, y: 0, width: cols, height: rows, fill: "#ffffff", stroke: "#444444",
                   "stroke-width": 0.1 }, svg);
      obstacles(svg, map, fixed);
      const line = 0.35; // Cells; render_svg's 0.35 of a cell.
      if (plan) {
        const ref = plan.hypotheses && plan.hypotheses[i];
        if (ref) polyline(svg, ref.optPath, OPT[i % 8], line, false, "opt-path");
        if (primary && primary.hypotheses[i])
          polyline(svg, primary.hypotheses[i].obsPath, OBS[i % 8], line, false, "obs-path");
        if (primary) polyline(svg, primary.planningPath, PLANNING, line * 0.8, true, "planning-path");
      }
      dot(svg, marks.start, START, "start");
      dot(svg, marks.goal, GOAL, "goal");
      svg.addEventListener("click", (ev) => {
        const cell = cellAt(svg, ev, rows, cols);
        if (cell) onCell(cell);
      });
      box.appendChild(svg);
      container.appendChild(box);
    });
  }

  function legend(container, maps, plan) {
    container.replaceChildren();
    const entries = [["fixed obstacle", "box", FIXED], ["random obstacle", "box", RANDOM],
                     ["start", "dot", START], ["goal", "dot", GOAL]];
    if (plan && plan.primary) {
      entries.push([`planning path ${plan.primary.label}`, "dash", PLANNING]);
      maps.forEach((m, i) => {
        entries.push([`obs_path ${m.name}`, "line", OBS[i % 8]]);
        entries.push([`opt_path ${m.name}`, "line", OPT[i % 8]]);
      });
    }
    for (const [label, kind, colour] of entries) {
      const item = document.createElement("span");
      item.className = "legend-item";
      const svg = el("svg", { width: 20, height: 14, viewBox: "0 0 20 14" }, item);
      if (kind === "box") el("rect", { x: 3, y: 0, width: 14, height: 14, fill: colour, stroke: "#444" }, svg);
      else if (kind === "dot") el("circle", { cx: 10, cy: 7, r: 6, fill: colour }, svg);
      else el("line", { x1: 0, y1: 7, x2: 20, y2: 7, stroke: colour, "stroke-width": 3,
                        "stroke-dasharray": kind === "dash" ? "5,3" : "none" }, svg);
      item.appendChild(document.createTextNode(" " + label));
      container.appendChild(item);
    }
  }

  // One mission panel into `container`: the grid `rows` (text rows; '#' blocked, "?" unknown
  // drawn light), the driven path so far, the robot, start and goal. `ids` names the classes of
  // the path and robot so tests can find them. Returns the SVG.
  function mission(container, rows, driven, robot, start, goal, cls) {
    container.replaceChildren();
    if (!rows || rows.length === 0) return null;
    const nr = rows.length, nc = rows[0].length;
    const pixels = Math.max(2, Math.min(10, Math.floor(400 / Math.max(nr, nc))));
    const svg = el("svg", { viewBox: `0 0 ${nc} ${nr}`, width: nc * pixels, height: nr * pixels,
                            class: "mission-grid" }, container);
    el("rect", { x: 0, y: 0, width: nc, height: nr, fill: "#ffffff", stroke: "#444444",
                 "stroke-width": 0.1 }, svg);
    const g = el("g", { "shape-rendering": "crispEdges" }, svg);
    rows.forEach((row, r) => {
      for (let c = 0; c < nc; c++)
        if (row[c] === "#" || row[c] === "?")
          el("rect", { x: c, y: r, width: 1, height: 1, fill: row[c] === "#" ? FIXED : "#eceff1" }, g);
    });
    dot(svg, start, START, "start");
    dot(svg, goal, GOAL, "goal");
    polyline(svg, driven, "#00897b", 0.35, false, cls + "-path");
    if (robot)
      el("rect", { class: cls + "-robot", x: robot.col + 0.1, y: robot.row + 0.1, width: 0.8,
                   height: 0.8, fill: "#ff6f00", "data-row": robot.row, "data-col": robot.col }, svg);
    return svg;
  }

  return { render, legend, mission };
})();
