// The page of `vfkit view`: draws the scene document of tools/view/scene.h with three.js.
// Lengths are metres in the robot's base frame (z up). The page's state, for tests and for a
// user's console, is window.vfkitView (see `state` below).
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { ConvexGeometry } from 'three/examples/jsm/geometries/ConvexGeometry.js';

const COLORS = {
  preferred: 0x2a9d8f,
  limit: 0xe63946,
  enforced: 0xf4a261,
  robot: 0x4a5568,
  joint: 0x1d3557,
  target: 0x6d597a,
  geometry: 0x111111,
  trajectory: 0x457b9d,
  failure: 0xc1121f,
};

const state = {
  ready: false,
  error: null,
  sample: 0,
  samples: 0,
  drawn: { robotLinks: 0, frames: 0, fixtures: {}, trajectoryPoints: 0, loci: 0 },
  setSample: null,
  play: null,
};
window.vfkitView = state;

function fail(message) {
  state.error = message;
  document.getElementById('error').textContent = message;
}

async function loadScene() {
  const inline = document.getElementById('vfkit-scene');
  if (inline) return JSON.parse(inline.textContent);
  const response = await fetch('scene.json');
  if (!response.ok) throw new Error(`scene.json: HTTP ${response.status}`);
  return response.json();
}

const v3 = (p) => new THREE.Vector3(p[0], p[1], p[2]);

// The base-frame point of error-space vertex `e` (scene.h: origin + sum_k e_k map_k).
function place(map, e) {
  const x = v3(map.origin);
  for (let k = 0; k < e.length; ++k) x.addScaledVector(v3(map.map[k]), e[k]);
  return x;
}

// The direction at angle-error `e`: the axis turned by the rotation vector rotation + map e.
function direction(map, e) {
  const w = v3(map.rotation);
  for (let k = 0; k < e.length; ++k) w.addScaledVector(v3(map.map[k]), e[k]);
  const angle = w.length();
  const d = v3(map.axis);
  if (angle > 0) d.applyAxisAngle(w.normalize(), angle);
  return d;
}

function material(color, opacity, wireframe = false) {
  return new THREE.MeshBasicMaterial({
    color, transparent: opacity < 1, opacity, wireframe, side: THREE.DoubleSide, depthWrite: opacity >= 1,
  });
}

function lineMaterial(color) {
  return new THREE.LineBasicMaterial({ color });
}

// A prism: the polygon `ring` (base-frame points) swept by +-half along `axis`.
function prism(ring, axis, half) {
  const points = [];
  for (const p of ring) {
    points.push(p.clone().addScaledVector(axis, half), p.clone().addScaledVector(axis, -half));
  }
  return new ConvexGeometry(points);
}

// A square patch of the plane through `centre` spanned by the unit vectors u and v.
function patch(centre, u, v, half) {
  const corners = [[-1, -1], [1, -1], [1, 1], [-1, 1]].map(([a, b]) =>
    centre.clone().addScaledVector(u, a * half).addScaledVector(v, b * half));
  const g = new THREE.BufferGeometry().setFromPoints([corners[0], corners[1], corners[2], corners[0], corners[2], corners[3]]);
  g.computeVertexNormals();
  return g;
}

// A cone from `apex` through the rim points.
function cone(apex, rim) {
  const points = [];
  for (let k = 0; k < rim.length; ++k) points.push(apex, rim[k], rim[(k + 1) % rim.length]);
  return new THREE.BufferGeometry().setFromPoints(points);
}

