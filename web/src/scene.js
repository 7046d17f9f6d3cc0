// The 3D animation of one recorded run of the pneumatic-muscle wrist.
//
// Every point drawn here was computed by the model's own kinematics in Rust
// (tools/src/animation.rs: the attachment points, the joint centre and the rotation
// R = Rx(phi1) Ry(phi2) of src/physics/kinematics.rs) and is read from the JSON block
// `scene-data` of the page. This script only places meshes at those points, interpolating
// linearly between two recorded frames; it knows no geometry of its own.
//
// The page's coordinate system is the model's base frame (system 1): z up, metres.
//
// For scripted use (the browser test and the GIF maker) the page exposes
// `window.animation = { ready, webgl, start, duration, seek(t), play(), pause(), plateCorners() }`;
// `seek` draws the frame at time t synchronously. Without WebGL the view is replaced by a
// message (#no-webgl) and the panel still plays the numbers.

import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

const data = JSON.parse(document.getElementById('scene-data').textContent);
const frameCount = data.t.length;

const viewport = document.getElementById('viewport');

/** Whether the browser gives a WebGL context (a probe canvas, so that a browser without WebGL
 * meets no failing renderer and logs no error). */
function webglAvailable() {
  try {
    const probe = document.createElement('canvas');
    return Boolean(probe.getContext('webgl2') || probe.getContext('webgl'));
  } catch (e) {
    return false;
  }
}

/** The 3D view's replacement without WebGL: what is missing and what to do. The panel (time
 * slider, angles, pressures) works without it. */
function showWebglMissing(detail) {
  const box = document.getElementById('no-webgl');
  box.hidden = false;
  if (detail) box.querySelector('.detail').textContent = detail;
}

let renderer = null;
if (webglAvailable()) {
  try {
    renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  } catch (e) {
    showWebglMissing(`(The browser refused the WebGL context: ${e.message})`);
  }
} else {
  showWebglMissing('');
}
if (renderer) {
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  viewport.appendChild(renderer.domElement);
}

const scene = new THREE.Scene();
scene.background = new THREE.Color(0xf4f5f7);
scene.add(new THREE.HemisphereLight(0xffffff, 0x8890a0, 2.2));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.set(0.4, -0.6, 1.0);
scene.add(sun);

const centre = new THREE.Vector3(...data.joint_centre);
const camera = new THREE.PerspectiveCamera(35, 1, 0.01, 10);
camera.up.set(0, 0, 1);
camera.position.set(0.38, -0.53, 0.44);
if (renderer) {
  const controls = new OrbitControls(camera, renderer.domElement);
  controls.target.set(centre.x, centre.y, 0.68 * centre.z);
  controls.update();
  controls.addEventListener('change', () => draw());
} else {
  camera.lookAt(centre.x, centre.y, 0.68 * centre.z);
}

// Scratch vectors, reused every frame.
const va = new THREE.Vector3();
const vb = new THREE.Vector3();
const axisY = new THREE.Vector3(0, 1, 0);

/** Puts a unit cylinder (along y, height 1) between points a and b with radius r. */
function placeBetween(mesh, a, b, r) {
  const d = vb.copy(b).sub(a);
  const length = d.length();
  mesh.position.copy(a).addScaledVector(d, 0.5);
  mesh.quaternion.setFromUnitVectors(axisY, d.divideScalar(length));
  mesh.scale.set(r, length, r);
}

// ---- Fixed parts: base plate, the post of the universal joint, the base points. ----
const steel = new THREE.MeshStandardMaterial({ color: 0x9aa3ad, metalness: 0.3, roughness: 0.5 });
const dark = new THREE.MeshStandardMaterial({ color: 0x4a515a, metalness: 0.3, roughness: 0.6 });
const base = new THREE.Mesh(new THREE.CylinderGeometry(data.base_radius, data.base_radius, 0.008, 48), steel);
base.rotation.x = Math.PI / 2;
base.position.set(0, 0, -0.004);
scene.add(base);
const post = new THREE.Mesh(new THREE.CylinderGeometry(0.006, 0.006, 1, 16), dark);
placeBetween(post, new THREE.Vector3(0, 0, 0), centre, 1);
scene.add(post);
const joint = new THREE.Mesh(new THREE.SphereGeometry(0.011, 24, 16), dark);
joint.position.copy(centre);
scene.add(joint);
const ball = new THREE.SphereGeometry(1, 16, 12);
for (let i = 0; i < 3; i++) {
  const a = new THREE.Mesh(ball, dark);
  a.scale.setScalar(0.005);
  a.position.set(...data.base.slice(3 * i, 3 * i + 3));
  scene.add(a);
}
const grid = new THREE.GridHelper(0.4, 8, 0xc8ccd2, 0xdde0e4);
grid.rotation.x = Math.PI / 2;
grid.position.z = -0.0085;
scene.add(grid);

