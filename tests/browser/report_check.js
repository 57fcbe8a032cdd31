/* SPDX-License-Identifier: GPL-3.0-or-later */
/* Opens an analyze output's report.html in headless Chromium (puppeteer-core, Debian chromium)
 * from a file:// URL and checks it (run by tests/test_report.sh):
 *   node report_check.js OUTDIR ARTEFACT_DIR [closed]
 * - no request other than file:// (every other one is aborted and fails the test), no console
 *   error, no page error;
 * - the data block agrees with report.json (tile classes, stored meshes, mirror flags, the
 *   transforms' centroids and matrices within float32);
 * - the canvas is not blank (pixels read back from the WebGL canvas differ from the background);
 * - the colouring switch works: "mirrored" colouring changes the picture, and at a tile's
 *   visible point the colour says mirrored (red) or proper (blue) as report.json does;
 * - clicks select tiles: for points chosen on tiles near the camera, this script casts its own
 *   ray through the clicked pixel against every triangle (decoded from the page's data by this
 *   script, brute force) and the panel must show the nearest hit tile and its class from report.json;
 * - the section plane (y at half the height, through the page's controls): the plane is where the
 *   fraction says, the picture changes, clicks where the cut-away half hid a tile select the tile
 *   our own clipped ray meets; "hide class" hides exactly the selected tile's class (a click there
 *   then meets what lies behind), "show hidden" brings it back;
 * - an open scene does not start cut; with the argument "closed" (a room) the view must start cut
 *   and the tile picked at the canvas centre must not be a wall, while the same ray without the
 *   cut meets one;
 * - "boxes only" and the large-scene rule (?box_threshold=N): the tiles drawn with their mesh are
 *   the nearest ones within N triangles, the others boxes, and clicks still select.
 * Screenshots go to ARTEFACT_DIR. Prints one JSON line of figures (page size, load time). */
'use strict';
const fs = require('fs');
const path = require('path');
const puppeteer = require('puppeteer-core');

const [outdir, artefacts, mode] = process.argv.slice(2);
const closed = mode === 'closed'; // a closed scene: the view must start cut, showing the inside
if (!outdir || !artefacts) {
  console.error('usage: node report_check.js OUTDIR ARTEFACT_DIR [closed]');
  process.exit(2);
}
fs.mkdirSync(artefacts, { recursive: true });
const failures = [];
function check(ok, what) {
  if (!ok) failures.push(what);
  return ok;
}
function fail(what) {
  console.error('report_check: FAIL: ' + what);
  process.exit(1);
}

const htmlPath = path.resolve(outdir, 'report.html');
const html = fs.readFileSync(htmlPath, 'utf8');
const report = JSON.parse(fs.readFileSync(path.resolve(outdir, 'report.json'), 'utf8'));
const m = html.match(/<script type="application\/json" id="tessera-data">([\s\S]*?)<\/script>/);
if (!m) fail('report.html has no data block');
const data = JSON.parse(m[1]);

// ---- the data block against report.json (decoded here, independently of the page) -------
const b64 = (s) => Buffer.from(s, 'base64');
const u32 = (s) => { const b = b64(s); return Array.from({ length: b.length / 4 }, (_, i) => b.readUInt32LE(4 * i)); };
const f32 = (s) => { const b = b64(s); return Array.from({ length: b.length / 4 }, (_, i) => b.readFloatLE(4 * i)); };
const nTiles = data.tiles.n;
if (nTiles !== report.tiles.length) fail(`data block has ${nTiles} tiles, report.json ${report.tiles.length}`);
const tileMesh = u32(data.tiles.mesh), tileClass = u32(data.tiles.class), xf = f32(data.tiles.transform);
const flags = b64(data.tiles.flags);
const diag = report.input.diagonal;
for (let k = 0; k < nTiles; ++k) {
  const t = report.tiles[k];
  check(tileClass[k] === t.class && tileMesh[k] === t.mesh, `tile ${k}: class/mesh ${tileClass[k]}/${tileMesh[k]} vs ${t.class}/${t.mesh}`);
  check(Boolean(flags[k] & 1) === t.mirrored, `tile ${k}: mirrored flag`);
  for (let a = 0; a < 3; ++a)
    check(Math.abs(xf[12 * k + 9 + a] + data.origin[a] - t.centroid[a]) <= 1e-6 * diag + 1e-6 * Math.abs(t.centroid[a]), `tile ${k}: centroid`);
  for (let e = 0; e < 9; ++e) check(Math.abs(xf[12 * k + e] - t.mesh_transform[Math.floor(e / 3)][e % 3]) <= 1e-6, `tile ${k}: transform`);
}
check(data.meshes.length === report.meshes.length, 'stored mesh count');

