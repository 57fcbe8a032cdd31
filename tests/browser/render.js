/* SPDX-License-Identifier: GPL-3.0-or-later */
// Pictures of tessera's outputs in headless Chromium (docs/rendering.md).
//
//   node tests/browser/render.js --out PNGDIR [--width W] [--height H] [--timeout S]
//        [--expect CASE=WORDS]... CASE=DIR...
//
// Each DIR is an `analyze` output directory (scene.glb, flat.glb, scene.x3d, flat.x3d). The files
// are served by a local HTTP server (file:// forbids modules and fetch), Debian's chromium is driven
// by puppeteer-core (no browser is downloaded), scene.glb and flat.glb are drawn by three.js
// (render_gltf.html) and scene.x3d and flat.x3d by X_ITE (render_x3d.html), all four from one
// camera computed from the exact bounding box of flat.glb, into PNGDIR/CASE_{gltf,x3d}_{scene,flat}.png
// (plus CASE_{gltf,x3d}_diff.png: red where instanced and flat differ) and PNGDIR/render.json.
// A case passes when, in this order (a case stops at its first failure):
//   1. every page loads without a console error, page error or failed request;
//   then for glTF (three.js), then for X3D (X_ITE):
//   2. each picture shows the scene: its corners are the background colour (they lie outside the
//      framed bounding sphere), at least MIN_COVERAGE of its pixels differ from the background,
//      and at most MAX_DARK of those are near black (black faces);
//   3. the instanced and the flat scene graphs reach the same number of triangles (glTF: also
//      drawn), and the flat file mirrors nothing;
//   4. instanced and flat pictures agree: at most MAX_DIFFERING of the scene's pixels (those not
//      background in either) differ by more than PIXEL_THRESHOLD in a channel;
//   then across the formats:
//   5. glTF and X3D hold the same triangles and the same number of mirrored
//      (negative-determinant) copies;
//   6. scene.glb has the bounding box of flat.glb (within BBOX_TOLERANCE of the diagonal);
//   7. glTF and X3D show the same silhouette (one camera): at most MAX_SILHOUETTE_MISMATCH of the
//      flat pictures' scene pixels are scene in one and background in the other.
// One line per case on stdout; on any failure the last line is "render: FAILED: CASE: reason" and
// the exit status 1 (2 for a usage error or when the browser cannot start). With --expect
// CASE=WORDS the case must fail, with a reason containing WORDS (or one of WORDS1|WORDS2...): the
// test's own negative cases, which show that each check can fail.
// Environment: TESSERA_NODE_MODULES (three, x_ite, puppeteer-core), TESSERA_CHROMIUM (default
// /usr/bin/chromium).
'use strict';
const fs = require('fs');
const path = require('path');
const http = require('http');
const {readPNG, pictureFigures, difference, encodePNG} = require('./compare_png.js');

// The documented bounds (docs/rendering.md explains each choice).
const BACKGROUND = [51, 64, 77];        // sRGB 0..255, a dark slate no writer's colour is near
const BACKGROUND_TOLERANCE = 8;         // a pixel within 8 levels of it in every channel is background
const CORNER_TOLERANCE = 2;             // the corners must be the background almost exactly
const MIN_COVERAGE = 0.005;             // 0.5 % of the viewport shows the scene
const DARK_LUMA = 10;                   // Rec. 709 luma below 10/255: a black pixel
const MAX_DARK = 0.25;                  // at most a quarter of the scene's pixels black
const PIXEL_THRESHOLD = 32;             // instanced vs flat: a pixel differs by more than 32/255
const MAX_DIFFERING = 0.01;             // ... on at most 1 % of the scene's pixels
const MAX_SILHOUETTE_MISMATCH = 0.03;   // glTF vs X3D silhouettes: 3 % of the scene's pixels
const BBOX_TOLERANCE = 1e-5;            // scene.glb vs flat.glb bounding box, of the diagonal
const FOV_Y = 40 * Math.PI / 180;       // vertical field of view
const VIEW_DIRECTION = [0.56, 0.48, 0.68]; // from the centre to the eye, generic (no face edge-on)

function usage(msg) {
  console.error(`render: ${msg}\nusage: node render.js --out PNGDIR [--width W] [--height H] [--timeout S] [--expect CASE=WORDS]... CASE=DIR...`);
  process.exit(2);
}

