/* SPDX-License-Identifier: GPL-3.0-or-later */
// One glTF file drawn by three.js (GLTFLoader), as a person opening it in a three.js viewer would
// see it, from the camera given by tests/browser/render.js:
//   tesseraRender(url)           measure only: load, report the exact bounding box (every vertex
//                                under its world matrix) and the mesh figures, draw nothing;
//   tesseraRender(url, view)     also draw one frame from view = {width, height, background [r,g,b]
//                                0..255, fov_y (radians, vertical), position, right, up, back (the
//                                camera's axes in world coordinates), near, far}.
// Lights, so that files without materials or lights still show: a strong headlight (a directional
// light riding on the camera, intensity 1.5) and a weak ambient light (0.2), ACES tone mapping as
// three.js's viewers use. No environment map: glTF's default material is fully metallic
// (metallicFactor 1, roughnessFactor 1), which a uniform environment (RoomEnvironment) turns into
// flat white where only the silhouettes differ; under the headlight alone its specular lobe shades
// every face by its angle to the camera, which is what the instanced/flat comparison needs.
// Negative-determinant world matrices flip the front face (three.js applies the glTF rule itself);
// back faces are culled unless the material is doubleSided, so a copy written with the wrong
// winding shows its inside instead.
// The promise resolves to {ok, error, bbox: {min, max}, meshes, mirrored_meshes,
// triangles (in the file), drawn_triangles (renderer.info of the frame), renderer (GL renderer)}.
import * as THREE from 'three';
import {GLTFLoader} from 'three/addons/loaders/GLTFLoader.js';

function glRendererName(renderer) {
  const gl = renderer.getContext();
  const info = gl.getExtension('WEBGL_debug_renderer_info');
  return gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER);
}

// One renderer and camera rig for every file the page draws (SwiftShader compiles
// shaders slowly: the programs are reused from file to file).
let stage = null;
function makeStage(view) {
  const renderer = new THREE.WebGLRenderer({antialias: false, preserveDrawingBuffer: true});
  renderer.setPixelRatio(1);
  renderer.setSize(view.width, view.height);
  renderer.outputEncoding = THREE.sRGBEncoding;
  renderer.toneMapping = THREE.ACESFilmicToneMapping;
  document.body.appendChild(renderer.domElement);
  const camera = new THREE.PerspectiveCamera();
  const headlight = new THREE.DirectionalLight(0xffffff, 1.5);
  headlight.position.set(0, 0, 0);
  headlight.target.position.set(0, 0, -1);
  camera.add(headlight, headlight.target);
  return {renderer, camera, width: view.width, height: view.height};
}

// Loads url; without view only measures it, with view also draws it (the picture stays on the
// canvas until the next call).
async function render(url, view) {
  const gltf = await new GLTFLoader().loadAsync(url);
  const root = gltf.scene;
  root.updateMatrixWorld(true);
  const box = new THREE.Box3().setFromObject(root, true);
  let meshes = 0, mirrored = 0, triangles = 0;
  root.traverse(o => {
    if (!o.isMesh) return;
    meshes++;
    if (o.matrixWorld.determinant() < 0) mirrored++;
    const g = o.geometry;
    triangles += (g.index ? g.index.count : g.attributes.position.count) / 3;
  });
  const result = {ok: true, bbox: {min: box.min.toArray(), max: box.max.toArray()}, meshes, mirrored_meshes: mirrored, triangles};
  if (!view) return result;

  if (!stage) stage = makeStage(view);
  if (stage.width !== view.width || stage.height !== view.height) throw new Error('one viewport size per page');
  const {renderer, camera} = stage;
  const scene = new THREE.Scene();
  // the clear colour reaches the screen as given (render.js checks the corners of the picture)
  renderer.setClearColor(new THREE.Color().setRGB(...view.background.map(c => c / 255)), 1);
  scene.add(new THREE.AmbientLight(0xffffff, 0.2));
  scene.add(root);
  camera.fov = view.fov_y * 180 / Math.PI;
  camera.aspect = view.width / view.height;
  camera.near = view.near;
  camera.far = view.far;
  camera.updateProjectionMatrix();
  const basis = new THREE.Matrix4().makeBasis(new THREE.Vector3(...view.right), new THREE.Vector3(...view.up), new THREE.Vector3(...view.back));
  camera.quaternion.setFromRotationMatrix(basis);
  camera.position.set(...view.position);
  scene.add(camera);
  camera.updateMatrixWorld(true);
  renderer.render(scene, camera);
  result.drawn_triangles = renderer.info.render.triangles;
  result.renderer = glRendererName(renderer);
  await new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)));
  scene.remove(camera);
  return result;
}

// render.js calls this once per file; failures come back as {ok: false, error}.
window.tesseraRender = (url, view) => render(url, view).catch(e => {
  const error = `${url}: ${e && e.message ? e.message : e}`;
  console.error(`render_gltf: ${error}`);
  return {ok: false, error};
});
window.tesseraReady = true;