// with OUTDIR/truth.json (tests/report_html_probe.c): the patterns and the hierarchy
const truthPath = path.resolve(outdir, 'truth.json');
const truth = fs.existsSync(truthPath) ? JSON.parse(fs.readFileSync(truthPath, 'utf8')) : null;
const tilePatternCount = new Array(nTiles).fill(0);
if (truth) {
  check(data.patterns && data.patterns.n === truth.patterns && data.patterns.items.length === Math.min(truth.patterns, 4096),
        'pattern count in the data block');
  for (const p of data.patterns ? data.patterns.items : []) {
    const mem = u32(p.members);
    check(mem.length === p.tiles * p.instances && mem.every((k) => k < nTiles), `pattern ${p.id}: members`);
    for (const k of mem) tilePatternCount[k]++;
  }
  check(data.hierarchy !== null, 'no hierarchy in the data block');
  if (data.hierarchy) {
    const node = u32(data.hierarchy.tile_node), depth = b64(data.hierarchy.tile_depth);
    for (let k = 0; k < nTiles; ++k)
      check(node[k] === truth.tile_node[k] && depth[k] === truth.tile_depth[k], `tile ${k}: hierarchy node/depth ${node[k]}/${depth[k]}, expected ${truth.tile_node[k]}/${truth.tile_depth[k]}`);
  }
  check(/<div id="hierarchy-svg"><svg[^>]*id="hag-probe"/.test(html) && !html.includes('<?xml'), 'the HAG SVG is not inline (or kept its prolog)');
}

// world triangles of every tile, from the stored meshes and the transforms
const tris = []; // [tile, ax, ay, az, bx, ...]
const meshGeom = data.meshes.map((mm) => {
  const p = f32(mm.positions), ib = b64(mm.indices);
  const idx = mm.index_bits === 32 ? Array.from({ length: ib.length / 4 }, (_, i) => ib.readUInt32LE(4 * i))
                                   : Array.from({ length: ib.length / 2 }, (_, i) => ib.readUInt16LE(2 * i));
  return { p, idx };
});
for (let k = 0; k < nTiles; ++k) {
  const g = meshGeom[tileMesh[k]], M = xf.slice(12 * k, 12 * k + 12);
  const w = (v) => [0, 1, 2].map((r) => M[3 * r] * g.p[3 * v] + M[3 * r + 1] * g.p[3 * v + 1] + M[3 * r + 2] * g.p[3 * v + 2] + M[9 + r]);
  for (let t = 0; t < g.idx.length; t += 3) tris.push({ tile: k, v: [w(g.idx[t]), w(g.idx[t + 1]), w(g.idx[t + 2])] });
}
// per tile and for the scene: bounds of the drawn triangles (the page's frame)
const tileLo = Array.from({ length: nTiles }, () => [Infinity, Infinity, Infinity]);
const tileHi = Array.from({ length: nTiles }, () => [-Infinity, -Infinity, -Infinity]);
for (const tr of tris)
  for (const v of tr.v)
    for (let a = 0; a < 3; ++a) tileLo[tr.tile][a] = Math.min(tileLo[tr.tile][a], v[a]), tileHi[tr.tile][a] = Math.max(tileHi[tr.tile][a], v[a]);