function parseArgs(argv) {
  const o = {out: null, width: 640, height: 480, timeout: 60, expect: {}, cases: []};
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    const value = () => { if (i + 1 >= argv.length) usage(`${a} needs a value`); return argv[++i]; };
    if (a === '--out') o.out = value();
    else if (a === '--width') o.width = parseInt(value(), 10);
    else if (a === '--height') o.height = parseInt(value(), 10);
    else if (a === '--timeout') o.timeout = Number(value());
    else if (a === '--expect') {
      const v = value(), eq = v.indexOf('=');
      if (eq <= 0) usage(`--expect ${v}: want CASE=WORDS`);
      o.expect[v.slice(0, eq)] = v.slice(eq + 1);
    } else if (a.startsWith('--')) usage(`unknown option ${a}`);
    else {
      const eq = a.indexOf('=');
      if (eq <= 0 || !/^[A-Za-z0-9_-]+$/.test(a.slice(0, eq))) usage(`${a}: want CASE=DIR (CASE of letters, digits, _ and -)`);
      o.cases.push({name: a.slice(0, eq), dir: path.resolve(a.slice(eq + 1))});
    }
  }
  if (!o.out) usage('--out is required');
  if (!o.cases.length) usage('no CASE=DIR given');
  if (!(o.width >= 64 && o.height >= 64 && o.width <= 4096 && o.height <= 4096)) usage('bad --width/--height');
  // X3D's fieldOfView is the angle of the smaller side, three.js's fov the vertical one: they
  // agree only in landscape
  if (o.width < o.height) usage('--width must be at least --height (landscape)');
  for (const k of Object.keys(o.expect)) if (!o.cases.some(c => c.name === k)) usage(`--expect ${k}: no such case`);
  return o;
}

const MIME = {'.html': 'text/html', '.js': 'text/javascript', '.mjs': 'text/javascript', '.json': 'application/json',
  '.glb': 'model/gltf-binary', '.gltf': 'model/gltf+json', '.bin': 'application/octet-stream', '.x3d': 'model/x3d+xml',
  '.css': 'text/css', '.png': 'image/png', '.wasm': 'application/wasm'};

// A static server: resolve(parts of the URL path) gives [directory, relative parts] or null;
// nothing outside the directories it names is served.
function startServer(resolve) {
  const server = http.createServer((req, res) => {
    const parts = decodeURIComponent(new URL(req.url, 'http://localhost').pathname).split('/').filter(Boolean);
    const where = parts.some(p => p === '..' || p === '.') ? null : resolve(parts);
    if (!where || !where[0]) { res.writeHead(404); res.end(); return; }
    const file = path.join(where[0], ...where[1]);
    fs.readFile(file, (err, data) => {
      if (err) { res.writeHead(404); res.end(); return; }
      res.writeHead(200, {'Content-Type': MIME[path.extname(file)] || 'application/octet-stream', 'Cache-Control': 'no-store'});
      res.end(data);
    });
  });
  return new Promise((resolveServer, reject) => {
    server.on('error', reject);
    server.listen(0, '127.0.0.1', () => resolveServer(server));
  });
}

const sub = (a, b) => a.map((x, i) => x - b[i]);
const add = (a, b) => a.map((x, i) => x + b[i]);
const scale = (a, s) => a.map(x => x * s);
const dot = (a, b) => a.reduce((s, x, i) => s + x * b[i], 0);
const norm = a => Math.sqrt(dot(a, a));
const unit = a => scale(a, 1 / norm(a));
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];