// ---- Moving parts. ----
function trianglePlate(material) {
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(9), 3));
  geometry.setIndex([0, 1, 2]);
  const mesh = new THREE.Mesh(geometry, material);
  const edges = new THREE.LineLoop(geometry, new THREE.LineBasicMaterial({ color: 0x27303a }));
  const group = new THREE.Group();
  group.add(mesh, edges);
  scene.add(group);
  return { geometry, group };
}
const plate = trianglePlate(
  new THREE.MeshStandardMaterial({ color: 0x5f86a8, side: THREE.DoubleSide, metalness: 0.1, roughness: 0.6 }),
);
const reference = data.ref_top
  ? trianglePlate(
      new THREE.MeshBasicMaterial({ color: 0x9b40c0, side: THREE.DoubleSide, transparent: true, opacity: 0.3, depthWrite: false }),
    )
  : null;
const needle = new THREE.Mesh(new THREE.CylinderGeometry(1, 1, 1, 12), dark);
scene.add(needle);
const topBalls = [0, 1, 2].map(() => {
  const m = new THREE.Mesh(ball, dark);
  m.scale.setScalar(0.005);
  scene.add(m);
  return m;
});

const tube = new THREE.CylinderGeometry(1, 1, 1, 24);
const muscles = [0, 1, 2].map(() => {
  const m = new THREE.Mesh(tube, new THREE.MeshStandardMaterial({ color: 0x888888, roughness: 0.45 }));
  scene.add(m);
  return m;
});
const sensorColours = [0x22a04b, 0x7a4a12];
const sensors = [0, 1].map((j) => {
  const material = new THREE.MeshStandardMaterial({ color: sensorColours[j], roughness: 0.4 });
  const rod = new THREE.Mesh(tube, material);
  const foot = new THREE.Mesh(ball, material);
  foot.scale.setScalar(0.004);
  foot.position.set(...data.sensor_base.slice(3 * j, 3 * j + 3));
  const head = new THREE.Mesh(ball, material);
  head.scale.setScalar(0.004);
  scene.add(rod, foot, head);
  return { rod, head };
});

/** Component k of the `stride`-vector of `array` at time t, linearly between frames. */
let frameIndex = 0;
let frameWeight = 0;
function locate(t) {
  const times = data.t;
  if (t <= times[0]) {
    frameIndex = 0;
    frameWeight = 0;
    return;
  }
  if (t >= times[frameCount - 1]) {
    frameIndex = frameCount - 1;
    frameWeight = 0;
    return;
  }
  let lo = 0;
  let hi = frameCount - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (times[mid] <= t) lo = mid;
    else hi = mid;
  }
  frameIndex = lo;
  frameWeight = (t - times[lo]) / (times[hi] - times[lo]);
}
function value(array, stride, k) {
  const i = frameIndex;
  const x0 = array[i * stride + k];
  if (frameWeight === 0) return x0;
  return x0 + frameWeight * (array[(i + 1) * stride + k] - x0);
}
function point(array, stride, p, out) {
  return out.set(value(array, stride, 3 * p), value(array, stride, 3 * p + 1), value(array, stride, 3 * p + 2));
}

function setPlate(target, array) {
  const position = target.geometry.getAttribute('position');
  for (let p = 0; p < 3; p++) {
    point(array, 9, p, va);
    position.setXYZ(p, va.x, va.y, va.z);
  }
  position.needsUpdate = true;
  target.geometry.computeVertexNormals();
  target.geometry.computeBoundingSphere();
}

// The pressure colour ramp: matplotlib's "plasma" (perceptually uniform, no grey midpoint),
// dark blue at the scale's low end through purple and orange to yellow at its high end.
const ramp = [0x0d0887, 0x7e03a8, 0xcc4778, 0xf89540, 0xf0f921].map((c) => new THREE.Color(c));
function pressureColour(share, out) {
  const x = share * (ramp.length - 1);
  const k = Math.min(Math.floor(x), ramp.length - 2);
  return out.lerpColors(ramp[k], ramp[k + 1], x - k);
}
const readout = document.getElementById('readout');
const deg = 180 / Math.PI;

