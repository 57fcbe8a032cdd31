/* SPDX-License-Identifier: GPL-3.0-or-later */
// One X3D file drawn by X_ITE, from the camera given by tests/browser/render.js:
//   tesseraRender(url, view)   view = {width, height, background [r,g,b] 0..255, fov_y (radians;
//                         X3D's fieldOfView is the angle of the smaller side, here the height),
//                         position, orientation (axis-angle [x, y, z, a]), near, far}.
// The page adds its own bindable nodes to the loaded scene and binds them, so that they win over
// whatever the file holds (a file's own Viewpoint or NavigationInfo is pushed down the binding
// stack, not edited): a Background of the given colour, a NavigationInfo with the headlight on,
// no navigation and teleport transitions (X_ITE animates a rebinding for 1 s otherwise), and a
// Viewpoint with explicit near and far distances (X3D 4 fields that X_ITE reads) so that the
// clipping planes do not depend on the avatar size. X3D's rules then apply unchanged: a Shape
// without Material is unlit white, solid='false' draws both sides.
// It also walks the scene graph as X_ITE parsed it (every USE counted again) and reports the
// shapes and triangles reached and how many shapes sit under a negative-determinant transform.
// The promise resolves to {ok, error, shapes, triangles, mirrored_shapes,
// viewpoint_bound, renderer}.
'use strict';

function scaleDeterminantSign(transform) {
  const s = transform.scale;
  return Math.sign(s.x * s.y * s.z) || 1;
}

function geometryTriangles(geometry) {
  if (!geometry) return 0;
  switch (geometry.getNodeTypeName()) {
    case 'IndexedTriangleSet': return Math.floor(geometry.index.length / 3);
    case 'TriangleSet': return geometry.coord ? Math.floor(geometry.coord.point.length / 3) : 0;
    case 'IndexedFaceSet': {
      let n = 0, run = 0;
      for (const i of geometry.coordIndex) {
        if (i < 0) { if (run >= 3) n += run - 2; run = 0; } else run++;
      }
      if (run >= 3) n += run - 2;
      return n;
    }
    default: return 0;
  }
}

// Depth-first walk through the grouping nodes the writers use (and the common others).
function walk(nodes, sign, figures, depth) {
  if (depth > 64) throw new Error('scene graph deeper than 64 levels');
  for (const node of nodes) {
    if (!node) continue;
    const type = node.getNodeTypeName();
    if (type === 'Shape') {
      figures.shapes++;
      if (sign < 0) figures.mirrored_shapes++;
      figures.triangles += geometryTriangles(node.geometry);
    } else if (type === 'Transform') {
      walk(node.children, sign * scaleDeterminantSign(node), figures, depth + 1);
    } else if (['Group', 'StaticGroup', 'Collision', 'Anchor', 'Billboard'].includes(type)) {
      walk(node.children, sign, figures, depth + 1);
    }
  }
}

let canvas = null;
function makeCanvas(view) {
  // options as attributes before the element is connected: X_ITE reads them when it starts
  canvas = document.createElement('x3d-canvas');
  for (const [k, v] of [['splashScreen', 'false'], ['antialiased', 'false'], ['multisampling', '0'], ['contextMenu', 'false'],
                        ['notifications', 'false'], ['timings', 'false'], ['contentScale', '1'], ['cache', 'false']])
    canvas.setAttribute(k, v);
  canvas.style.width = `${view.width}px`;
  canvas.style.height = `${view.height}px`;
  document.body.appendChild(canvas);
  canvas.width_ = view.width; canvas.height_ = view.height;
  return canvas;
}

async function render(url, view) {
  if (!canvas) makeCanvas(view);
  if (canvas.width_ !== view.width || canvas.height_ !== view.height) throw new Error('one viewport size per page');
  const browser = canvas.browser;
  browser.setBrowserOption('SplashScreen', false);
  await browser.loadURL(new X3D.MFString(url));
  const scene = browser.currentScene;
  if (!scene) throw new Error('X_ITE loaded no scene');
  const figures = {shapes: 0, triangles: 0, mirrored_shapes: 0};
  walk(scene.rootNodes, 1, figures, 0);

  const background = scene.createNode('Background');
  background.skyColor = new X3D.MFColor(new X3D.SFColor(...view.background.map(c => c / 255)));
  const nav = scene.createNode('NavigationInfo');
  nav.headlight = true;
  nav.type = new X3D.MFString('NONE');
  nav.transitionType = new X3D.MFString('TELEPORT');
  nav.transitionTime = 0;
  const vp = scene.createNode('Viewpoint');
  vp.description = 'tessera render test camera';
  vp.position = new X3D.SFVec3f(...view.position);
  vp.orientation = new X3D.SFRotation(...view.orientation);
  vp.fieldOfView = view.fov_y;
  vp.nearDistance = view.near;
  vp.farDistance = view.far;
  vp.jump = true;
  for (const n of [background, nav, vp]) scene.addRootNode(n);
  background.set_bind = true;
  nav.set_bind = true;
  vp.set_bind = true;
  for (let i = 0; i < 3; i++) await browser.nextFrame();
  const active = browser.activeViewpoint;
  figures.viewpoint_bound = !!active && active.description === vp.description;
  const gl = browser.getContext ? browser.getContext() : null;
  if (gl) {
    const info = gl.getExtension('WEBGL_debug_renderer_info');
    figures.renderer = gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER);
  }
  return {ok: true, ...figures};
}

// render.js calls this once per file; failures come back as {ok: false, error}.
window.tesseraRender = (url, view) => render(url, view).catch(e => {
  const error = `${url}: ${e && e.message ? e.message : e}`;
  console.error(`render_x3d: ${error}`);
  return {ok: false, error};
});
window.addEventListener('load', () => { window.tesseraReady = true; });