function main(scene) {
  const host = document.getElementById('view');
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio);
  renderer.setClearColor(0xf4f5f7);
  host.appendChild(renderer.domElement);
  const world = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(40, 1, 1e-4, 100);
  camera.up.set(0, 0, 1);
  const controls = new OrbitControls(camera, renderer.domElement);
  world.add(new THREE.AmbientLight(0xffffff, 0.7));
  const sun = new THREE.DirectionalLight(0xffffff, 0.8);
  sun.position.set(1, -1, 2);
  world.add(sun);

  const samples = scene.samples;
  state.samples = samples.length;

  // The scene's extent, from every link origin and trajectory point.
  const box = new THREE.Box3();
  for (const s of samples) for (const p of s.links || []) box.expandByPoint(v3(p));
  for (const path of scene.trajectory?.frames || []) for (const p of path) box.expandByPoint(v3(p));
  const size = Math.max(box.getSize(new THREE.Vector3()).length(), 1e-3);
  const centre = box.getCenter(new THREE.Vector3());
  camera.position.copy(centre).add(new THREE.Vector3(0.9, -1.4, 0.8).multiplyScalar(size));
  camera.near = size * 1e-4;
  camera.far = size * 100;
  camera.updateProjectionMatrix();
  controls.target.copy(centre);
  controls.update();

  // Points the camera at a box: the whole scene, or one fixture's surroundings.
  function frameBox(b) {
    const c = b.getCenter(new THREE.Vector3());
    const extent = Math.max(b.getSize(new THREE.Vector3()).length(), size * 1e-3);
    const offset = camera.position.clone().sub(controls.target).normalize().multiplyScalar(extent * 1.6);
    controls.target.copy(c);
    camera.position.copy(c).add(offset);
    controls.update();
  }

  // The base frame's x-y plane under the scene, in tenths of its extent.
  const grid = new THREE.GridHelper(size * 1.5, 15, 0xb0b7c3, 0xd5d9e0);
  grid.rotation.x = Math.PI / 2;
  grid.position.set(centre.x, centre.y, box.min.z);
  world.add(grid);
  world.add(new THREE.AxesHelper(size * 0.1));

  // Trajectory of every task frame over the run (red where the cycle failed).
  const trajectory = scene.trajectory;
  if (trajectory) {
    trajectory.frames.forEach((path) => {
      if (path.length < 2) return;
      const g = new THREE.BufferGeometry().setFromPoints(path.map(v3));
      const colors = [];
      const ok = new THREE.Color(COLORS.trajectory), bad = new THREE.Color(COLORS.failure);
      for (const status of trajectory.status) colors.push(...(status === 'ok' ? ok : bad).toArray());
      g.setAttribute('color', new THREE.Float32BufferAttribute(colors, 3));
      world.add(new THREE.Line(g, new THREE.LineBasicMaterial({ vertexColors: true })));
      state.drawn.trajectoryPoints += path.length;
    });
  }

  // Each fixture's geometry, traced where its error vanishes near q0 (scene.h): the curve,
  // the line, the shaft line through the port.
  state.drawn.geometry = 0;
  (scene.geometry || []).forEach((line) => {
    if (!line || line.length < 2) return;
    const g = new THREE.BufferGeometry().setFromPoints(line.map(v3));
    world.add(new THREE.Line(g, lineMaterial(COLORS.geometry)));
    state.drawn.geometry += 1;
  });

  // Each fixture's target locus: where its error is zero, over the samples (the curve, the
  // port, the plane's foot points).
  scene.fixtures.forEach((f, i) => {
    const points = [];
    for (const s of samples) {
      const m = s.fixtures?.[i];
      if (m && m.kind === 'length') points.push(v3(m.origin));
    }
    if (points.length >= 2) {
      world.add(new THREE.Line(new THREE.BufferGeometry().setFromPoints(points), lineMaterial(COLORS.target)));
      state.drawn.loci += 1;
    }
  });

  // Per-sample objects, rebuilt when the playhead moves.
  const live = new THREE.Group();
  world.add(live);
  const linkRadius = size * 0.003;
  const markerRadius = size * 0.004;

  function clear() {
    for (const child of [...live.children]) {
      live.remove(child);
      child.geometry?.dispose();
    }
  }

  function drawRobot(sample) {
    let links = 0;
    const pts = (sample.links || []).map(v3);
    // A segment from each link's origin to its parent's (the kinematic tree).
    const parents = scene.robot.parents || pts.map((_, k) => k - 1);
    for (let k = 1; k < pts.length; ++k) {
      if (parents[k] < 0) continue;
      const a = pts[parents[k]], b = pts[k];
      const length = a.distanceTo(b);
      if (length < 1e-9) continue;
      const g = new THREE.CylinderGeometry(linkRadius, linkRadius, length, 12);
      const mesh = new THREE.Mesh(g, new THREE.MeshLambertMaterial({ color: COLORS.robot }));
      mesh.position.copy(a).lerp(b, 0.5);
      mesh.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), b.clone().sub(a).normalize());
      live.add(mesh);
      links += 1;
    }
    // The URDF's visual geometry (scene.h: robot.visuals), placed by each link's pose;
    // translucent, so that the fixtures inside stay visible. Meshes are not drawn.
    let visuals = 0, meshes = 0;
    const rotations = sample.rotations || [];
    for (const v of scene.robot.visuals || []) {
      if (v.type === 'mesh') {
        meshes += 1;
        continue;
      }
      if (!pts[v.link] || !rotations[v.link]) continue;
      let g;
      if (v.type === 'box') g = new THREE.BoxGeometry(v.size[0], v.size[1], v.size[2]);
      else if (v.type === 'cylinder') g = new THREE.CylinderGeometry(v.size[0], v.size[0], v.size[1], 24).rotateX(Math.PI / 2);
      else if (v.type === 'sphere') g = new THREE.SphereGeometry(v.size[0], 24, 16);
      else continue;
      const colour = v.color ? new THREE.Color(v.color[0], v.color[1], v.color[2]) : new THREE.Color(0x9aa5b1);
      const mesh = new THREE.Mesh(g, new THREE.MeshLambertMaterial({ color: colour, transparent: true, opacity: 0.55, depthWrite: false }));
      const link = new THREE.Matrix4().compose(pts[v.link], new THREE.Quaternion(...rotations[v.link]), new THREE.Vector3(1, 1, 1));
      const local = new THREE.Matrix4().compose(v3(v.origin), new THREE.Quaternion(v.origin[3], v.origin[4], v.origin[5], v.origin[6]), new THREE.Vector3(1, 1, 1));
      mesh.applyMatrix4(link.multiply(local));
      live.add(mesh);
      visuals += 1;
    }
    state.drawn.visuals = visuals;
    state.drawn.meshesNotDrawn = meshes;
    for (const p of pts) {
      const joint = new THREE.Mesh(new THREE.SphereGeometry(linkRadius * 1.4, 12, 8),
        new THREE.MeshLambertMaterial({ color: COLORS.joint }));
      joint.position.copy(p);
      live.add(joint);
    }
    return links;
  }

  function drawFrames(sample) {
    let count = 0;
    for (const pose of sample.frames || []) {
      const axes = new THREE.AxesHelper(size * 0.04);
      const m = new THREE.Matrix4();
      const R = pose.slice(3);
      m.set(R[0], R[3], R[6], pose[0], R[1], R[4], R[7], pose[1], R[2], R[5], R[8], pose[2], 0, 0, 0, 1);
      axes.applyMatrix4(m);
      live.add(axes);
      count += 1;
    }
    return count;
  }

  // One region of fixture f (error-space vertices) drawn through the sample's map.
  function drawRegion(f, map, vertices, color, opacity, wireframe) {
    if (!vertices || vertices.length === 0) return false;
    const mat = material(color, opacity, wireframe);
    if (map.kind === 'angle') {
      if (f.dim !== 2) return false;
      const reach = size * 0.15;
      const apex = v3(map.origin);
      const rim = vertices.map((e) => apex.clone().addScaledVector(direction(map, e), reach));
      live.add(new THREE.Mesh(cone(apex, rim), mat));
      return true;
    }
    const half = Math.max(size * 0.03, 4 * (f.limit || 0));
    if (f.dim === 1) {
      const normal = v3(map.map[0]).normalize();
      const at = place(map, vertices[0]);
      live.add(new THREE.Mesh(patch(at, v3(map.null[0]), v3(map.null[1]), size * 0.15), mat));
      if (color === COLORS.limit) {  // the forbidden side: the error grows along map
        live.add(new THREE.ArrowHelper(normal, at, size * 0.06, COLORS.limit));
      }
      return true;
    }
    const ring = vertices.map((e) => place(map, e));
    if (f.dim === 2) {
      live.add(new THREE.Mesh(prism(ring, v3(map.null[0]).normalize(), half), mat));
      return true;
    }
    if (ring.length >= 4) {
      live.add(new THREE.Mesh(new ConvexGeometry(ring), mat));
      return true;
    }
    return false;
  }

  function drawFixtures(sample) {
    scene.fixtures.forEach((f, i) => {
      const drawn = { region: false, target: false };
      const map = sample.fixtures?.[i];
      if (f.constrained && map) {
        const r = f.regions;
        drawn.region = drawRegion(f, map, r.limit, COLORS.limit, 0.2, false);
        drawRegion(f, map, r.preferred, COLORS.preferred, 0.25, false);
        drawRegion(f, map, r.enforced_limit, COLORS.enforced, 1, true);
        const marker = new THREE.Mesh(new THREE.SphereGeometry(markerRadius, 12, 8),
          new THREE.MeshLambertMaterial({ color: COLORS.target }));
        marker.position.copy(v3(map.origin));
        live.add(marker);
        drawn.target = true;
      }
      state.drawn.fixtures[f.name] = drawn;
    });
  }

  const fmt = (x, unit) => (x === null || x === undefined ? '-' :
    unit === 'rad' ? `${(x * 180 / Math.PI).toFixed(3)} deg` : `${(x * 1e3).toFixed(4)} mm`);

  function describe(sample) {
    const table = document.getElementById('fixtures');
    const rows = ['<tr><th>fixture</th><th>form</th><th>error</th><th>slack</th><th>limit</th></tr>'];
    scene.fixtures.forEach((f, i) => {
      if (!f.constrained) return;
      const m = sample.fixtures?.[i];
      const unit = f.unit;
      const form = `${f.form}${f.hyperplanes ? ` N=${f.hyperplanes}` : ''}${f.soft ? ', soft' : ''}`;
      rows.push(`<tr><td>${f.name} (${f.primitive})</td><td>${form}</td>` +
        `<td class="num">${fmt(m?.error, unit)}</td><td class="num">${fmt(m?.slack, unit)}</td>` +
        `<td class="num">${fmt(f.limit, unit)}</td></tr>`);
    });
    table.innerHTML = rows.join('');
    const status = document.getElementById('status');
    status.textContent = sample.status;
    status.className = sample.status === 'ok' || sample.status === 'q0' ? '' : 'bad';
    document.getElementById('clock').textContent = `t = ${Number(sample.t).toFixed(3)} s (cycle ${sample.cycle})`;
  }

  function setSample(index) {
    const k = Math.max(0, Math.min(samples.length - 1, index | 0));
    state.sample = k;
    clear();
    const sample = samples[k];
    state.drawn.robotLinks = drawRobot(sample);
    state.drawn.frames = drawFrames(sample);
    drawFixtures(sample);
    describe(sample);
    document.getElementById('scrub').value = String(k);
  }
  state.setSample = setSample;

  // The focus menu: the whole scene, or a constrained fixture (its targets and frame origin
  // over the samples, with a margin of a few limits).
  const focus = document.getElementById('focus');
  function fixtureBox(i) {
    const f = scene.fixtures[i];
    const b = new THREE.Box3();
    for (const s of samples) {
      const m = s.fixtures?.[i];
      if (!m) continue;
      b.expandByPoint(v3(m.origin));
    }
    if (b.isEmpty()) return null;
    const margin = f.unit === "rad" ? size * 0.1 : Math.max(2 * (f.limit || 0), size * 0.01);
    return b.expandByScalar(margin);
  }
  scene.fixtures.forEach((f, i) => {
    if (!f.constrained) return;
    const option = document.createElement('option');
    option.value = String(i);
    option.textContent = `${f.name} (${f.primitive})`;
    focus.appendChild(option);
  });
  focus.addEventListener('change', () => {
    const b = focus.value === 'all' ? box.clone() : fixtureBox(Number(focus.value));
    if (b) frameBox(b);
  });
  state.focus = (name) => {
    const i = scene.fixtures.findIndex((f) => f.name === name);
    focus.value = i >= 0 ? String(i) : 'all';
    focus.dispatchEvent(new Event('change'));
  };

  document.getElementById('title').textContent = scene.name || 'vfkit view';
  document.getElementById('description').textContent = scene.description || '';
  const scrub = document.getElementById('scrub');
  scrub.max = String(samples.length - 1);
  scrub.addEventListener('input', () => {
    setSample(Number(scrub.value));
    state.live.following = state.sample === samples.length - 1;
  });
  let playing = false;
  const play = document.getElementById('play');
  state.play = (on) => {
    playing = on && samples.length > 1;
    play.textContent = playing ? 'pause' : 'play';
  };
  play.addEventListener('click', () => state.play(!playing));
  let last = 0;

  function resize() {
    const w = host.clientWidth, h = host.clientHeight;
    renderer.setSize(w, h, false);
    renderer.domElement.style.width = `${w}px`;
    renderer.domElement.style.height = `${h}px`;
    camera.aspect = w / Math.max(h, 1);
    camera.updateProjectionMatrix();
  }
  window.addEventListener('resize', resize);
  resize();
  setSample(0);

  // Live: with `vfkit serve --view`, the latest command's sample every 100 ms, appended to the
  // timeline (the last 2000), which follows the session unless scrubbed back; the trail is
  // each frame's path over them.
  state.live = { on: Boolean(scene.live), received: 0, errors: 0, following: true };
  const trail = new THREE.Group();
  world.add(trail);
  function drawTrail() {
    for (const child of [...trail.children]) {
      trail.remove(child);
      child.geometry?.dispose();
    }
    const live = samples.filter((x) => x.frames && x.cycle > 0);
    if (live.length < 2) return;
    scene.frames.forEach((_, k) => {
      const g = new THREE.BufferGeometry().setFromPoints(live.map((x) => v3(x.frames[k])));
      trail.add(new THREE.Line(g, lineMaterial(COLORS.trajectory)));
    });
    state.drawn.trajectoryPoints = live.length * scene.frames.length;
  }
  let lastCycle = 0;
  async function poll() {
    try {
      const response = await fetch('live.json', { cache: 'no-store' });
      const sample = await response.json();
      if (sample.cycle > 0 && sample.cycle !== lastCycle) {
        lastCycle = sample.cycle;
        samples.push(sample);
        if (samples.length > 2000) samples.shift();
        state.samples = samples.length;
        state.live.received += 1;
        state.lastSample = sample;
        scrub.max = String(samples.length - 1);
        drawTrail();
        if (state.live.following) setSample(samples.length - 1);
      }
    } catch (e) {
      state.live.errors += 1;
    }
    setTimeout(poll, 100);
  }
  if (state.live.on) poll();

  function frame(time) {
    // Playback: the whole run in about 10 s, whatever its length.
    if (playing && time - last > 10000 / samples.length) {
      last = time;
      if (state.sample + 1 >= samples.length) state.play(false);
      else setSample(state.sample + 1);
    }
    controls.update();
    renderer.render(world, camera);
    state.frames = (state.frames || 0) + 1;
    requestAnimationFrame(frame);
  }
  requestAnimationFrame(frame);
  state.ready = true;
}

loadScene().then(main).catch((e) => fail(String(e && e.stack ? e.stack : e)));