const sceneLo = [0, 1, 2].map((a) => Math.min(...tileLo.map((b) => b[a])));
const sceneHi = [0, 1, 2].map((a) => Math.max(...tileHi.map((b) => b[a])));
// a wall (floor, ceiling, the whole hull): spans at least half the scene along two axes
const isWall = (k) => [0, 1, 2].filter((a) => tileHi[k][a] - tileLo[k][a] >= 0.5 * (sceneHi[a] - sceneLo[a])).length >= 2;
const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const norm = (a) => { const l = Math.hypot(...a); return [a[0] / l, a[1] / l, a[2] / l]; };
// the page's section plane ({normal, constant}, or null): a hit on its cut-away side is not seen
let clip = null;
// Möller–Trumbore against every triangle: the two nearest seen hits with their tiles
function castRay(o, d, onlyTile, skipTile) {
  let best = { t: Infinity, tile: -1, bary: 0 }, second = Infinity;
  for (const tr of tris) {
    if (onlyTile !== undefined && tr.tile !== onlyTile) continue;
    const e1 = sub(tr.v[1], tr.v[0]), e2 = sub(tr.v[2], tr.v[0]), p = cross(d, e2), det = dot(e1, p);
    if (Math.abs(det) < 1e-18) continue;
    const s = sub(o, tr.v[0]), u = dot(s, p) / det;
    if (u < 0 || u > 1) continue;
    const q = cross(s, e1), v = dot(d, q) / det;
    if (v < 0 || u + v > 1) continue;
    const t = dot(e2, q) / det;
    if (t <= 0) continue;
    if (clip && dot(clip.normal, [o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]]) + clip.constant < 0) continue;
    if (skipTile && skipTile(tr.tile)) continue;
    if (t < best.t) {
      if (best.tile !== tr.tile) second = Math.min(second, best.t);
      best = { t, tile: tr.tile, bary: Math.min(u, v, 1 - u - v) };
    } else if (tr.tile !== best.tile) second = Math.min(second, t);
  }
  return { ...best, second };
}
// the camera's view of a world point: CSS pixel position (and the ray back through a pixel)
function cameraBasis(cam) {
  const f = norm(sub(cam.target, cam.position)), r = norm(cross(f, cam.up)), u = cross(r, f);
  return { f, r, u, th: Math.tan((cam.fov * Math.PI) / 360), aspect: cam.width / cam.height };
}
function project(cam, p) {
  const B = cameraBasis(cam), q = sub(p, cam.position), z = dot(q, B.f);
  if (z <= 0) return null;
  const nx = dot(q, B.r) / (z * B.th * B.aspect), ny = dot(q, B.u) / (z * B.th);
  return [cam.left + ((nx + 1) / 2) * cam.width, cam.top + ((1 - ny) / 2) * cam.height];
}
function rayThrough(cam, x, y) {
  const B = cameraBasis(cam), nx = ((x - cam.left) / cam.width) * 2 - 1, ny = 1 - ((y - cam.top) / cam.height) * 2;
  const d = [0, 1, 2].map((a) => B.f[a] + nx * B.th * B.aspect * B.r[a] + ny * B.th * B.u[a]);
  return norm(d);
}
// the controls float over the canvas and take the clicks there (the note below them does not)
const underControls = (cam, x, y) => cam.controls && x >= cam.controls.left - 4 && x <= cam.controls.right + 4 &&
                                     y >= cam.controls.top - 4 && y <= cam.controls.bottom + 4;
// click targets: the centre of the largest triangle of tiles near the camera, where our own
// ray says which tile is hit without ambiguity (well inside a triangle, the next tile farther)
function clickTargets(cam, want, only) {
  const byTile = new Map();
  for (const tr of tris) {
    if (only && !only(tr.tile)) continue;
    const a = Math.hypot(...cross(sub(tr.v[1], tr.v[0]), sub(tr.v[2], tr.v[0])));
    const cur = byTile.get(tr.tile);
    if (!cur || a > cur.a) byTile.set(tr.tile, { a, tr });
  }
  const cands = [...byTile.entries()].map(([tile, { tr }]) => {
    const c = [0, 1, 2].map((i) => (tr.v[0][i] + tr.v[1][i] + tr.v[2][i]) / 3);
    return { tile, c, dist: Math.hypot(...sub(c, cam.position)) };
  }).sort((a, b) => a.dist - b.dist);
  const out = [];
  for (const cd of cands) {
    if (out.length >= want) break;
    const px = project(cam, cd.c);
    if (!px || px[0] < cam.left + 20 || px[1] < cam.top + 20 || px[0] > cam.left + cam.width - 20 || px[1] > cam.top + cam.height - 20)
      continue;
    if (underControls(cam, px[0], px[1])) continue;
    const hit = castRay(cam.position, rayThrough(cam, px[0], px[1]));
    if (hit.tile < 0 || hit.bary < 0.02 || hit.second - hit.t < 1e-4 * diag) continue;
    if (out.some((o) => o.expect === hit.tile)) continue;
    // a point well inside the tile's image: the rays 3 pixels around it hit the same tile, so a
    // pixel of rounding between this ray and the page's rasteriser cannot land on a neighbour or
    // on the background (both were seen at tile borders)
    const inside = [[-3, 0], [3, 0], [0, -3], [0, 3], [-3, -3], [3, 3], [-3, 3], [3, -3]].every(([dx, dy]) => {
      const h = castRay(cam.position, rayThrough(cam, px[0] + dx, px[1] + dy));
      return h.tile === hit.tile && h.second - h.t >= 1e-4 * diag;
    });
    if (!inside) continue;
    out.push({ x: px[0], y: px[1], expect: hit.tile });
  }
  return out;
}

