// Map file readers of the console, in the browser: MovingAI ".map", ROS map_server ".yaml" with
// its ".pgm", and plain text rows ".txt". The rules are those of the rescueplan client
// (core/src/movingai.cpp, client/src/io/map_formats.cpp); every map becomes text rows of '.' (free)
// and '#' (blocked), the form UploadHypotheses takes.
"use strict";

window.RP = window.RP || {};

RP.maps = (function () {
  const FREE = ".GS";
  const BLOCKED = "#@OTW";

  function lines(text) {
    return text.split("\n").map((l) => (l.endsWith("\r") ? l.slice(0, -1) : l));
  }

  // One map row to '.'/'#' text; whole-row regular expressions, so a 2048-wide row costs three
  // native passes rather than 2048 string appends.
  const VALID = /^[.GS#@OTW]*$/;
  function cellRow(row, where) {
    if (!VALID.test(row)) {
      for (let c = 0; c < row.length; c++) {
        const ch = row[c];
        if (!FREE.includes(ch) && !BLOCKED.includes(ch))
          throw new Error(`${where}: unknown character '${ch}' at column ${c} ` +
                          "(free: . G S, blocked: # @ O T W)");
      }
    }
    return row.replace(/[GS]/g, ".").replace(/[@OTW]/g, "#");
  }

  // MovingAI: "type octile", "height H", "width W", "map", then H rows of W characters.
  function parseMovingAi(text, name) {
    const ls = lines(text);
    const words = (l) => l.trim().split(/\s+/).filter((w) => w.length > 0);
    if (ls.length === 0 || words(ls[0]).join(" ") !== "type octile")
      throw new Error(`${name}:1: expected 'type octile'`);
    let height = -1, width = -1, i = 1;
    for (; ; i++) {
      if (i >= ls.length) throw new Error(`${name}:${i + 1}: file ends before the 'map' line`);
      const t = words(ls[i]);
      if (t.length === 1 && t[0] === "map") break;
      if (t.length === 2 && (t[0] === "height" || t[0] === "width") && /^[0-9]+$/.test(t[1]) &&
          Number(t[1]) >= 1) {
        if (t[0] === "height") height = Number(t[1]); else width = Number(t[1]);
        continue;
      }
      throw new Error(`${name}:${i + 1}: expected 'height H', 'width W' or 'map'`);
    }
    if (height < 0 || width < 0) throw new Error(`${name}: 'map' before 'height' and 'width'`);
    const rows = [];
    for (let r = 0; r < height; r++) {
      const li = i + 1 + r;
      if (li >= ls.length) throw new Error(`${name}: file ends after ${r} of ${height} map rows`);
      if (ls[li].length !== width)
        throw new Error(`${name}:${li + 1}: map row ${r} has ${ls[li].length} characters, ` +
                        `expected ${width}`);
      rows.push(cellRow(ls[li], `${name}:${li + 1}`));
    }
    for (let li = i + 1 + height; li < ls.length; li++)
      if (ls[li].trim() !== "") throw new Error(`${name}:${li + 1}: more than ${height} map rows`);
    return { rows };
  }

  // Text rows: one line per row; blank lines and lines starting with ';' are skipped.
  function parseTextRows(text, name) {
    const rows = [];
    lines(text).forEach((l, k) => {
      const t = l.replace(/[ \t]+$/, "");
      if (t === "" || t[0] === ";") return;
      rows.push(cellRow(t, `${name}:${k + 1}`));
    });
    if (rows.length === 0) throw new Error(`${name}: no map rows (empty file?)`);
    rows.forEach((r, k) => {
      if (r.length !== rows[0].length)
        throw new Error(`${name}: row ${k} has ${r.length} cells, row 0 has ${rows[0].length}`);
    });
    return { rows };
  }

  // ROS map_server YAML: flat "key: value" lines (image, resolution, origin, negate,
  // occupied_thresh, free_thresh, mode); '#' starts a comment.
  function parseRosYaml(text, name) {
    const meta = { negate: false, occupied_thresh: 0.65, free_thresh: 0.196, mode: "trinary" };
    const unquote = (v) => (/^(['"]).*\1$/.test(v) ? v.slice(1, -1) : v);
    const number = (v, key, ln) => {
      const x = Number(unquote(v));
      if (unquote(v) === "" || !Number.isFinite(x))
        throw new Error(`${name}:${ln}: bad number for '${key}': '${v}'`);
      return x;
    };
    lines(text).forEach((raw, k) => {
      const ln = k + 1;
      const line = raw.replace(/(^|\s)#.*$/, "").trim();
      if (line === "" || line === "---" || line === "...") return;
      const colon = line.indexOf(":");
      if (colon <= 0) throw new Error(`${name}:${ln}: expected 'key: value'`);
      const key = unquote(line.slice(0, colon).trim()), value = line.slice(colon + 1).trim();
      if (key === "image") meta.image = unquote(value);
      else if (key === "resolution") meta.resolution = number(value, key, ln);
      else if (key === "origin") {
        const m = /^\[(.*)\]$/.exec(value);
        const xs = m ? m[1].split(",").map((s) => number(s.trim(), key, ln)) : [];
        if (xs.length !== 3) throw new Error(`${name}:${ln}: origin must be [x, y, yaw]`);
        if (Math.abs(xs[2]) > 1e-12) throw new Error(`${name}:${ln}: origin yaw must be 0`);
        meta.origin_x = xs[0];
        meta.origin_y = xs[1];
      } else if (key === "negate") {
        const v = unquote(value);
        if (["0", "false", "False"].includes(v)) meta.negate = false;
        else if (["1", "true", "True"].includes(v)) meta.negate = true;
        else throw new Error(`${name}:${ln}: negate must be 0 or 1`);
      } else if (key === "occupied_thresh" || key === "free_thresh") {
        meta[key] = number(value, key, ln);
        if (meta[key] < 0 || meta[key] > 1) throw new Error(`${name}:${ln}: ${key} must be in [0, 1]`);
      } else if (key === "mode") {
        meta.mode = unquote(value);
        if (!["trinary", "scale", "raw"].includes(meta.mode))
          throw new Error(`${name}:${ln}: mode must be trinary, scale or raw`);
      }
    });
    if (!meta.image) throw new Error(`${name}: missing 'image'`);
    if (!(meta.resolution > 0)) throw new Error(`${name}: missing or bad 'resolution'`);
    if (meta.origin_x === undefined) throw new Error(`${name}: missing 'origin'`);
    if (meta.free_thresh > meta.occupied_thresh)
      throw new Error(`${name}: free_thresh is above occupied_thresh`);
    return meta;
  }

  // PGM, P5 (binary) or P2 (plain).
  function parsePgm(bytes, name) {
    let pos = 0;
    const isSpace = (b) => b === 32 || b === 9 || b === 10 || b === 13 || b === 11 || b === 12;
    const token = () => {
      for (;;) {
        while (pos < bytes.length && isSpace(bytes[pos])) pos++;
        if (pos < bytes.length && bytes[pos] === 35) { // '#'
          while (pos < bytes.length && bytes[pos] !== 10) pos++;
          continue;
        }
        break;
      }
      let t = "";
      while (pos < bytes.length && !isSpace(bytes[pos]) && bytes[pos] !== 35)
        t += String.fromCharCode(bytes[pos++]);
      return t;
    };
    const magic = token();
    if (magic !== "P5" && magic !== "P2") throw new Error(`${name}: not a P5 or P2 PGM image`);
    const int = (what, lo, hi) => {
      const t = token();
      if (!/^[0-9]+$/.test(t) || Number(t) < lo || Number(t) > hi)
        throw new Error(`${name}: bad PGM ${what} '${t}'`);
      return Number(t);
    };
    const width = int("width", 1, 32768), height = int("height", 1, 32768);
    const maxval = int("maxval", 1, 65535);
    const n = width * height, pixels = new Array(n);
    if (magic === "P5") {
      pos++; // The single whitespace byte after maxval.
      const bps = maxval < 256 ? 1 : 2;
      if (bytes.length - pos !== n * bps)
        throw new Error(`${name}: ${width} x ${height} image needs ${n * bps} bytes of pixel ` +
                        `data, found ${bytes.length - pos}`);
      for (let i = 0; i < n; i++)
        pixels[i] = bps === 1 ? bytes[pos + i] : (bytes[pos + 2 * i] << 8) | bytes[pos + 2 * i + 1];
    } else {
      for (let i = 0; i < n; i++) {
        const t = token();
        if (!/^[0-9]+$/.test(t)) throw new Error(`${name}: expected ${n} pixel values`);
        pixels[i] = Number(t);
      }
    }
    if (pixels.some((v) => v > maxval)) throw new Error(`${name}: a pixel is above maxval`);
    return { width, height, maxval, pixels };
  }

  // map_server's rule (client/src/io/map_formats.cpp RosOccupancyValue): 0 free, 100 occupied, -1
  // unknown, graded values in scale mode. Every value but 0 is blocked.
  function rosOccupancy(pixel, maxval, meta) {
    let colour = (pixel / maxval) * 255;
    if (meta.negate) colour = 255 - colour;
    if (meta.mode === "raw") {
      const v = Math.round(colour);
      return v > 100 ? -1 : v;
    }
    const occ = (255 - colour) / 255;
    if (occ > meta.occupied_thresh) return 100;
    if (occ < meta.free_thresh) return 0;
    if (meta.mode === "trinary") return -1;
    return 1 + Math.trunc((98 * (occ - meta.free_thresh)) / (meta.occupied_thresh - meta.free_thresh));
  }

  function rosMap(yamlText, yamlName, pgmBytes, pgmName) {
    const meta = parseRosYaml(yamlText, yamlName);
    const img = parsePgm(pgmBytes, pgmName);
    const rows = [];
    const chars = new Array(img.width);
    for (let r = 0; r < img.height; r++) {
      for (let c = 0; c < img.width; c++)
        chars[c] = rosOccupancy(img.pixels[r * img.width + c], img.maxval, meta) === 0 ? "." : "#";
      rows.push(chars.join(""));
    }
    return { rows, resolution: meta.resolution, origin_x: meta.origin_x, origin_y: meta.origin_y };
  }

  const baseName = (n) => n.replace(/^.*[\\/]/, "");
  const stem = (n) => baseName(n).replace(/\.[^.]*$/, "");
  const ext = (n) => (/\.([^.]*)$/.exec(n.toLowerCase()) || ["", ""])[1];

  // Reads a list of File objects into maps [{name, rows, resolution?, origin_x?, origin_y?}].
  // A .yaml needs its .pgm in the same selection. Throws Error naming the file at fault.
  async function readFiles(files) {
    const list = Array.from(files);
    const byName = new Map(list.map((f) => [baseName(f.name), f]));
    const used = new Set();
    const maps = [];
    for (const f of list) {
      const e = ext(f.name);
      if (e === "map") maps.push({ name: stem(f.name), ...parseMovingAi(await f.text(), f.name) });
      else if (e === "txt") maps.push({ name: stem(f.name), ...parseTextRows(await f.text(), f.name) });
      else if (e === "yaml" || e === "yml") {
        const text = await f.text();
        const image = baseName(parseRosYaml(text, f.name).image);
        const pgm = byName.get(image);
        if (!pgm) throw new Error(`${f.name}: its image '${image}' was not among the chosen ` +
                                  "files (choose or drop the .pgm together with the .yaml)");
        used.add(image);
        const bytes = new Uint8Array(await pgm.arrayBuffer());
        maps.push({ name: stem(f.name), ...rosMap(text, f.name, bytes, pgm.name) });
      } else if (e !== "pgm") {
        throw new Error(`${f.name}: unknown map format (expected .map, .yaml + .pgm or .txt)`);
      }
    }
    for (const f of list)
      if (ext(f.name) === "pgm" && !used.has(baseName(f.name)))
        throw new Error(`${f.name}: a .pgm needs the ROS .yaml that names it`);
    return maps;
  }

  return { parseMovingAi, parseTextRows, parseRosYaml, parsePgm, rosOccupancy, rosMap, readFiles };
})();
