/* SPDX-License-Identifier: GPL-3.0-or-later */
/* The 3D view of report.html (host/writers/report_html.c, docs/report.md), run after three.min.js.
 * Reads the JSON block #tessera-data: stored meshes (base64 little-endian float32 positions,
 * uint16/uint32 indices) and per-tile transforms, and draws every stored mesh once as a
 * THREE.InstancedMesh over its tiles. Above data.box_threshold input triangles only the tiles
 * nearest the camera (nearest first, up to that many triangles) get their mesh, the others a box
 * (the stored mesh's bounds under the tile's transform); the split follows the camera.
 * window.tessera exposes the state for the browser test (tests/browser/report_check.js). */
(function () {
  'use strict';
  const api = (window.tessera = { ready: false, errors: [], selected: -1 });
  window.addEventListener('error', (e) => api.errors.push(String(e.message || e)));
  const THREE = window.THREE;
  const canvas = document.getElementById('view-canvas');
  const dataNode = document.getElementById('tessera-data');
  if (!THREE || !canvas || !dataNode) return;
  const tStart = performance.now();
  const data = JSON.parse(dataNode.textContent);
  api.data = data;

  // ---- decoding -------------------------------------------------------------------------
  const littleEndian = new Uint8Array(new Uint16Array([1]).buffer)[0] === 1;
  function bytes(b64) {
    const bin = atob(b64);
    const u = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; ++i) u[i] = bin.charCodeAt(i);
    return u;
  }
  function typed(b64, Type) {
    const u = bytes(b64);
    if (littleEndian || Type.BYTES_PER_ELEMENT === 1) return new Type(u.buffer, 0, u.length / Type.BYTES_PER_ELEMENT);
    const dv = new DataView(u.buffer), out = new Type(u.length / Type.BYTES_PER_ELEMENT), w = Type.BYTES_PER_ELEMENT;
    for (let i = 0; i < out.length; ++i)
      out[i] = Type === Float32Array ? dv.getFloat32(i * w, true) : w === 4 ? dv.getUint32(i * w, true) : dv.getUint16(i * w, true);
    return out;
  }
  const nTiles = data.tiles.n;
  const tileMesh = typed(data.tiles.mesh, Uint32Array);
  const tileClass = typed(data.tiles.class, Uint32Array);
  const tileFlags = typed(data.tiles.flags, Uint8Array);
  const tileXf = typed(data.tiles.transform, Float32Array);
  const tileClassXf = typed(data.tiles.class_transform, Float32Array);
  api.decoded = { tileMesh, tileClass, tileFlags, tileXf };

  // patterns: for every tile the (pattern, instance) pairs holding it; the largest closed one
  const pats = data.patterns ? data.patterns.items : [];
  const tilePatterns = new Array(nTiles);
  const tileBestPattern = new Int32Array(nTiles).fill(-1);
  pats.forEach((p, pi) => {
    p.decoded = typed(p.members, Uint32Array);
    for (let r = 0; r < p.instances; ++r)
      for (let q = 0; q < p.tiles; ++q) {
        const k = p.decoded[r * p.tiles + q];
        (tilePatterns[k] = tilePatterns[k] || []).push([pi, r]);
        if (!p.closed) continue;
        const b = tileBestPattern[k];
        if (b < 0 || p.tiles > pats[b].tiles || (p.tiles === pats[b].tiles && p.frequency > pats[b].frequency)) tileBestPattern[k] = pi;
      }
  });
  const hier = data.hierarchy;
  const tileNode = hier ? typed(hier.tile_node, Uint32Array) : null;
  const tileDepth = hier ? typed(hier.tile_depth, Uint8Array) : null;

  const tDecoded = performance.now();

  // ---- colours ----------------------------------------------------------------------------
  function hashColour(i, sat, light) {
    const c = new THREE.Color();
    c.setHSL((i * 0.618033988749895 + 0.13) % 1, sat, light);
    return c;
  }
  const grey = new THREE.Color(0x8a8a8a);
  const levelPalette = [0x8a8a8a, 0x3c78d8, 0x3aa55b, 0xe69138, 0xcc4125, 0x8e44ad, 0x16a2a2, 0xc9a227].map((c) => new THREE.Color(c));
  const colourModes = {
    class: (k) => hashColour(tileClass[k], 0.6, 0.55),
    mesh: (k) => hashColour(tileMesh[k] + 7, 0.55, 0.55),
    pattern: (k) => (tileBestPattern[k] >= 0 ? hashColour(tileBestPattern[k] + 3, 0.7, 0.5) : grey),
    level: (k) => (tileDepth && tileDepth[k] !== 255 ? levelPalette[Math.min(tileDepth[k], levelPalette.length - 1)] : grey),
    mirrored: (k) => new THREE.Color(tileFlags[k] & 1 ? 0xd03c3c : 0x7f9fc4),
    // the triangles carry the colour (symmetryGeometry below); a mesh stored whole is plain
    symmetry: (k) => (data.meshes[tileMesh[k]].symmetry ? new THREE.Color(0xffffff) : new THREE.Color(0x6f7f95)),
  };
  let colourMode = 'class';

  // ---- the scene --------------------------------------------------------------------------
  const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  const background = new THREE.Color(0x20242b);
  renderer.setClearColor(background);
  const scene = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(45, 1, 0.01, 10);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x404048, 0.75));
  const headLight = new THREE.DirectionalLight(0xffffff, 0.55);
  camera.add(headLight);
  headLight.position.set(0.3, 0.6, 1);
  scene.add(camera);

  const tileMatrix = (k, out) =>
    out.set(tileXf[12 * k], tileXf[12 * k + 1], tileXf[12 * k + 2], tileXf[12 * k + 9],
            tileXf[12 * k + 3], tileXf[12 * k + 4], tileXf[12 * k + 5], tileXf[12 * k + 10],
            tileXf[12 * k + 6], tileXf[12 * k + 7], tileXf[12 * k + 8], tileXf[12 * k + 11], 0, 0, 0, 1);

  const material = new THREE.MeshPhongMaterial({ flatShading: true, side: THREE.DoubleSide, shininess: 12,
                                                 polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1 });
  const wireMaterial = new THREE.MeshBasicMaterial({ color: 0x101010, wireframe: true, transparent: true, opacity: 0.6 });
  const boxMaterial = new THREE.MeshLambertMaterial({ side: THREE.DoubleSide, transparent: true, opacity: 0.85 });

  const meshTiles = data.meshes.map(() => []);
  for (let k = 0; k < nTiles; ++k) meshTiles[tileMesh[k]].push(k);
  const geometries = data.meshes.map((m) => {
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(typed(m.positions, Float32Array), 3));
    g.setIndex(new THREE.BufferAttribute(typed(m.indices, m.index_bits === 32 ? Uint32Array : Uint16Array), 1));
    g.computeBoundingSphere();
    g.computeBoundingBox();
    return g;
  });
  // "symmetry part and its images": a stored mesh written as a part under K (thesis §5.1, §5.2)
  // coloured triangle by triangle: the part itself yellow, its image under each other element
  // of K a colour of its own, the fixed triangles grey (report.json meshes[].symmetry_part)
  const symmetryMaterial = new THREE.MeshPhongMaterial({ flatShading: true, side: THREE.DoubleSide, shininess: 12, vertexColors: true,
                                                         polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1 });
  const partColour = new THREE.Color(0xffd24d), fixedColour = new THREE.Color(0x9a9a9a);
  const symmetryGeometry = data.meshes.map((m, i) => {
    if (!m.symmetry) return null;
    const el = typed(m.symmetry.element_of, Uint16Array);
    const g = geometries[i].toNonIndexed();
    const col = new Float32Array(9 * el.length);
    for (let t = 0; t < el.length; ++t) {
      const c = el[t] === 0 ? partColour : el[t] === 0xffff ? fixedColour : hashColour(el[t] + 11, 0.55, 0.42);
      for (let v = 0; v < 3; ++v) col.set([c.r, c.g, c.b], 9 * t + 3 * v);
    }
    g.setAttribute('color', new THREE.BufferAttribute(col, 3));
    g.computeBoundingSphere();
    return g;
  });
  api.symmetryMeshes = symmetryGeometry.filter((g) => g).length;

  // instanced meshes (slots filled by layout()), the mirrored overlays, the boxes
  const drawn = data.meshes.map((m, i) => {
    const n = meshTiles[i].length;
    const im = new THREE.InstancedMesh(geometries[i], material, Math.max(n, 1));
    im.frustumCulled = false; // three r149 culls an InstancedMesh by its geometry at the origin
    im.count = 0;
    im.userData.slots = new Uint32Array(Math.max(n, 1));
    im.setColorAt(0, grey);
    scene.add(im);
    const mirrored = meshTiles[i].filter((k) => tileFlags[k] & 1).length;
    let wire = null;
    if (mirrored) {
      wire = new THREE.InstancedMesh(geometries[i], wireMaterial, mirrored);
      wire.frustumCulled = false;
      wire.count = 0;
      scene.add(wire);
    }
    return { im, wire };
  });
  const boxes = new THREE.InstancedMesh(new THREE.BoxGeometry(1, 1, 1), boxMaterial, Math.max(nTiles, 1));
  boxes.frustumCulled = false;
  boxes.count = 0;
  boxes.userData.slots = new Uint32Array(Math.max(nTiles, 1));
  boxes.setColorAt(0, grey);
  scene.add(boxes);

  // per tile: box matrix, world centre, radius (for the box rule and for framing)
  const boxMatrix = new Array(nTiles), tileCentre = new Float32Array(3 * nTiles), tileRadius = new Float32Array(nTiles);
  {
    const m4 = new THREE.Matrix4(), local = new THREE.Matrix4(), v = new THREE.Vector3();
    for (let k = 0; k < nTiles; ++k) {
      const b = data.meshes[tileMesh[k]];
      const size = [0, 1, 2].map((a) => Math.max(b.bmax[a] - b.bmin[a], 1e-6 * data.diagonal));
      const c = [0, 1, 2].map((a) => 0.5 * (b.bmax[a] + b.bmin[a]));
      tileMatrix(k, m4);
      local.makeScale(size[0], size[1], size[2]).setPosition(c[0], c[1], c[2]);
      boxMatrix[k] = m4.clone().multiply(local);
      v.set(c[0], c[1], c[2]).applyMatrix4(m4);
      tileCentre[3 * k] = v.x, tileCentre[3 * k + 1] = v.y, tileCentre[3 * k + 2] = v.z;
      tileRadius[k] = 0.5 * Math.hypot(size[0], size[1], size[2]);
    }
  }

  // per tile: world bounds of its drawn vertices (the section's range, the hull rule below)
  const tileMin = new Float64Array(3 * nTiles).fill(Infinity), tileMax = new Float64Array(3 * nTiles).fill(-Infinity);
  const sceneMin = [Infinity, Infinity, Infinity], sceneMax = [-Infinity, -Infinity, -Infinity];
  for (let k = 0; k < nTiles; ++k) {
    const p = geometries[tileMesh[k]].attributes.position.array, M = tileXf.subarray(12 * k, 12 * k + 12);
    for (let v = 0; v < p.length; v += 3)
      for (let a = 0; a < 3; ++a) {
        const w = M[3 * a] * p[v] + M[3 * a + 1] * p[v + 1] + M[3 * a + 2] * p[v + 2] + M[9 + a];
        if (w < tileMin[3 * k + a]) tileMin[3 * k + a] = w;
        if (w > tileMax[3 * k + a]) tileMax[3 * k + a] = w;
      }
    for (let a = 0; a < 3; ++a) {
      sceneMin[a] = Math.min(sceneMin[a], tileMin[3 * k + a]);
      sceneMax[a] = Math.max(sceneMax[a], tileMax[3 * k + a]);
    }
  }

  // which tiles get their mesh: all, unless the scene is above the box threshold (then the
  // nearest up to the threshold) or "boxes only" is ticked
  const showBoxes = document.getElementById('show-boxes');
  const markMirrored = document.getElementById('mark-mirrored');
  // ?box_threshold=N in the page's URL overrides the threshold the report was written with
  const urlThreshold = Number(new URLSearchParams(location.search).get('box_threshold'));
  if (urlThreshold > 0) data.box_threshold = urlThreshold;
  const large = data.input_triangles > data.box_threshold;
  let fullTile = new Uint8Array(nTiles);
  const hidden = new Uint8Array(nTiles); // tiles hidden by the user (by class or one by one)
  const showHidden = document.getElementById('show-hidden');
  function layout() {
    const full = (fullTile = new Uint8Array(nTiles));
    if (!showBoxes.checked) {
      if (!large) full.fill(1);
      else {
        const p = camera.position, order = new Array(nTiles), dist = new Float64Array(nTiles);
        for (let k = 0; k < nTiles; ++k) {
          order[k] = k;
          dist[k] = Math.max(0, Math.hypot(tileCentre[3 * k] - p.x, tileCentre[3 * k + 1] - p.y, tileCentre[3 * k + 2] - p.z) - tileRadius[k]);
        }
        order.sort((a, b) => dist[a] - dist[b] || a - b);
        let budget = data.box_threshold;
        for (const k of order) {
          if (hidden[k]) continue;
          const t = data.meshes[tileMesh[k]].triangles;
          if (t > budget) break;
          budget -= t;
          full[k] = 1;
        }
      }
    }
    const m4 = new THREE.Matrix4();
    let nb = 0;
    drawn.forEach((d, i) => {
      let n = 0, nw = 0;
      for (const k of meshTiles[i]) {
        if (!full[k] || hidden[k]) continue;
        tileMatrix(k, m4);
        d.im.setMatrixAt(n, m4);
        d.im.userData.slots[n++] = k;
        if (d.wire && tileFlags[k] & 1) d.wire.setMatrixAt(nw++, m4);
      }
      d.im.count = n;
      d.im.instanceMatrix.needsUpdate = true;
      if (d.wire) {
        d.wire.count = markMirrored.checked ? nw : 0;
        d.wire.instanceMatrix.needsUpdate = true;
      }
    });
    for (let k = 0; k < nTiles; ++k) {
      if (full[k] || hidden[k]) continue;
      boxes.setMatrixAt(nb, boxMatrix[k]);
      boxes.userData.slots[nb++] = k;
    }
    boxes.count = nb;
    boxes.instanceMatrix.needsUpdate = true;
    let nHidden = 0;
    for (let k = 0; k < nTiles; ++k) nHidden += hidden[k];
    api.fullTiles = nTiles - nb - nHidden;
    api.boxTiles = nb;
    api.hiddenTiles = nHidden;
    showHidden.disabled = nHidden === 0;
    showHidden.textContent = `show hidden (${nHidden})`;
    recolour();
  }
  function recolour() {
    const f = colourModes[colourMode];
    drawn.forEach((d, i) => { // the per-triangle colours of a symmetry part only in that mode
      const sym = colourMode === 'symmetry' && symmetryGeometry[i];
      d.im.geometry = sym ? symmetryGeometry[i] : geometries[i];
      d.im.material = sym ? symmetryMaterial : material;
    });
    const colourOf = (k) => (k === api.selected ? new THREE.Color(0xffe14d) : f(k));
    for (const d of drawn) {
      for (let s = 0; s < d.im.count; ++s) d.im.setColorAt(s, colourOf(d.im.userData.slots[s]));
      if (d.im.instanceColor) d.im.instanceColor.needsUpdate = true;
    }
    for (let s = 0; s < boxes.count; ++s) boxes.setColorAt(s, colourOf(boxes.userData.slots[s]));
    if (boxes.instanceColor) boxes.instanceColor.needsUpdate = true;
    requestRender();
  }

  // ---- the orbit camera (ours: three r149 ships OrbitControls only as an ES module) -----------
  const diag = data.diagonal > 0 ? data.diagonal : 1;
  const orbit = { target: new THREE.Vector3(0, 0, 0), radius: 1.15 * diag, theta: 0.75, phi: 1.05 };
  function placeCamera() {
    const o = orbit, s = Math.sin(o.phi);
    camera.position.set(o.target.x + o.radius * s * Math.sin(o.theta), o.target.y + o.radius * Math.cos(o.phi),
                        o.target.z + o.radius * s * Math.cos(o.theta));
    camera.up.set(0, 1, 0);
    camera.lookAt(o.target);
    camera.near = Math.max(o.radius * 1e-3, diag * 1e-6);
    camera.far = o.radius + 2 * diag;
    camera.updateProjectionMatrix();
    camera.updateMatrixWorld();
  }
  function resize() {
    const w = canvas.clientWidth || 900, h = canvas.clientHeight || 600;
    renderer.setSize(w, h, false);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
    requestRender();
  }
  let pending = false, relayout = false;
  function requestRender() {
    if (pending) return;
    pending = true;
    requestAnimationFrame(() => {
      pending = false;
      if (relayout && large) {
        relayout = false;
        layout();
      }
      renderer.render(scene, camera);
      api.frames = (api.frames || 0) + 1;
    });
  }
  function cameraMoved() {
    placeCamera();
    relayout = true;
    requestRender();
  }
  let drag = null;
  canvas.addEventListener('contextmenu', (e) => e.preventDefault());
  canvas.addEventListener('pointerdown', (e) => {
    drag = { x: e.clientX, y: e.clientY, moved: 0, pan: e.button === 2 || e.shiftKey };
    canvas.setPointerCapture(e.pointerId);
  });
  canvas.addEventListener('pointermove', (e) => {
    if (!drag) return;
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    drag.x = e.clientX, drag.y = e.clientY, drag.moved += Math.abs(dx) + Math.abs(dy);
    if (drag.moved < 4) return;
    if (drag.pan) {
      const scale = (2 * orbit.radius * Math.tan((camera.fov * Math.PI) / 360)) / canvas.clientHeight;
      const right = new THREE.Vector3().setFromMatrixColumn(camera.matrixWorld, 0);
      const up = new THREE.Vector3().setFromMatrixColumn(camera.matrixWorld, 1);
      orbit.target.addScaledVector(right, -dx * scale).addScaledVector(up, dy * scale);
    } else {
      orbit.theta -= dx * 0.008;
      orbit.phi = Math.min(Math.PI - 1e-3, Math.max(1e-3, orbit.phi - dy * 0.008));
    }
    cameraMoved();
  });
  canvas.addEventListener('pointerup', (e) => {
    if (drag && drag.moved < 4) pick(e.clientX, e.clientY);
    drag = null;
  });
  canvas.addEventListener('wheel', (e) => {
    e.preventDefault();
    orbit.radius = Math.min(50 * diag, Math.max(1e-5 * diag, orbit.radius * Math.exp(e.deltaY * 0.0015)));
    cameraMoved();
  }, { passive: false });

  // ---- picking and the panel --------------------------------------------------------------
  const raycaster = new THREE.Raycaster();
  function pick(clientX, clientY) {
    const r = canvas.getBoundingClientRect();
    const ndc = new THREE.Vector2(((clientX - r.left) / r.width) * 2 - 1, -((clientY - r.top) / r.height) * 2 + 1);
    raycaster.setFromCamera(ndc, camera);
    const targets = drawn.map((d) => d.im).filter((m) => m.count > 0);
    if (boxes.count) targets.push(boxes);
    // a hit on the cut-away side of the section plane is not seen: the first one beyond it is
    const hit = raycaster.intersectObjects(targets, false).find((h) => !sectionOn || sectionPlane.distanceToPoint(h.point) >= 0);
    select(hit ? hit.object.userData.slots[hit.instanceId] : -1);
  }
  const elementsGroup = new THREE.Group();
  scene.add(elementsGroup);
  const highlight = new THREE.Mesh(undefined, new THREE.MeshBasicMaterial({ color: 0xfff6c0, wireframe: true }));
  highlight.visible = false;
  highlight.matrixAutoUpdate = false;
  scene.add(highlight);
  const panel = document.getElementById('panel');
  const esc = (s) => String(s).replace(/[&<>"']/g, (c) => '&#' + c.charCodeAt(0) + ';');
  const fmt = (x) => (Math.abs(x) < 5e-13 ? '0' : Number(x).toPrecision(4));

  function classMatrix(k) {
    const a = tileClassXf.subarray(9 * k, 9 * k + 9);
    return new THREE.Matrix3().set(a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8]);
  }
  function drawElements(k) {
    elementsGroup.clear();
    const cls = data.classes[tileClass[k]];
    // the elements live about the tile's centroid (t), not its bounds' centre
    const c = new THREE.Vector3(tileXf[12 * k + 9], tileXf[12 * k + 10], tileXf[12 * k + 11]);
    const R = 1.3 * tileRadius[k], M = classMatrix(k);
    const foldColour = { 2: 0xe04040, 3: 0x40c040, 4: 0x4080ff, 5: 0xd040d0, 6: 0x40d0d0 };
    const axes = [];
    const addRod = (dir, colour, thickness, len) => {
      const g = new THREE.CylinderGeometry(thickness * R, thickness * R, 2 * len * R, 8);
      const m = new THREE.Mesh(g, new THREE.MeshBasicMaterial({ color: colour }));
      m.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), dir);
      m.position.copy(c);
      elementsGroup.add(m);
    };
    const addPlane = (normal, colour, opacity, disk) => {
      const g = disk ? new THREE.CircleGeometry(1.1 * R, 48) : new THREE.PlaneGeometry(2.2 * R, 2.2 * R);
      const m = new THREE.Mesh(g, new THREE.MeshBasicMaterial({ color: colour, transparent: true, opacity,
                                                                side: THREE.DoubleSide, depthWrite: false }));
      m.quaternion.setFromUnitVectors(new THREE.Vector3(0, 0, 1), normal);
      m.position.copy(c);
      elementsGroup.add(m);
    };
    for (const e of cls.elements) {
      const a = new THREE.Vector3(e.axis[0], e.axis[1], e.axis[2]).applyMatrix3(M).normalize();
      if (e.kind === 'rotation' || e.kind === 'rotoreflection') {
        const same = axes.find((x) => Math.abs(x.a.dot(a)) > 0.9999 && x.kind === e.kind);
        if (same) same.fold = Math.max(same.fold, e.fold);
        else axes.push({ a, fold: e.fold, kind: e.kind });
      } else if (e.kind === 'mirror') addPlane(a, 0x5aa0ff, 0.22, false);
      else if (e.kind === 'inversion') {
        const s = new THREE.Mesh(new THREE.SphereGeometry(0.05 * R, 12, 8), new THREE.MeshBasicMaterial({ color: 0xffffff }));
        s.position.copy(c);
        elementsGroup.add(s);
      } else if (e.kind === 'revolution') addRod(a, 0xffc000, 0.025, 1.3);
      else if (e.kind === 'mirror_pencil') {
        const u = new THREE.Vector3(1, 0, 0);
        if (Math.abs(u.dot(a)) > 0.9) u.set(0, 1, 0);
        u.cross(a).normalize();
        for (let i = 0; i < 3; ++i) addPlane(u.clone().applyAxisAngle(a, (i * Math.PI) / 3), 0x5aa0ff, 0.15, false);
      } else if (e.kind === 'half_turn_fan') addPlane(a, 0xe04040, 0.2, true);
      else if (e.kind === 'all_rotations') {
        const s = new THREE.Mesh(new THREE.SphereGeometry(R, 24, 12), new THREE.MeshBasicMaterial({ color: 0xffc000, wireframe: true }));
        s.position.copy(c);
        elementsGroup.add(s);
      }
    }
    for (const x of axes) addRod(x.a, x.kind === 'rotoreflection' ? 0xffffff : foldColour[x.fold] || 0xff9020, x.kind === 'rotoreflection' ? 0.006 : 0.012, 1.4);
  }

  function select(k) {
    api.selected = k;
    elementsGroup.clear();
    highlight.visible = false;
    if (k < 0 || k >= nTiles) {
      panel.innerHTML = '<p id="panel-none">No tile under the pointer. Click a tile to see its class, group, instances and patterns.</p>';
      recolour();
      return;
    }
    const ci = tileClass[k], cls = data.classes[ci], mi = tileMesh[k], mesh = data.meshes[mi];
    highlight.geometry = geometries[mi];
    tileMatrix(k, highlight.matrix);
    highlight.matrixWorldNeedsUpdate = true;
    highlight.visible = true;
    drawElements(k);
    let h = `<div id="panel-tile" data-tile="${k}" data-class="${ci}" data-mesh="${mi}" data-group="${esc(cls.group)}">`;
    h += `<h3>Tile ${k}${tileFlags[k] & 1 ? ' <span class="note">(mirrored)</span>' : ''}</h3><table>`;
    h += `<tr><td>class</td><td id="panel-class">${ci}</td></tr>`;
    h += `<tr><td>members</td><td>${cls.members} (representative: tile ${cls.rep})</td></tr>`;
    h += `<tr><td>stored mesh</td><td>${mi}: ${mesh.triangles} triangles, ${mesh.instances} instance(s)</td></tr>`;
    h += `<tr><td>group</td><td id="panel-group">${esc(cls.group)}, order ${cls.continuous ? '∞' : cls.order}</td></tr></table>`;
    h += `<p><button type="button" id="hide-tile" data-hide-tile="${k}">hide this tile</button> `;
    h += `<button type="button" id="hide-class" data-hide-class="${ci}">hide class ${ci} (${cls.members})</button></p>`;
    if (cls.elements.length) {
      h += '<h4>Elements (drawn as axes and planes)</h4><table>';
      cls.elements.slice(0, 48).forEach((e) => {
        const a = new THREE.Vector3(e.axis[0], e.axis[1], e.axis[2]).applyMatrix3(classMatrix(k)).normalize();
        const what = e.kind === 'rotation' || e.kind === 'rotoreflection' ? `${e.kind} ${e.power}/${e.fold}` : e.kind.replace(/_/g, ' ');
        h += `<tr><td>${esc(what)}</td><td>(${fmt(a.x)}, ${fmt(a.y)}, ${fmt(a.z)})</td><td>d_A ${fmt(e.d_A)}</td></tr>`;
      });
      const more = cls.elements.length - 48 + cls.elements_left_out;
      if (more > 0) h += `<tr><td colspan="3">… ${more} more</td></tr>`;
      h += '</table>';
    }
    const copies = [];
    for (let j = 0; j < nTiles && copies.length < 200; ++j) if (tileClass[j] === ci) copies.push(j);
    h += `<h4>Instances of class ${ci} (${cls.members})</h4><p>`;
    h += copies.map((j) => `<span class="tile-link" data-goto="${j}">${j}${tileFlags[j] & 1 ? 'ᴹ' : ''}</span>`).join(' ');
    if (cls.members > copies.length) h += ' …';
    h += '</p>';
    const tp = tilePatterns[k] || [];
    h += `<h4>Patterns (${data.patterns ? tp.length + ' instance(s) hold this tile' : 'not computed'})</h4>`;
    if (tp.length) {
      h += '<table>';
      tp.slice(0, 40).forEach(([pi, r]) => {
        const p = pats[pi];
        h += `<tr><td>pattern ${p.id}</td><td>${p.tiles} tiles, instance ${r} of ${p.instances}, frequency ${p.frequency}${p.closed ? ', closed' : ''}${p.maximal ? ', maximal' : ''}</td></tr>`;
      });
      if (tp.length > 40) h += `<tr><td colspan="2">… ${tp.length - 40} more</td></tr>`;
      h += '</table>';
    }
    if (hier && tileNode[k] !== 0xffffffff) {
      const n = hier.nodes[tileNode[k]];
      h += `<h4>Hierarchy</h4><p>drawn by node ${tileNode[k]}${n.pattern >= 0 ? ' (pattern ' + n.pattern + ')' : ' (the root)'}, ${tileDepth[k]} arc(s) below the root; the node has ${n.paths} instance(s) in the scene</p>`;
    }
    h += '</div>';
    panel.innerHTML = h;
    recolour();
  }
  panel.addEventListener('click', (e) => {
    const attr = (name) => (e.target.getAttribute ? e.target.getAttribute(name) : null);
    const g = attr('data-goto'), ht = attr('data-hide-tile'), hc = attr('data-hide-class');
    if (g !== null && g !== undefined) select(Number(g));
    else if (ht !== null && ht !== undefined) hideTiles((k) => k === Number(ht));
    else if (hc !== null && hc !== undefined) hideTiles((k) => tileClass[k] === Number(hc));
  });

  // ---- controls ---------------------------------------------------------------------------
  const colourBy = document.getElementById('colour-by');
  if (!data.patterns) colourBy.querySelector('option[value="pattern"]').disabled = true;
  if (!hier) colourBy.querySelector('option[value="level"]').disabled = true;
  if (!api.symmetryMeshes) colourBy.querySelector('option[value="symmetry"]').disabled = true;
  colourBy.addEventListener('change', () => {
    colourMode = colourModes[colourBy.value] ? colourBy.value : 'class';
    recolour();
  });
  markMirrored.addEventListener('change', layout);
  showBoxes.addEventListener('change', layout);
  window.addEventListener('resize', resize);

  // ---- the section plane and hiding: the inside of closed scenes (rooms, buildings, plants) ----
  // The plane keeps the side below position along the axis (or above it, "flip"); position runs
  // over the scene's bounds. The renderer clips every material by it, and picking skips hits on
  // the cut-away side.
  const sectionAxis = document.getElementById('section-axis'), sectionPos = document.getElementById('section-pos');
  const sectionFlip = document.getElementById('section-flip');
  const sectionPlane = new THREE.Plane(new THREE.Vector3(0, -1, 0), 0);
  let sectionOn = false;
  function applySection() {
    const a = ['x', 'y', 'z'].indexOf(sectionAxis.value);
    sectionOn = a >= 0;
    sectionPos.disabled = sectionFlip.disabled = !sectionOn;
    if (sectionOn) {
      const f = Number(sectionPos.value) / Number(sectionPos.max);
      const at = sceneMin[a] + f * (sceneMax[a] - sceneMin[a]), n = new THREE.Vector3();
      n.setComponent(a, sectionFlip.checked ? 1 : -1);
      sectionPlane.set(n, sectionFlip.checked ? -at : at);
    }
    renderer.clippingPlanes = sectionOn ? [sectionPlane] : [];
    api.section = sectionOn ? { axis: a, normal: sectionPlane.normal.toArray(), constant: sectionPlane.constant } : null;
    requestRender();
  }
  sectionAxis.addEventListener('change', applySection);
  sectionPos.addEventListener('input', applySection);
  sectionFlip.addEventListener('change', applySection);
  function hideTiles(which) {
    for (let k = 0; k < nTiles; ++k) if (which(k)) hidden[k] = 1;
    if (api.selected >= 0 && hidden[api.selected]) select(-1);
    layout();
  }
  showHidden.addEventListener('click', () => {
    hidden.fill(0);
    layout();
  });
  api.hideTiles = (list) => hideTiles((k) => list.includes(k));
  api.isHidden = (k) => hidden[k] === 1;

  // A closed scene shows its outer hull only. A hull tile's bounds span at least 90% of the
  // scene's along two axes (a wall, a floor, a ceiling, a whole box). When the default view's rays
  // mostly meet hull tiles and other tiles exist, the view starts cut: a section on the up axis
  // (y) just above the other tiles (the contents), the camera framed on them from above.
  function autoSection() {
    const span = [0, 1, 2].map((a) => Math.max(sceneMax[a] - sceneMin[a], 1e-12 * diag));
    const hull = new Uint8Array(nTiles), cMin = [Infinity, Infinity, Infinity], cMax = [-Infinity, -Infinity, -Infinity];
    let nContents = 0;
    for (let k = 0; k < nTiles; ++k) {
      let wide = 0;
      for (let a = 0; a < 3; ++a) wide += tileMax[3 * k + a] - tileMin[3 * k + a] >= 0.9 * span[a];
      hull[k] = wide >= 2;
      if (hull[k]) continue;
      ++nContents;
      for (let a = 0; a < 3; ++a) cMin[a] = Math.min(cMin[a], tileMin[3 * k + a]), cMax[a] = Math.max(cMax[a], tileMax[3 * k + a]);
    }
    let rays = 0, onHull = 0;
    if (nContents) {
      const targets = drawn.map((d) => d.im).filter((m) => m.count > 0);
      if (boxes.count) targets.push(boxes);
      for (let i = 0; i < 6; ++i)
        for (let j = 0; j < 5; ++j) {
          raycaster.setFromCamera(new THREE.Vector2(-0.75 + 0.3 * i, -0.6 + 0.3 * j), camera);
          const h = raycaster.intersectObjects(targets, false)[0];
          if (!h) continue;
          ++rays;
          onHull += hull[h.object.userData.slots[h.instanceId]];
        }
    }
    api.hull = { tiles: Array.from(hull.keys()).filter((k) => hull[k]), rays, on_hull: onHull, cut: false };
    if (!rays || onHull < 0.75 * rays) return;
    const top = Math.min(cMax[1] + 0.02 * span[1], sceneMax[1] - 0.01 * span[1]);
    sectionAxis.value = 'y';
    sectionFlip.checked = false;
    sectionPos.value = String(Math.round((Number(sectionPos.max) * (top - sceneMin[1])) / span[1]));
    applySection();
    // aimed at an object, not at the floor between objects: the largest contents tile whose centre
    // lies within a quarter of the contents' diagonal from their centre (else the nearest one)
    const cDiag = Math.max(Math.hypot(cMax[0] - cMin[0], cMax[1] - cMin[1], cMax[2] - cMin[2]), 1e-5 * diag);
    const cc = [0, 1, 2].map((a) => 0.5 * (cMin[a] + cMax[a]));
    let aim = -1, aimNear = -1, bestR = -1, bestD = Infinity;
    for (let k = 0; k < nTiles; ++k) {
      if (hull[k]) continue;
      const c = [0, 1, 2].map((a) => 0.5 * (tileMin[3 * k + a] + tileMax[3 * k + a]));
      const d = Math.hypot(c[0] - cc[0], c[1] - cc[1], c[2] - cc[2]);
      if (d < bestD) bestD = d, aimNear = k;
      if (d <= 0.25 * cDiag && tileRadius[k] > bestR) bestR = tileRadius[k], aim = k;
    }
    if (aim < 0) aim = aimNear;
    orbit.target.set(...[0, 1, 2].map((a) => 0.5 * (tileMin[3 * aim + a] + tileMax[3 * aim + a])));
    orbit.radius = 1.15 * cDiag;
    orbit.phi = 0.55;
    cameraMoved();
    api.hull.cut = true;
    api.hull.aim = aim;
  }

  api.camera = () => {
    const r = canvas.getBoundingClientRect();
    const c = document.getElementById('view-controls').getBoundingClientRect();
    return { position: camera.position.toArray(), target: orbit.target.toArray(), up: [0, 1, 0], fov: camera.fov,
             left: r.left, top: r.top, width: r.width, height: r.height,
             controls: { left: c.left, top: c.top, right: c.right, bottom: c.bottom } };
  };
  // double click: centre the orbit on the tile under the pointer (the selection) and zoom to it
  function frame(k) {
    if (k < 0 || k >= nTiles) return;
    orbit.target.set(tileCentre[3 * k], tileCentre[3 * k + 1], tileCentre[3 * k + 2]);
    orbit.radius = Math.max(6 * tileRadius[k], 1e-5 * diag);
    cameraMoved();
  }
  canvas.addEventListener('dblclick', () => frame(api.selected));
  api.frame = frame;
  api.select = select;
  api.isFull = (k) => fullTile[k] === 1;
  api.large = large;
  api.setColour = (mode) => { colourBy.value = mode; colourBy.dispatchEvent(new Event('change')); };
  api.render = () => renderer.render(scene, camera);

  placeCamera();
  resize();
  layout();
  applySection();
  autoSection();
  const tBuilt = performance.now();
  renderer.render(scene, camera);
  renderer.getContext().finish();
  const tRendered = performance.now();
  // where the load time goes: JSON + base64 of tiles and patterns, meshes and layout, first frame
  api.timings = { since_navigation_ms: tRendered, decode_ms: tDecoded - tStart, build_ms: tBuilt - tDecoded,
                  first_frame_ms: tRendered - tBuilt };
  api.frames = 1;
  api.ready = true;
})();