// Rotation matrix with columns right, up, back -> axis-angle [x, y, z, angle] (via the quaternion,
// which stays accurate near angles 0 and pi).
function axisAngle(right, up, back) {
  const m = [[right[0], up[0], back[0]], [right[1], up[1], back[1]], [right[2], up[2], back[2]]];
  const tr = m[0][0] + m[1][1] + m[2][2];
  let w, x, y, z;
  if (tr > 0) {
    const s = 2 * Math.sqrt(tr + 1);
    w = s / 4; x = (m[2][1] - m[1][2]) / s; y = (m[0][2] - m[2][0]) / s; z = (m[1][0] - m[0][1]) / s;
  } else if (m[0][0] > m[1][1] && m[0][0] > m[2][2]) {
    const s = 2 * Math.sqrt(1 + m[0][0] - m[1][1] - m[2][2]);
    w = (m[2][1] - m[1][2]) / s; x = s / 4; y = (m[0][1] + m[1][0]) / s; z = (m[0][2] + m[2][0]) / s;
  } else if (m[1][1] > m[2][2]) {
    const s = 2 * Math.sqrt(1 + m[1][1] - m[0][0] - m[2][2]);
    w = (m[0][2] - m[2][0]) / s; x = (m[0][1] + m[1][0]) / s; y = s / 4; z = (m[1][2] + m[2][1]) / s;
  } else {
    const s = 2 * Math.sqrt(1 + m[2][2] - m[0][0] - m[1][1]);
    w = (m[1][0] - m[0][1]) / s; x = (m[0][2] + m[2][0]) / s; y = (m[1][2] + m[2][1]) / s; z = s / 4;
  }
  if (w < 0) { w = -w; x = -x; y = -y; z = -z; }
  const sinHalf = Math.sqrt(x * x + y * y + z * z);
  if (sinHalf < 1e-12) return [0, 0, 1, 0];
  return [x / sinHalf, y / sinHalf, z / sinHalf, 2 * Math.atan2(sinHalf, w)];
}

// The camera that frames the bounding sphere of the box, identical for every picture of a case.
function cameraFor(bbox, width, height) {
  const centre = scale(add(bbox.min, bbox.max), 0.5);
  const radius = norm(sub(bbox.max, bbox.min)) / 2;
  if (!(radius > 0) || !Number.isFinite(radius)) throw new Error(`flat.glb: empty or degenerate bounding box`);
  const halfAngle = Math.min(FOV_Y, 2 * Math.atan(Math.tan(FOV_Y / 2) * width / height)) / 2;
  const distance = 1.02 * radius / Math.sin(halfAngle);
  const back = unit(VIEW_DIRECTION);
  const right = unit(cross([0, 1, 0], back));
  const up = cross(back, right);
  const position = add(centre, scale(back, distance));
  return {width, height, background: BACKGROUND, fov_y: FOV_Y, position, right, up, back,
          orientation: axisAngle(right, up, back), near: distance - 1.05 * radius, far: distance + 1.05 * radius,
          centre, radius};
}

class CaseFailure extends Error {}
const fail = msg => { throw new CaseFailure(msg); };

// One page per renderer for the whole run (SwiftShader compiles shaders slowly; the pages keep
// their renderer, programs and environment from file to file). Every console error, page error,
// failed request and HTTP error of a page is kept in its problems list.
async function openPage(browser, base, kind, timeoutS, width, height) {
  const page = await browser.newPage();
  await page.setViewport({width, height, deviceScaleFactor: 1});
  const problems = [], warnings = [];
  page.on('console', m => {
    if (m.type() === 'error') problems.push(`console error: ${m.text()}`);
    else if (m.type() === 'warn' || m.type() === 'warning') warnings.push(m.text());
  });
  page.on('pageerror', e => problems.push(`page error: ${e.message}`));
  // net::ERR_ABORTED is Chromium cancelling a duplicate or superseded fetch (seen on a file that
  // loaded fine); a real failure to load then shows as the loader's error and a failed result.
  page.on('requestfailed', r => {
    const why = r.failure() ? r.failure().errorText : '?';
    if (why !== 'net::ERR_ABORTED') problems.push(`request failed: ${r.url()} (${why})`);
  });
  page.on('response', r => { if (r.status() >= 400) problems.push(`HTTP ${r.status()} for ${r.url()}`); });
  try {
    await page.goto(`${base}/page/render_${kind}.html`, {waitUntil: 'load', timeout: timeoutS * 1000});
    await page.waitForFunction('window.tesseraReady === true', {timeout: timeoutS * 1000, polling: 50});
  } catch (e) {
    throw new Error(`render_${kind}.html: ${problems[0] || e.message.split('\n')[0]}`);
  }
  if (problems.length) throw new Error(`render_${kind}.html: ${problems[0]}`);
  return {page, problems, warnings, kind, timeoutS};
}

