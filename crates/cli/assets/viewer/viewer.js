// The rcvgrasp grasp viewer: the cloud, each gripper as solid boxes (the collision model's own
// boxes, given by the Rust side in the grasp frame), contacts with their normals, and a list of
// grasps that highlights one on click. Page data: the JSON in #rcvgrasp-data (schema
// rcvgrasp.viewer/1, written by crates/cli/src/viewer).
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const data = JSON.parse(document.getElementById('rcvgrasp-data').textContent);
if (data.schema !== 'rcvgrasp.viewer/1') throw new Error('unknown page data schema ' + data.schema);

/** Bytes of a base64 string. */
function bytes(b64) {
  const bin = atob(b64);
  const out = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
  return out;
}
/** Little-endian float32 array of a base64 string. */
const floats = b64 => new Float32Array(bytes(b64).buffer);
const v3 = a => new THREE.Vector3(a[0], a[1], a[2]);
const rgb = c => new THREE.Color(c[0] / 255, c[1] / 255, c[2] / 255);

const view = document.getElementById('view');
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
renderer.setClearColor(0xf4f5f7);
view.prepend(renderer.domElement);
const scene = new THREE.Scene();
scene.add(new THREE.HemisphereLight(0xffffff, 0x667788, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 1.8);
scene.add(sun);

// ---- the cloud (and the optional hypothesised surface) ----
const up = v3(data.up).normalize();
/** Colours along `up`: dark blue (low) → light sand (high), muted so the grippers stand out. */
function heightColours(pos, lo, hi) {
  const stops = [[40, 70, 140], [120, 150, 190], [225, 222, 205]];
  const out = new Float32Array(pos.length);
  for (let i = 0; i < pos.length; i += 3) {
    const h = pos[i] * up.x + pos[i + 1] * up.y + pos[i + 2] * up.z;
    const t = Math.min(1, Math.max(0, (h - lo) / Math.max(hi - lo, 1e-9))) * (stops.length - 1);
    const k = Math.min(Math.floor(t), stops.length - 2), f = t - k;
    for (let c = 0; c < 3; c++) out[i + c] = (stops[k][c] * (1 - f) + stops[k + 1][c] * f) / 255;
  }
  return out;
}
function heightRange(pos) {
  let lo = Infinity, hi = -Infinity;
  for (let i = 0; i < pos.length; i += 3) {
    const h = pos[i] * up.x + pos[i + 1] * up.y + pos[i + 2] * up.z;
    lo = Math.min(lo, h); hi = Math.max(hi, h);
  }
  return [lo, hi];
}
const cloudPos = floats(data.cloud.positions);
const [lo, hi] = heightRange(cloudPos);
const box = new THREE.Box3().setFromArray(cloudPos);
const centre = box.getCenter(new THREE.Vector3());
const radius = Math.max(box.getSize(new THREE.Vector3()).length() / 2, 1e-3);
// A point's size: about the spacing of the shown points on a surface of the cloud's extent.
const pointSize = Math.min(Math.max(1.2 * radius * Math.sqrt(4 / Math.max(data.cloud.count, 1)), 4e-4), radius / 30);

function pointSet(set, fixedColour) {
  const pos = floats(set.positions);
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.BufferAttribute(pos, 3));
  let colours;
  if (set.colors) colours = Float32Array.from(bytes(set.colors), b => b / 255);
  else if (!fixedColour) colours = heightColours(pos, lo, hi);
  if (colours) g.setAttribute('color', new THREE.BufferAttribute(colours, 3));
  const m = new THREE.PointsMaterial({ size: pointSize, vertexColors: !!colours });
  if (!colours) m.color = new THREE.Color(fixedColour);
  const p = new THREE.Points(g, m);
  scene.add(p);
  return p;
}
const cloud = pointSet(data.cloud, null);
let hypothesised = null;
if (data.hypothesised) {
  hypothesised = pointSet(data.hypothesised, 0xd9822b);
  document.getElementById('hyp-row').hidden = false;
}