function show(t) {
  locate(t);
  setPlate(plate, data.top);
  if (reference) setPlate(reference, data.ref_top);
  for (let i = 0; i < 3; i++) {
    const a = new THREE.Vector3(...data.base.slice(3 * i, 3 * i + 3));
    const d = point(data.top, 9, i, new THREE.Vector3());
    topBalls[i].position.copy(d);
    // Thicker as the muscle contracts (a braided muscle widens as it shortens).
    const contraction = Math.max(0, value(data.contraction, 3, i));
    placeBetween(muscles[i], a, d, data.muscle_radius * (1 + 3 * contraction));
    if (data.pressure_bar) {
      const [low, high] = data.pressure_range_bar;
      const share = Math.min(1, Math.max(0, (value(data.pressure_bar, 3, i) - low) / (high - low)));
      pressureColour(share, muscles[i].material.color);
    }
  }
  placeBetween(needle, centre, point(data.axis_tip, 3, 0, new THREE.Vector3()), 0.0025);
  for (let j = 0; j < 2; j++) {
    const b = new THREE.Vector3(...data.sensor_base.slice(3 * j, 3 * j + 3));
    const s = point(data.sensor_top, 6, j, new THREE.Vector3());
    sensors[j].head.position.copy(s);
    placeBetween(sensors[j].rod, b, s, 0.0022);
  }
  const lines = [`t          ${t.toFixed(3)} s`];
  for (let j = 0; j < 2; j++) {
    let line = `phi${j + 1}       ${(value(data.phi, 2, j) * deg).toFixed(2).padStart(7)} deg`;
    if (data.phi_des) line += `   (ref ${(value(data.phi_des, 2, j) * deg).toFixed(2).padStart(6)})`;
    lines.push(line);
  }
  if (data.pressure_bar) {
    for (let i = 0; i < 3; i++) {
      lines.push(`p${i + 1} gauge   ${value(data.pressure_bar, 3, i).toFixed(3).padStart(7)} bar`);
    }
  }
  readout.textContent = lines.join('\n');
}

// ---- Playback. ----
const duration = data.t[frameCount - 1] - data.t[0];
let time = data.t[0];
let playing = true;
let speed = 1;
let lastWall = null;
const slider = document.getElementById('time');
slider.max = String(frameCount - 1);
const playButton = document.getElementById('play');
const speedSelect = document.getElementById('speed');

function resize() {
  if (!renderer) return;
  const w = viewport.clientWidth;
  const h = viewport.clientHeight;
  renderer.setSize(w, h, false);
  camera.aspect = w / Math.max(h, 1);
  camera.updateProjectionMatrix();
}
function draw() {
  if (renderer) renderer.render(scene, camera);
}
function seek(t) {
  time = Math.min(Math.max(t, data.t[0]), data.t[frameCount - 1]);
  show(time);
  locate(time);
  slider.value = String(frameIndex);
  draw();
}
function setPlaying(on) {
  playing = on;
  playButton.textContent = on ? 'Pause' : 'Play';
  lastWall = null;
}

playButton.addEventListener('click', () => setPlaying(!playing));
speedSelect.addEventListener('change', () => {
  speed = Number(speedSelect.value);
});
slider.addEventListener('input', () => {
  setPlaying(false);
  seek(data.t[Number(slider.value)]);
});
window.addEventListener('resize', () => {
  resize();
  draw();
});

function tick(wall) {
  if (playing) {
    if (lastWall !== null) {
      time += ((wall - lastWall) / 1000) * speed;
      if (time > data.t[frameCount - 1]) time = data.t[0];
    }
    lastWall = wall;
    seek(time);
  }
  requestAnimationFrame(tick);
}

resize();
const query = new URLSearchParams(window.location.search);
if (query.has('t')) {
  setPlaying(false);
  seek(Number(query.get('t')));
} else {
  seek(time);
}
requestAnimationFrame(tick);

window.animation = {
  ready: true,
  webgl: renderer !== null,
  duration,
  start: data.t[0],
  seek: (t) => {
    setPlaying(false);
    seek(t);
  },
  play: () => setPlaying(true),
  // The plate's corners in page pixels (x right, y down) at the time shown, for the test.
  plateCorners: () => {
    if (!renderer) return [];
    const rect = renderer.domElement.getBoundingClientRect();
    const position = plate.geometry.getAttribute('position');
    return [0, 1, 2].map((p) => {
      va.set(position.getX(p), position.getY(p), position.getZ(p)).project(camera);
      return [rect.left + ((va.x + 1) / 2) * rect.width, rect.top + ((1 - va.y) / 2) * rect.height];
    });
  },
  pause: () => setPlaying(false),
};