// Loads (and with view draws) /files/CASE/FILE on page p; fails the case on any problem.
async function draw(p, caseName, file, view) {
  const before = p.problems.length, warned = p.warnings.length, t0 = Date.now();
  const url = `/files/${caseName}/${file}`;
  await p.page.bringToFront(); // a background tab gets no animation frames
  let result, timer;
  try {
    result = await Promise.race([
      p.page.evaluate((u, v) => window.tesseraRender(u, v), url, view || null),
      new Promise((_, reject) => { timer = setTimeout(() => reject(new Error(`no picture within ${p.timeoutS} s`)), p.timeoutS * 1000); })]);
  } catch (e) {
    fail(`${file}: ${p.problems[before] || e.message.split('\n')[0]}`);
  } finally {
    clearTimeout(timer);
  }
  if (process.env.TESSERA_RENDER_VERBOSE) console.log(`render: ${caseName}/${file} (${p.kind}${view ? '' : ', measure'}): ${Date.now() - t0} ms`);
  if (p.problems.length > before) fail(`${file}: ${p.problems[before]}`);
  if (!result || !result.ok) fail(`${file}: ${(result && result.error) || 'the page gave no result'}`);
  result.console_warnings = p.warnings.slice(warned); // reported, not failed on
  return result;
}

async function picture(ctx, c, kind, which, view) {
  const label = `${which}.${kind === 'gltf' ? 'glb' : 'x3d'}`;
  const p = ctx.pages[kind];
  const result = await draw(p, c.name, label, view);
  const png = path.join(ctx.out, `${c.name}_${kind}_${which}.png`);
  await p.page.screenshot({path: png, clip: {x: 0, y: 0, width: view.width, height: view.height}});
  const img = readPNG(png);
  const fig = pictureFigures(img, BACKGROUND, BACKGROUND_TOLERANCE, DARK_LUMA);
  return {label, png, img, result, fig};
}

function checkPicture(p) {
  for (const corner of p.fig.corners)
    if (corner.some((v, i) => Math.abs(v - BACKGROUND[i]) > CORNER_TOLERANCE))
      fail(`${p.label}: a corner of the picture is rgb(${corner}), not the background rgb(${BACKGROUND}) (camera or background not applied)`);
  if (p.fig.coverage < MIN_COVERAGE)
    fail(`${p.label}: blank picture: ${(100 * p.fig.coverage).toFixed(2)} % of the pixels show the scene (< ${100 * MIN_COVERAGE} %)`);
  if (p.fig.dark_fraction > MAX_DARK)
    fail(`${p.label}: black faces: ${(100 * p.fig.dark_fraction).toFixed(1)} % of the scene's pixels are near black (> ${100 * MAX_DARK} %)`);
}