// ---- grippers, contacts, normals ----
const contactRadius = Math.min(radius / 60, 0.003);
const normalLength = Math.min(radius / 4, 0.03);
const sphere = new THREE.SphereGeometry(1, 12, 8);
const grippers = data.grasps.map(g => {
  const group = new THREE.Group();
  const r = g.rotation; // row-major; columns: approach, closing axis, binormal
  const m = new THREE.Matrix4().set(
    r[0][0], r[0][1], r[0][2], g.position[0],
    r[1][0], r[1][1], r[1][2], g.position[1],
    r[2][0], r[2][1], r[2][2], g.position[2],
    0, 0, 0, 1);
  const solid = new THREE.Group();
  solid.matrixAutoUpdate = false;
  solid.matrix.copy(m);
  const material = new THREE.MeshStandardMaterial({ color: rgb(g.color), roughness: 0.55, metalness: 0.05, transparent: true, opacity: 1 });
  const edgeMaterial = new THREE.LineBasicMaterial({ color: rgb(g.color).multiplyScalar(0.45), transparent: true, opacity: 1 });
  for (const [a, b] of g.boxes) {
    const size = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    const geometry = new THREE.BoxGeometry(size[0], size[1], size[2]);
    const mesh = new THREE.Mesh(geometry, material);
    mesh.position.set((a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2);
    solid.add(mesh);
    const edges = new THREE.LineSegments(new THREE.EdgesGeometry(geometry), edgeMaterial);
    edges.position.copy(mesh.position);
    solid.add(edges);
  }
  group.add(solid);
  group.userData.gripper = true;
  const marks = new THREE.Group();
  const contactMaterial = new THREE.MeshStandardMaterial({ color: 0x202020, transparent: true, opacity: 1 });
  g.contacts.forEach((c, k) => {
    const s = new THREE.Mesh(sphere, contactMaterial);
    s.scale.setScalar(contactRadius);
    s.position.copy(v3(c));
    marks.add(s);
    const n = v3(g.contact_normals[k]);
    if (n.lengthSq() > 0) marks.add(new THREE.ArrowHelper(n.normalize(), v3(c), normalLength, 0x1f5fbf, normalLength * 0.3, normalLength * 0.15));
  });
  group.add(marks);
  scene.add(group);
  return { grasp: g, group, solid, marks, materials: [material, edgeMaterial, contactMaterial] };
});

// ---- camera and controls ----
// Framed on the cloud's centre so that the cloud and most of the grippers are in view.
const all = new THREE.Box3().setFromObject(scene);
let reach = radius * 1.4;
for (const x of [all.min.x, all.max.x]) for (const y of [all.min.y, all.max.y]) for (const z of [all.min.z, all.max.z]) {
  reach = Math.max(reach, 0.7 * centre.distanceTo(new THREE.Vector3(x, y, z)));
}
const fov = 40;
const camera = new THREE.PerspectiveCamera(fov, 1, reach / 200, reach * 50);
camera.up.copy(up);
const look = v3(data.view).normalize();
camera.position.copy(centre).addScaledVector(look, -reach / Math.sin(fov / 2 * Math.PI / 180));
sun.position.copy(camera.position).addScaledVector(up, radius * 2);
const controls = new OrbitControls(camera, renderer.domElement);
controls.target.copy(centre);
controls.screenSpacePanning = true;
controls.update();

function render() {
  sun.position.copy(camera.position).addScaledVector(camera.up, radius * 2);
  renderer.render(scene, camera);
}
function resize() {
  const w = Math.max(view.clientWidth, 1), h = Math.max(view.clientHeight, 1);
  renderer.setSize(w, h);
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
  render();
}
controls.addEventListener('change', render);
window.addEventListener('resize', resize);

// ---- the side panel ----
document.getElementById('title').textContent = data.title;
document.title = data.title;
document.getElementById('summary').textContent = data.summary;
const legend = document.getElementById('legend');
if (data.legend.kind === 'score') {
  const bar = document.createElement('div');
  bar.className = 'bar';
  bar.style.background = 'linear-gradient(to right, rgb(255,0,40), rgb(0,255,40))';
  legend.append('gripper colour: score', bar, '0.5 … 1.0');
} else {
  legend.innerHTML = '<span style="color:#1a9c3a">■</span> valid &nbsp; <span style="color:#d62728">■</span> invalid';
}
if (data.legend.text) {
  const note = document.createElement('div');
  note.textContent = data.legend.text;
  legend.append(note);
}

let selected = null;
let group = null;
function visible(g) { return group === null || g.grasp.group === group; }
/** Fades every gripper but the selected one; shows only the chosen method's grippers. */
function refresh() {
  const showGrippers = document.getElementById('show-grippers').checked;
  const showContacts = document.getElementById('show-contacts').checked;
  for (const g of grippers) {
    const on = visible(g);
    g.solid.visible = showGrippers && on;
    g.marks.visible = showContacts && on && (selected === null || selected === g);
    const faded = selected !== null && selected !== g;
    for (const m of g.materials) { m.opacity = faded ? 0.12 : 1; m.depthWrite = !faded; }
    g.item.classList.toggle('selected', selected === g);
    g.item.hidden = !on;
  }
  cloud.visible = document.getElementById('show-cloud').checked;
  if (hypothesised) hypothesised.visible = document.getElementById('show-hyp').checked;
  render();
}
const list = document.getElementById('grasps');
for (const g of grippers) {
  const li = document.createElement('li');
  li.className = 'grasp';
  li.dataset.rank = g.grasp.rank;
  const sw = document.createElement('span');
  sw.className = 'swatch';
  sw.style.background = `rgb(${g.grasp.color.join(',')})`;
  const rank = document.createElement('span');
  rank.className = 'rank';
  rank.textContent = '#' + g.grasp.rank;
  const text = document.createElement('span');
  text.textContent = `${g.grasp.score.toFixed(3)} · ${(g.grasp.width * 1000).toFixed(1)} mm`;
  li.append(sw, rank, text);
  if (g.grasp.status) {
    const why = document.createElement('span');
    why.className = 'why';
    why.textContent = g.grasp.status;
    if (g.grasp.valid) why.style.color = '#1a7c2a';
    li.append(why);
  }
  li.addEventListener('click', () => { selected = selected === g ? null : g; refresh(); });
  // Double-click: orbit about this grasp.
  li.addEventListener('dblclick', () => { controls.target.copy(v3(g.grasp.position)); controls.update(); });
  g.item = li;
  list.append(li);
}
const groups = [...new Set(data.grasps.map(g => g.group).filter(x => x))];
if (groups.length > 0) {
  const sel = document.getElementById('group');
  for (const name of ['all', ...groups]) sel.append(new Option(name, name));
  document.getElementById('group-row').hidden = false;
  sel.addEventListener('change', () => { group = sel.value === 'all' ? null : sel.value; selected = null; refresh(); });
  // Several methods' grippers at once hide each other: the first method is shown first.
  sel.value = groups[0];
  group = groups[0];
}
for (const id of ['show-cloud', 'show-hyp', 'show-grippers', 'show-contacts']) {
  document.getElementById(id).addEventListener('change', refresh);
}

// A link can start with parts hidden: `page.html#hide=cloud,hypothesised,grippers,contacts`.
const hide = new URLSearchParams(location.hash.slice(1)).get('hide');
const toggles = { cloud: 'show-cloud', hypothesised: 'show-hyp', grippers: 'show-grippers', contacts: 'show-contacts' };
for (const part of (hide || '').split(',')) {
  if (toggles[part]) document.getElementById(toggles[part]).checked = false;
}

resize();
refresh();
// What the browser test waits for: the first frame is drawn with every gripper in the scene.
requestAnimationFrame(() => {
  render();
  let drawn = 0, sets = 0;
  scene.traverse(o => { if (o.userData.gripper && o.children[0].children.some(m => m.isMesh)) drawn++; });
  scene.traverse(o => { if (o.isPoints) sets++; });
  document.body.dataset.grippers = String(drawn);
  document.body.dataset.pointSets = String(sets);
  document.body.dataset.rendered = 'true';
});