(async () => {
  const browser = await puppeteer.launch({
    executablePath: process.env.TESSERA_CHROMIUM || '/usr/bin/chromium',
    headless: true,
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist',
           '--disable-extensions', '--no-first-run', '--window-size=1400,1100'],
  });
  const consoleErrors = [], requests = [];
  let page;
  try {
    page = await browser.newPage();
    await page.setViewport({ width: 1400, height: 1100, deviceScaleFactor: 1 });
    await page.setRequestInterception(true);
    page.on('request', (r) => {
      if (r.url().startsWith('file://')) r.continue();
      else {
        requests.push(r.url());
        r.abort();
      }
    });
    page.on('console', (msg) => { if (msg.type() === 'error') consoleErrors.push(msg.text()); });
    page.on('pageerror', (e) => consoleErrors.push('page error: ' + e.message));
    const url = 'file://' + htmlPath;
    const t0 = Date.now();
    await page.goto(url, { waitUntil: 'load', timeout: 120000 });
    await page.waitForFunction('window.tessera && window.tessera.ready', { timeout: 120000 });
    const loadS = (Date.now() - t0) / 1000;
    const pageTimings = await page.evaluate(() => window.tessera.timings);
    const nextFrame = () => page.evaluate(() => new Promise((res) => requestAnimationFrame(() => requestAnimationFrame(res))));
    await nextFrame();
    clip = await page.evaluate(() => window.tessera.section);
    const hull = await page.evaluate(() => window.tessera.hull);
    if (!closed) check(!hull.cut && !clip, `an open scene starts cut (${hull.on_hull} of ${hull.rays} rays on ${hull.tiles.length} hull tiles)`);
    else {
      // the view starts cut above the contents, and the tile at the centre of the canvas is inside
      check(hull.cut && clip && clip.normal[1] === -1, `closed scene: the view did not start cut (${hull.on_hull} of ${hull.rays} rays on ${hull.tiles.length} hull tiles)`);
      const c0 = await page.evaluate(() => window.tessera.camera());
      const cx = c0.left + c0.width / 2, cy = c0.top + c0.height / 2;
      await page.mouse.click(cx, cy);
      await nextFrame();
      const centre = await page.evaluate(() => window.tessera.selected);
      check(centre >= 0 && !isWall(centre), `closed scene: the tile picked at the centre is ${centre}${centre >= 0 && isWall(centre) ? ', a wall' : ''}`);
      const seen = castRay(c0.position, rayThrough(c0, cx, cy));
      check(seen.tile >= 0 && !isWall(seen.tile), `closed scene: our ray through the centre meets tile ${seen.tile} after the cut`);
      const keep = clip;
      clip = null;
      const uncut = castRay(c0.position, rayThrough(c0, cx, cy));
      clip = keep;
      check(uncut.tile >= 0 && isWall(uncut.tile), `closed scene: without the cut the centre shows tile ${uncut.tile}, not a wall: the test scene is not closed`);
      await page.screenshot({ path: path.join(artefacts, 'report-closed.png') });
      await page.mouse.click(c0.left + 3, c0.top + c0.height - 3); // deselect (the background, or a tile)
      await page.evaluate(() => window.tessera.select(-1));
      await nextFrame();
    }
    // pixels of the canvas as drawn, read back through a 2D canvas (not through three.js)
    const pixels = () => page.evaluate(() => {
      const c = document.getElementById('view-canvas'), o = document.createElement('canvas');
      o.width = c.width, o.height = c.height;
      const g = o.getContext('2d');
      g.drawImage(c, 0, 0);
      return { w: o.width, h: o.height, css: c.getBoundingClientRect().width, d: Array.from(g.getImageData(0, 0, o.width, o.height).data) };
    });
    const bg = [0x20, 0x24, 0x2b];
    const nonBackground = (px) => {
      let n = 0;
      for (let i = 0; i < px.d.length; i += 4) if (Math.abs(px.d[i] - bg[0]) + Math.abs(px.d[i + 1] - bg[1]) + Math.abs(px.d[i + 2] - bg[2]) > 30) n++;
      return n;
    };
    const shot = (name) => page.screenshot({ path: path.join(artefacts, name) });
    const classPx = await pixels();
    const drawnPx = nonBackground(classPx);
    await shot('report-class.png');
    check(drawnPx > 0.01 * classPx.w * classPx.h, `canvas nearly blank: ${drawnPx} of ${classPx.w * classPx.h} pixels drawn`);

    // the colouring switch, through the page's own <select>
    await page.click('#mark-mirrored'); // unmarked: the wireframe would cover the sampled pixels
    await page.select('#colour-by', 'mirrored');
    await nextFrame();
    const mirPx = await pixels();
    await shot('report-mirrored.png');
    let changed = 0;
    for (let i = 0; i < mirPx.d.length; i += 4)
      if (Math.abs(mirPx.d[i] - classPx.d[i]) + Math.abs(mirPx.d[i + 1] - classPx.d[i + 1]) + Math.abs(mirPx.d[i + 2] - classPx.d[i + 2]) > 40) changed++;
    check(changed > 0.3 * drawnPx, `colour switch: only ${changed} of ${drawnPx} drawn pixels changed`);
    const cam = await page.evaluate(() => window.tessera.camera());
    const targets = clickTargets(cam, 4);
    check(targets.length >= 2, `only ${targets.length} unambiguous click targets found`);
    const scale = mirPx.w / mirPx.css;
    for (const t of targets) {
      const i = 4 * (Math.round((t.y - cam.top) * scale - 0.5) * mirPx.w + Math.round((t.x - cam.left) * scale - 0.5));
      const [r, , b] = mirPx.d.slice(i, i + 3), mirrored = report.tiles[t.expect].mirrored;
      // red 0xd03c3c (r/b 3.5) or blue-grey 0x7f9fc4 (b/r 1.54) scaled by the shading: judged by the
      // ratio, since a face turned from the light is dark (rgb 29,37,49: b - r only 20; seed 1857385780)
      check(mirrored ? r > 1.5 * b + 2 : b > 1.2 * r + 2, `mirrored colouring at tile ${t.expect} (mirrored ${mirrored}): rgb ${mirPx.d.slice(i, i + 3)}`);
    }
    if (truth) {
      // hierarchy level (grey: the root draws it, blue: one arc below) and the pattern colouring
      check(await page.evaluate(() => !document.querySelector('#colour-by option[value="level"]').disabled &&
                                      !document.querySelector('#colour-by option[value="pattern"]').disabled), 'pattern/level colouring disabled');
      await page.select('#colour-by', 'level');
      await nextFrame();
      const levelPx = await pixels();
      await shot('report-level.png');
      for (const t of targets) {
        const i = 4 * (Math.round((t.y - cam.top) * scale - 0.5) * levelPx.w + Math.round((t.x - cam.left) * scale - 0.5));
        const [r, , b] = levelPx.d.slice(i, i + 3), d = truth.tile_depth[t.expect];
        check(d === 1 ? b > 1.8 * r : b < 1.3 * r && r < 1.3 * b, `level colouring at tile ${t.expect} (depth ${d}): rgb ${levelPx.d.slice(i, i + 3)}`);
      }
      await page.select('#colour-by', 'pattern');
      await nextFrame();
      const patPx = await pixels();
      await shot('report-pattern.png');
      let differ = 0;
      for (let i = 0; i < patPx.d.length; i += 4) if (Math.abs(patPx.d[i] - classPx.d[i]) + Math.abs(patPx.d[i + 2] - classPx.d[i + 2]) > 40) differ++;
      check(differ > 0.1 * drawnPx, `pattern colouring: only ${differ} of ${drawnPx} drawn pixels differ from the class colouring`);
    }
    // the symmetry part colouring: offered exactly when report.json writes meshes as parts; it
    // then paints the parts yellow (0xffd24d) where the class colouring did not
    const nParts = report.meshes.filter((m) => m.symmetry_part).length;
    let symmetryPixels = 0;
    const symInfo = await page.evaluate(() => ({ n: window.tessera.symmetryMeshes,
                                                 disabled: document.querySelector('#colour-by option[value="symmetry"]').disabled }));
    check(symInfo.n === nParts && symInfo.disabled === (nParts === 0),
          `symmetry colouring: ${symInfo.n} meshes coloured (option disabled ${symInfo.disabled}), report.json has ${nParts} parts`);
    if (nParts) {
      await page.select('#colour-by', 'symmetry');
      await nextFrame();
      const symPx = await pixels();
      await shot('report-symmetry.png');
      let yellow = 0;
      for (let i = 0; i < symPx.d.length; i += 4) {
        const [r, g, b] = symPx.d.slice(i, i + 3);
        const moved = Math.abs(r - classPx.d[i]) + Math.abs(g - classPx.d[i + 1]) + Math.abs(b - classPx.d[i + 2]) > 40;
        if (moved && r > 1.6 * b + 10 && g > 1.3 * b + 10) yellow++;
      }
      check(yellow > 0, `symmetry colouring: no part painted yellow (${nParts} meshes written as parts)`);
      symmetryPixels = yellow;
    }
    await page.select('#colour-by', 'class');

    // clicks select the tile under the pointer
    const clicked = [];
    for (const t of targets) {
      await page.mouse.click(t.x, t.y);
      await nextFrame();
      const got = await page.evaluate(() => {
        const e = document.querySelector('#panel-tile');
        return e ? { tile: Number(e.dataset.tile), cls: Number(document.getElementById('panel-class').textContent), group: e.dataset.group } : null;
      });
      if (!check(got !== null, `click at (${t.x.toFixed(1)}, ${t.y.toFixed(1)}) selected nothing (expected tile ${t.expect})`)) continue;
      check(got.tile === t.expect, `click at (${t.x.toFixed(1)}, ${t.y.toFixed(1)}) selected tile ${got.tile}, the ray hits tile ${t.expect}`);
      check(got.cls === report.tiles[got.tile].class, `panel shows class ${got.cls} for tile ${got.tile}, report.json ${report.tiles[got.tile].class}`);
      check(got.group === report.tiles[got.tile].group, `panel shows group ${got.group} for tile ${got.tile}, report.json ${report.tiles[got.tile].group}`);
      if (truth && got.tile === t.expect) {
        const text = await page.evaluate(() => document.getElementById('panel').textContent);
        check(text.includes(`Patterns (${tilePatternCount[got.tile]} instance(s) hold this tile)`), `panel of tile ${got.tile}: pattern count ${tilePatternCount[got.tile]} not shown`);
        check(text.includes(`drawn by node ${truth.tile_node[got.tile]}`), `panel of tile ${got.tile}: not drawn by node ${truth.tile_node[got.tile]}`);
      }
      clicked.push(got.tile);
    }
    await shot('report-selected.png');
    // a click on the background clears the selection
    const corner = [cam.left + 3, cam.top + cam.height - 3];
    const cornerFree = castRay(cam.position, rayThrough(cam, corner[0], corner[1])).tile < 0;
    // (a closed scene framed on its contents may show its walls there)
    check(cornerFree || closed, 'the corner of the view is not background');
    if (cornerFree) {
      await page.mouse.click(corner[0], corner[1]);
      await nextFrame();
      check(await page.evaluate(() => window.tessera.selected === -1 && !!document.getElementById('panel-none')), 'a click on the background keeps a selection');
    }

    let sectionClicks = 0;
    // the section plane, through the page's controls: y at half the scene's height keeps the
    // lower half; a click where the upper half hid a tile selects the tile seen through the cut
    {
      const before = await pixels();
      const sec = await page.evaluate(() => {
        const a = document.getElementById('section-axis'), p = document.getElementById('section-pos');
        const f = document.getElementById('section-flip');
        a.value = 'y', f.checked = false;
        a.dispatchEvent(new Event('change'));
        p.value = String(Number(p.max) / 2);
        p.dispatchEvent(new Event('input'));
        return window.tessera.section;
      });
      const at = 0.5 * (sceneLo[1] + sceneHi[1]);
      check(sec && sec.normal[0] === 0 && sec.normal[1] === -1 && sec.normal[2] === 0 && Math.abs(sec.constant - at) <= 1e-5 * diag,
            `section y at 1/2: plane ${JSON.stringify(sec)}, expected normal (0,-1,0), constant ${at}`);
      clip = sec;
      await nextFrame();
      const after = await pixels();
      await shot('report-section.png');
      let differ = 0;
      for (let i = 0; i < after.d.length; i += 4) if (Math.abs(after.d[i] - before.d[i]) + Math.abs(after.d[i + 2] - before.d[i + 2]) > 40) differ++;
      const throughs = [];
      const camS = await page.evaluate(() => window.tessera.camera());
      for (let i = 1; i < 16 && throughs.length < 3; ++i)
        for (let j = 1; j < 12 && throughs.length < 3; ++j) {
          const x = camS.left + (camS.width * i) / 16, y = camS.top + (camS.height * j) / 12, d = rayThrough(camS, x, y);
          clip = null;
          const uncut = castRay(camS.position, d);
          clip = sec;
          const h = castRay(camS.position, d);
          if (uncut.tile < 0 || h.tile < 0 || h.tile === uncut.tile || h.bary < 0.02 || h.second - h.t < 1e-4 * diag) continue;
          if (underControls(camS, x, y)) continue;
          const inside = [[-3, 0], [3, 0], [0, -3], [0, 3]].every(([dx, dy]) => {
            const n = castRay(camS.position, rayThrough(camS, x + dx, y + dy));
            return n.tile === h.tile && n.second - n.t >= 1e-4 * diag;
          });
          if (inside) throughs.push({ x, y, expect: h.tile, hidden_by: uncut.tile });
        }
      if (throughs.length) check(differ > 0, 'section: the picture did not change');
      sectionClicks = throughs.length;
      for (const t of throughs) {
        await page.mouse.click(t.x, t.y);
        await nextFrame();
        const got = await page.evaluate(() => window.tessera.selected);
        check(got === t.expect, `section: click at (${t.x.toFixed(1)}, ${t.y.toFixed(1)}) selected ${got}; through the cut the ray meets ${t.expect} (tile ${t.hidden_by} cut away)`);
      }
      // hiding: the selected tile's class through the panel's button, then everything back
      const sel = await page.evaluate(() => window.tessera.selected);
      if (sel >= 0) {
        const cls = tileClass[sel], members = [...Array(nTiles).keys()].filter((k) => tileClass[k] === cls);
        await page.click('#hide-class');
        await nextFrame();
        const st = await page.evaluate((n) => ({ hidden: window.tessera.hiddenTiles, each: Array.from({ length: n }, (_, k) => window.tessera.isHidden(k)),
                                                 selected: window.tessera.selected, full: window.tessera.fullTiles, boxes: window.tessera.boxTiles }), nTiles);
        check(st.hidden === members.length && members.every((k) => st.each[k]) && st.each.filter((v) => v).length === members.length,
              `hide class ${cls}: ${st.hidden} tiles hidden, the class has ${members.length}`);
        check(st.selected === -1 && st.full + st.boxes + st.hidden === nTiles, `hide class ${cls}: selection ${st.selected}, drawn ${st.full}+${st.boxes}`);
        const t = throughs.find((q) => q.expect === sel);
        if (t) { // the same click now meets what lies behind the hidden class
          const behind = castRay(camS.position, rayThrough(camS, t.x, t.y), undefined, (k) => tileClass[k] === cls);
          await page.mouse.click(t.x, t.y);
          await nextFrame();
          const got = await page.evaluate(() => window.tessera.selected);
          check(got < 0 || tileClass[got] !== cls, `hidden class ${cls}: a click selected its tile ${got}`);
          if (behind.tile >= 0 && behind.bary >= 0.02 && behind.second - behind.t >= 1e-3 * diag)
            check(got === behind.tile, `hidden class ${cls}: click selected ${got}, behind it lies ${behind.tile}`);
        }
        await page.click('#show-hidden');
        await nextFrame();
        check(await page.evaluate(() => window.tessera.hiddenTiles) === 0, 'show hidden: tiles still hidden');
      }
      await page.evaluate(() => {
        const a = document.getElementById('section-axis');
        a.value = 'off';
        a.dispatchEvent(new Event('change'));
        window.tessera.select(-1);
      });
      clip = null; // the rest runs on the whole scene (the page's section is off now)
      check(await page.evaluate(() => window.tessera.section === null), 'section off: the page still clips');
      await nextFrame();
    }

    // boxes only: every tile a box, and a click on a box selects its tile
    await page.click('#show-boxes');
    await nextFrame();
    const boxState = await page.evaluate(() => [window.tessera.fullTiles, window.tessera.boxTiles]);
    check(boxState[0] === 0 && boxState[1] === nTiles, `boxes only: ${boxState} (full, boxes)`);
    const boxPx = await pixels();
    check(nonBackground(boxPx) > 0.01 * boxPx.w * boxPx.h, 'boxes only: canvas blank');
    await shot('report-boxes.png');
    await page.click('#show-boxes');

    // the large-scene rule at a threshold of half the input: the nearest tiles, in order, get
    // their meshes up to that many triangles
    const threshold = Math.max(1, Math.floor(report.input.triangles / 2));
    await page.goto(url + '?box_threshold=' + threshold, { waitUntil: 'load', timeout: 120000 });
    await page.waitForFunction('window.tessera && window.tessera.ready', { timeout: 120000 });
    await nextFrame();
    clip = await page.evaluate(() => window.tessera.section); // a closed scene starts cut again
    const lod = await page.evaluate((n) => ({ large: window.tessera.large, full: Array.from({ length: n }, (_, k) => window.tessera.isFull(k)),
                                              cam: window.tessera.camera() }), nTiles);
    check(lod.large, 'box_threshold below the input does not switch to boxes');
    {
      const centre = (k) => { // the centre of the tile's stored-mesh bounds, in the page's frame
        const b = data.meshes[tileMesh[k]], c = [0, 1, 2].map((a) => 0.5 * (b.bmin[a] + b.bmax[a]));
        return [0, 1, 2].map((r) => xf[12 * k + 3 * r] * c[0] + xf[12 * k + 3 * r + 1] * c[1] + xf[12 * k + 3 * r + 2] * c[2] + xf[12 * k + 9 + r]);
      };
      const radius = (k) => { const b = data.meshes[tileMesh[k]]; return 0.5 * Math.hypot(...[0, 1, 2].map((a) => Math.max(b.bmax[a] - b.bmin[a], 1e-6 * data.diagonal))); };
      const order = [...Array(nTiles).keys()].map((k) => [k, Math.max(0, Math.hypot(...sub(centre(k), lod.cam.position)) - radius(k))])
        .sort((a, b) => a[1] - b[1] || a[0] - b[0]);
      let budget = threshold, expectFull = new Array(nTiles).fill(false);
      for (const [k, dist] of order) {
        const t = data.meshes[tileMesh[k]].triangles;
        if (t > budget) break;
        budget -= t;
        expectFull[k] = true;
      }
      // float32 (page) against float64 (here) may order two tiles at equal distance differently
      const differ = expectFull.filter((v, k) => v !== lod.full[k]).length;
      check(differ <= 2, `large-scene rule: ${differ} tiles drawn otherwise than nearest-first within ${threshold} triangles`);
      check(lod.full.some((v) => v) && lod.full.some((v) => !v), 'large-scene rule: expected both meshes and boxes');
    }
    await shot('report-large.png');
    const boxTargets = clickTargets(lod.cam, 2, (k) => lod.full[k]);
    for (const t of boxTargets) {
      await page.mouse.click(t.x, t.y);
      await nextFrame();
      const got = await page.evaluate(() => window.tessera.selected);
      // a box in front of the mesh may take the click: then it must be a box tile; and with
      // boxes in the scene the page's nearest hit can differ from ours at an equal depth (seen
      // once in ~5 runs under the sanitizer build), so a mesh tile is accepted when it lies under
      // the cursor (our ray through the pixel meets its triangles)
      const underCursor = got >= 0 && castRay(lod.cam.position, rayThrough(lod.cam, t.x, t.y), got).tile === got;
      check(got === t.expect || (got >= 0 && !lod.full[got]) || underCursor,
            `large scene: click selected ${got}, expected ${t.expect}, a box, or a tile under the cursor`);
    }
    const errs = await page.evaluate(() => window.tessera.errors);
    consoleErrors.push(...errs);
    const info = { page_bytes: fs.statSync(htmlPath).size, load_s: loadS, page_timings: pageTimings, tiles: nTiles, drawn_pixels: drawnPx, colour_changed: changed, symmetry_part_pixels: symmetryPixels,
                   clicked, section_clicks: sectionClicks, requests: requests.length, console_errors: consoleErrors.length };
    console.log('report_check: ' + JSON.stringify(info));
  } finally {
    await browser.close();
  }
  check(requests.length === 0, 'network requests: ' + requests.join(' '));
  check(consoleErrors.length === 0, 'console errors: ' + consoleErrors.join(' | '));
  if (failures.length) {
    for (const f of failures.slice(0, 30)) console.error('report_check: FAIL: ' + f);
    process.exit(1);
  }
  console.log('report_check: ok');
})().catch((e) => {
  console.error('report_check: FAIL: ' + (e && e.stack ? e.stack : e));
  process.exit(1);
});