async function runCase(ctx, c) {
  for (const f of ['scene.glb', 'flat.glb', 'scene.x3d', 'flat.x3d'])
    if (!fs.existsSync(path.join(c.dir, f))) fail(`${f} missing in ${c.dir}`);
  ctx.roots[c.name] = c.dir;
  // 1. the camera, from the exact bounding box of the flat glTF
  const measure = await draw(ctx.pages.gltf, c.name, 'flat.glb', null);
  const view = cameraFor(measure.bbox, ctx.width, ctx.height);
  const summary = {camera: view, pictures: {}};
  ctx.summary[c.name] = summary;
  const pics = {};
  for (const kind of ['gltf', 'x3d']) {
    const name = kind === 'gltf' ? 'glTF' : 'X3D';
    for (const which of ['scene', 'flat']) {
      const p = pics[`${kind}_${which}`] = await picture(ctx, c, kind, which, view);
      summary.pictures[`${kind}_${which}`] = {png: p.png, coverage: p.fig.coverage, dark_fraction: p.fig.dark_fraction, page: p.result};
      // 2. each picture shows the scene
      checkPicture(p);
    }
    // 3. the same triangles through the instanced and the flat scene graph
    const inst = pics[`${kind}_scene`].result, flat = pics[`${kind}_flat`].result;
    if (inst.triangles !== flat.triangles) fail(`instanced and flat ${name} hold ${inst.triangles} and ${flat.triangles} triangles`);
    if (kind === 'gltf' && inst.drawn_triangles !== flat.drawn_triangles)
      fail(`instanced and flat glTF drew ${inst.drawn_triangles} and ${flat.drawn_triangles} triangles`);
    if ((flat.mirrored_meshes || flat.mirrored_shapes || 0) !== 0) fail(`flat ${name} holds mirrored copies`);
    if (kind === 'x3d' && !(inst.viewpoint_bound && flat.viewpoint_bound)) fail('X_ITE did not bind the test viewpoint');
    // 4. instanced vs flat pictures
    const d = difference(pics[`${kind}_scene`].img, pics[`${kind}_flat`].img, PIXEL_THRESHOLD, BACKGROUND, BACKGROUND_TOLERANCE);
    fs.writeFileSync(path.join(ctx.out, `${c.name}_${kind}_diff.png`), encodePNG(d.image));
    summary[`${kind}_instanced_vs_flat`] = {differing: d.differing, scene_pixels: d.union, differing_fraction: d.differing_fraction};
    if (d.differing_fraction > MAX_DIFFERING)
      fail(`instanced and flat ${name} pictures differ on ${(100 * d.differing_fraction).toFixed(2)} % of the scene's pixels (> ${100 * MAX_DIFFERING} %; see ${c.name}_${kind}_diff.png)`);
  }
  // 5. the two formats hold the same triangles and mirror the same copies
  const g = pics.gltf_scene.result, x = pics.x3d_scene.result;
  if (x.triangles !== g.triangles) fail(`the X3D holds ${x.triangles} triangles, the glTF ${g.triangles}`);
  // Mirrored copies: the same count, unless a stored mesh is written as a symmetry part (its
  // mirror elements draw mirrored shapes, and scene.glb may write that mesh whole: report.json's
  // meshes[].symmetry_part.in_glb); the same triangles and pictures are checked above either way
  let parts = 0;
  try {
    const rep = JSON.parse(fs.readFileSync(path.join(c.dir, 'report.json'), 'utf8'));
    parts = rep.meshes.filter(m => m.symmetry_part).length;
  } catch (e) { parts = 0; }
  summary.symmetry_parts = parts;
  if (!parts && x.mirrored_shapes !== g.mirrored_meshes)
    fail(`the X3D mirrors ${x.mirrored_shapes} shapes, the glTF ${g.mirrored_meshes} meshes`);
  // 6. the instanced glTF covers the box of the flat one
  const diag = 2 * view.radius, sb = g.bbox, fb = measure.bbox;
  const boxError = Math.max(...[0, 1, 2].flatMap(i => [Math.abs(sb.min[i] - fb.min[i]), Math.abs(sb.max[i] - fb.max[i])]));
  summary.bbox_error = boxError / diag;
  if (boxError > BBOX_TOLERANCE * diag)
    fail(`instanced and flat glTF bounding boxes differ by ${(boxError / diag).toExponential(2)} of the diagonal (> ${BBOX_TOLERANCE})`);
  // 7. one camera: glTF and X3D silhouettes of the flat files
  const s = difference(pics.gltf_flat.img, pics.x3d_flat.img, 256, BACKGROUND, BACKGROUND_TOLERANCE);
  summary.silhouette_mismatch = s.mask_mismatch_fraction;
  if (s.mask_mismatch_fraction > MAX_SILHOUETTE_MISMATCH)
    fail(`glTF and X3D silhouettes differ on ${(100 * s.mask_mismatch_fraction).toFixed(2)} % of the scene's pixels (> ${100 * MAX_SILHOUETTE_MISMATCH} %): not the same camera`);
  return summary;
}

async function main() {
  const o = parseArgs(process.argv.slice(2));
  const modules = process.env.TESSERA_NODE_MODULES || path.join(__dirname, '../../build-node/node_modules');
  const chromium = process.env.TESSERA_CHROMIUM || '/usr/bin/chromium';
  for (const m of ['three', 'x_ite', 'puppeteer-core'])
    if (!fs.existsSync(path.join(modules, m, 'package.json'))) usage(`${m} is not installed in ${modules}`);
  if (!fs.existsSync(chromium)) usage(`no browser at ${chromium}`);
  fs.mkdirSync(o.out, {recursive: true});
  const puppeteer = require(path.join(modules, 'puppeteer-core'));
  const roots = Object.assign(Object.create(null), {page: __dirname, three: path.join(modules, 'three'), x_ite: path.join(modules, 'x_ite', 'dist')});
  const caseRoots = Object.create(null); // /files/CASE/NAME: the directory of CASE
  const server = await startServer(parts => parts[0] === 'files' ? [caseRoots[parts[1]], parts.slice(2)]
                                                                 : [roots[parts[0]], parts.slice(1)]);
  const base = `http://127.0.0.1:${server.address().port}`;
  let browser;
  const t0 = Date.now();
  const verbose = msg => { if (process.env.TESSERA_RENDER_VERBOSE) console.log(`render: ${msg} after ${Date.now() - t0} ms`); };
  try {
    browser = await puppeteer.launch({
      executablePath: chromium, headless: 'new',
      // SwiftShader's software WebGL: there is no GPU here (docs/rendering.md)
      args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist',
             '--disable-gpu-vsync', '--disable-background-timer-throttling',
             '--disable-renderer-backgrounding', '--disable-backgrounding-occluded-windows', '--no-first-run', '--no-default-browser-check', '--disable-extensions',
             '--force-color-profile=srgb', `--window-size=${o.width},${o.height}`],
      defaultViewport: {width: o.width, height: o.height, deviceScaleFactor: 1},
      timeout: o.timeout * 1000,
    });
  } catch (e) {
    server.close();
    console.error(`render: cannot start ${chromium}: ${e.message.split('\n')[0]}`);
    process.exit(2);
  }
  verbose('browser started');
  const ctx = {browser, base, out: path.resolve(o.out), width: o.width, height: o.height, timeout: o.timeout, summary: {}, roots: caseRoots, pages: {}};
  try {
    for (const kind of ['gltf', 'x3d']) { ctx.pages[kind] = await openPage(browser, base, kind, o.timeout, o.width, o.height); verbose(`${kind} page open`); }
  } catch (e) {
    await browser.close();
    server.close();
    console.log(`render: FAILED: ${e.message}`);
    process.exit(1);
  }
  const failures = [];
  for (const c of o.cases) {
    let reason = null, summary = null;
    try { summary = await runCase(ctx, c); } catch (e) {
      if (!(e instanceof CaseFailure)) throw e;
      reason = e.message;
    }
    const expected = o.expect[c.name];
    ctx.summary[c.name] = {...(ctx.summary[c.name] || {}), ok: !reason, reason};
    if (expected === undefined) {
      if (reason) { failures.push(`${c.name}: ${reason}`); console.log(`render: ${c.name}: FAIL: ${reason}`); }
      else {
        const f = k => `${(100 * summary[k].differing_fraction).toFixed(3)} %`;
        const cov = Object.values(summary.pictures).map(p => (100 * p.coverage).toFixed(1)).join('/');
        console.log(`render: ${c.name}: ok: coverage ${cov} % (glTF scene/flat, X3D scene/flat), instanced vs flat differ on ${f('gltf_instanced_vs_flat')} (glTF), ${f('x3d_instanced_vs_flat')} (X3D), silhouettes ${(100 * summary.silhouette_mismatch).toFixed(2)} %`);
      }
    } else if (!reason) {
      failures.push(`${c.name}: passed, but it must fail with "${expected}"`);
      console.log(`render: ${c.name}: FAIL: passed, but it must fail with "${expected}"`);
    } else if (!expected.split('|').some(words => reason.includes(words))) {
      failures.push(`${c.name}: failed for another reason than "${expected}": ${reason}`);
      console.log(`render: ${c.name}: FAIL: failed for another reason than "${expected}": ${reason}`);
    } else console.log(`render: ${c.name}: failed as it must: ${reason}`);
  }
  verbose('pictures done');
  await browser.close();
  server.closeAllConnections();
  server.close();
  verbose('browser closed');
  fs.writeFileSync(path.join(ctx.out, 'render.json'), JSON.stringify({bounds: {BACKGROUND, BACKGROUND_TOLERANCE, MIN_COVERAGE,
    DARK_LUMA, MAX_DARK, PIXEL_THRESHOLD, MAX_DIFFERING, MAX_SILHOUETTE_MISMATCH, BBOX_TOLERANCE}, cases: ctx.summary}, null, 1));
  if (failures.length) { console.log(`render: FAILED: ${failures[0]}`); process.exit(1); }
  console.log(`render: ${o.cases.length} case(s) as expected; pictures in ${ctx.out}`);
  process.exit(0);
}

main().catch(e => { console.log(`render: FAILED: ${e && e.message ? e.message.split('\n')[0] : e}`); process.exit(1); });
