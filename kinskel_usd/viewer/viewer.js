// kinskel view: the file's mesh skinned on the GPU, its bones, markers and animation.
import * as THREE from "three";
import { OrbitControls } from "/three/OrbitControls.js";

const view = document.getElementById("view");
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
view.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x30353d);
const camera = new THREE.PerspectiveCamera(35, 1, 0.001, 1e6);
let controls = new OrbitControls(camera, renderer.domElement);
scene.add(new THREE.HemisphereLight(0xffffff, 0x444455, 2.2));
const sun = new THREE.DirectionalLight(0xffffff, 1.5);
sun.position.set(1, 2, 3);
scene.add(sun);

const state = { drawn: false, data: null, frame: 0, playing: true, picked: null, markers: {},
                sources: {}, mesh: null, others: [], bones: [], lines: null, dots: {}, height: 1 };
const message = (text) => { document.getElementById("message").textContent = text || ""; };
const matrix = (rows) => new THREE.Matrix4().set(...rows.flat());

async function call(path, body) {
  const response = await fetch(path, body ? { method: "POST", body: JSON.stringify(body),
                                              headers: { "Content-Type": "application/json" } } : {});
  const reply = await response.json();
  if (!response.ok) throw new Error(reply.error || response.statusText);
  return reply;
}

function unpacked(value) {  // a packed array from the server (base64 bytes and a shape)
  if (!value || !value.packed) return value;
  const text = atob(value.data), bytes = new Uint8Array(text.length);
  for (let i = 0; i < text.length; i++) bytes[i] = text.charCodeAt(i);
  const array = value.packed === "u4" ? new Uint32Array(bytes.buffer) : new Float32Array(bytes.buffer);
  return { array, rows: value.shape[0], width: value.shape.length > 1 ? value.shape[1] : 1 };
}

function unpack(part) {  // a mesh's arrays, in place
  for (const key of ["points", "triangles", "indices", "weights"]) part[key] = unpacked(part[key]);
  return part;
}

function drawn(part, material, inverses) {  // one mesh: skinned by the bones when it is bound
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute("position", new THREE.BufferAttribute(part.points.array, 3));
  geometry.setIndex(new THREE.BufferAttribute(part.triangles.array, 1));
  geometry.computeVertexNormals();
  if (!inverses || part.weights.rows !== part.points.rows) return new THREE.Mesh(geometry, material);
  const rows = part.points.rows, width = part.weights.width;
  const index = new Uint16Array(4 * rows), weight = new Float32Array(4 * rows);
  for (let i = 0; i < rows; i++) {
    for (let k = 0; k < Math.min(width, 4); k++) {
      index[4 * i + k] = part.indices.array[width * i + k];
      weight[4 * i + k] = part.weights.array[width * i + k];
    }
  }
  geometry.setAttribute("skinIndex", new THREE.Uint16BufferAttribute(index, 4));
  geometry.setAttribute("skinWeight", new THREE.Float32BufferAttribute(weight, 4));
  const mesh = new THREE.SkinnedMesh(geometry, material);
  mesh.bind(new THREE.Skeleton(state.bones, inverses), new THREE.Matrix4());
  return mesh;
}

function build(data) {
  if (state.mesh) { scene.remove(state.mesh); scene.remove(state.lines); }
  state.others.forEach((other) => scene.remove(other));
  Object.values(state.dots).forEach((dot) => scene.remove(dot));
  state.data = unpack(data);
  (data.others || []).forEach(unpack);
  const material = new THREE.MeshStandardMaterial({ color: 0xc8b8a8, roughness: 0.8, side: THREE.DoubleSide });
  const root = new THREE.Group();
  state.bones = data.joints.map(() => { const b = new THREE.Bone(); b.matrixAutoUpdate = false; root.add(b); return b; });
  const inverses = data.joints.length ? data.bind.map((rows) => matrix(rows).invert()) : null;
  state.mesh = drawn(data, material, inverses);
  state.mesh.add(root);  // the bones live under the body; the other meshes share them
  const others = new THREE.MeshStandardMaterial({ color: 0x8d99a6, roughness: 0.6, side: THREE.DoubleSide });
  state.others = (data.others || []).map((part) => drawn(part, others, inverses));
  state.others.forEach((other) => scene.add(other));
  const geometry = state.mesh.geometry;
  scene.add(state.mesh);
  state.lines = new THREE.LineSegments(new THREE.BufferGeometry(),
                                       new THREE.LineBasicMaterial({ color: 0xffd166, depthTest: false }));
  state.lines.renderOrder = 2;
  scene.add(state.lines);
  geometry.computeBoundingBox();
  const box = geometry.boundingBox, size = box.getSize(new THREE.Vector3()), centre = box.getCenter(new THREE.Vector3());
  state.height = Math.max(size.x, size.y, size.z);
  const up = data.up === "Z" ? new THREE.Vector3(0, 0, 1) : new THREE.Vector3(0, 1, 0);
  if (!camera.up.equals(up)) {  // the orbit turns about the up axis the controls were made with
    camera.up.copy(up);
    controls.dispose();
    controls = new OrbitControls(camera, renderer.domElement);
  }
  if (!state.drawn) {
    const away = data.up === "Z" ? new THREE.Vector3(0, -1, 0) : new THREE.Vector3(0, 0, 1);
    camera.position.copy(centre).addScaledVector(away, 2.6 * state.height);
    controls.target.copy(centre);
  }
  state.markers = Object.fromEntries(Object.entries(data.markers).map(([n, p]) => [n, p.slice()]));
  const weights = document.getElementById("weights");
  weights.innerHTML = '<option value="">(none)</option>' + data.joints.map((n, j) => `<option value="${j}">${n}</option>`).join("");
  Object.keys(state.markers).forEach((name) => dot(name));
  const scrub = document.getElementById("scrub");
  scrub.max = Math.max(data.frames.length - 1, 0);
  state.frame = 0;
  state.playing = data.frames.length > 1;
  document.getElementById("play").textContent = state.playing ? "Pause" : "Play";
  document.getElementById("file").textContent = data.file || "";
  list();
  pose();
}

function dot(name) {
  if (!state.dots[name]) {
    const sphere = new THREE.Mesh(new THREE.SphereGeometry(0.008 * state.height, 12, 8),
                                  new THREE.MeshBasicMaterial({ color: 0x4cc9f0, depthTest: false }));
    sphere.renderOrder = 3;
    state.dots[name] = sphere;
  }
  state.dots[name].position.fromArray(state.markers[name]);
  scene.add(state.dots[name]);
}

const STANDARD = ["Hips", "Spine", "Spine1", "Neck", "Head"].concat(...["Left", "Right"].map(
  (side) => ["Arm", "ForeArm", "Hand", "UpLeg", "Leg", "Foot", "ToeBase"].map((part) => side + part)));

function list() {  // the checklist: placed (by the user or proposed) and missing markers
  const box = document.getElementById("markers");
  box.innerHTML = "";
  const names = Object.keys(state.markers).concat(STANDARD.filter((n) => !(n in state.markers)));
  names.forEach((name) => {
    const row = document.createElement("div");
    const placed = name in state.markers;
    row.className = "marker" + (name === state.picked ? " picked" : "") + (state.sources[name] === "auto" ? " auto" : "");
    row.textContent = (placed ? "✓ " : "· ") + name + (state.sources[name] === "auto" ? " (proposed)" : placed ? "" : " (missing)");
    row.onclick = () => { state.picked = name; list(); };
    box.appendChild(row);
  });
}

function showWeights(joint) {  // the joint's weight of every vertex as colours
  const data = state.data, geometry = state.mesh.geometry;
  if (joint === "" || !data.weights.rows) { state.mesh.material.vertexColors = false; state.mesh.material.needsUpdate = true; return; }
  const rows = data.points.rows, width = data.weights.width, colours = new Float32Array(rows * 3);
  for (let i = 0; i < rows; i++) {
    let w = 0;
    for (let k = 0; k < width; k++) if (data.indices.array[width * i + k] === +joint) w += data.weights.array[width * i + k];
    colours.set([0.2 + 0.8 * w, 0.25 + 0.5 * (1 - Math.abs(2 * w - 1)), 0.9 - 0.8 * w], 3 * i);
  }
  geometry.setAttribute("color", new THREE.BufferAttribute(colours, 3));
  state.mesh.material.vertexColors = true;
  state.mesh.material.needsUpdate = true;
}

function jointMatrices() {
  const data = state.data;
  return data.frames.length ? data.frames[Math.min(state.frame, data.frames.length - 1)] : data.bind;
}

function pose() {
  const data = state.data;
  if (!data || !data.joints.length) return;
  const now = jointMatrices().map(matrix);
  state.bones.forEach((bone, j) => { bone.matrix.copy(now[j]); });
  const ends = [];
  data.parents.forEach((p, j) => {
    if (p < 0) return;
    const a = new THREE.Vector3().setFromMatrixPosition(now[p]);
    const b = new THREE.Vector3().setFromMatrixPosition(now[j]);
    ends.push(a.x, a.y, a.z, b.x, b.y, b.z);
  });
  state.lines.geometry.setAttribute("position", new THREE.Float32BufferAttribute(ends, 3));
  document.getElementById("scrub").value = state.frame;
  document.getElementById("frame").textContent = data.frames.length
    ? `frame ${state.frame + 1} of ${data.frames.length} at ${data.fps} fps` : "no animation";
}

function resize() {
  const w = view.clientWidth, h = view.clientHeight;
  renderer.setSize(w, h);
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
}
window.addEventListener("resize", resize);

let last = performance.now(), clock = 0;
function tick(now) {
  requestAnimationFrame(tick);
  const data = state.data;
  if (data && state.playing && data.frames.length > 1) {
    clock += (now - last) / 1000;
    const step = Math.floor(clock * data.fps);
    if (step > 0) { clock -= step / data.fps; state.frame = (state.frame + step) % data.frames.length; pose(); }
  }
  last = now;
  controls.update();
  renderer.render(scene, camera);
  labels();
  if (data) state.drawn = true;
}

function labels() {  // each marker's name beside it on screen
  const box = document.getElementById("labels");
  const names = Object.keys(state.markers);
  while (box.children.length < names.length) box.appendChild(Object.assign(document.createElement("div"), { className: "label" }));
  [...box.children].forEach((label, k) => {
    if (k >= names.length) { label.style.display = "none"; return; }
    const [x, y] = window.kinskel.project(state.markers[names[k]]);
    Object.assign(label.style, { display: "block", left: `${x}px`, top: `${y}px` });
    label.textContent = names[k];
  });
}

function rayAt(event) {
  const rect = renderer.domElement.getBoundingClientRect();
  const ray = new THREE.Raycaster();
  ray.setFromCamera(new THREE.Vector2(((event.clientX - rect.left) / rect.width) * 2 - 1,
                                      -((event.clientY - rect.top) / rect.height) * 2 + 1), camera);
  return ray;
}

let dragging = null, dragged = false;
renderer.domElement.addEventListener("pointerdown", (event) => {  // grab a marker to drag it
  const hit = rayAt(event).intersectObjects(Object.values(state.dots), false)[0];
  if (!hit) return;
  dragging = Object.keys(state.dots).find((name) => state.dots[name] === hit.object);
  dragged = false;
  controls.enabled = false;
  state.picked = dragging; list();
});
renderer.domElement.addEventListener("pointermove", (event) => {  // along the body's surface
  if (!dragging || !state.mesh) return;
  const hit = rayAt(event).intersectObject(state.mesh, false)[0];
  if (!hit) return;
  state.markers[dragging] = hit.point.toArray();
  dot(dragging);
  dragged = true;
});
window.addEventListener("pointerup", () => {
  if (dragging && dragged) message(`${dragging} moved`);
  dragging = null;
  controls.enabled = true;
});
renderer.domElement.addEventListener("click", (event) => {
  if (!state.picked || !state.mesh || dragged) { dragged = false; return; }
  const hit = rayAt(event).intersectObject(state.mesh, false)[0];
  if (!hit) return;
  state.markers[state.picked] = hit.point.toArray();
  dot(state.picked);
  message(`${state.picked} placed`);
});

document.getElementById("play").onclick = () => {
  state.playing = !state.playing;
  document.getElementById("play").textContent = state.playing ? "Pause" : "Play";
};
document.getElementById("scrub").oninput = (event) => { state.playing = false; state.frame = +event.target.value; pose(); };
document.getElementById("weights").onchange = (event) => showWeights(event.target.value);
document.getElementById("mirror").onclick = () => {
  const name = state.picked;
  if (!name || !(name in state.markers)) return;
  const twin = name.startsWith("Left") ? "Right" + name.slice(4) : name.startsWith("Right") ? "Left" + name.slice(5) : null;
  if (!twin) return;
  const midline = state.markers.Hips ? state.markers.Hips[0] : 0;  // mirrored across x = the hips'
  const p = state.markers[name].slice();
  p[0] = 2 * midline - p[0];
  state.markers[twin] = p;
  dot(twin); list(); message(`${twin} mirrored from ${name}`);
};
document.getElementById("delete").onclick = () => {
  const name = state.picked;
  if (!name || !(name in state.markers)) return;
  delete state.markers[name];
  if (state.dots[name]) scene.remove(state.dots[name]);
  list();
};
document.getElementById("propose").onclick = async () => {
  try {
    const reply = await call("/api/propose", { markers: state.markers });
    state.markers = reply.markers; state.sources = reply.sources;
    Object.keys(state.markers).forEach((name) => dot(name)); list(); message("proposed");
  } catch (error) { message(error.message); }
};
document.getElementById("retarget").onclick = async () => {
  const file = document.getElementById("upload").files[0];
  try {
    const body = file ? { name: file.name, bvh: await file.text() } : { name: document.getElementById("motions").value };
    const data = await call("/api/retarget", body);
    build(data); message(data.warnings.join("\n") || "retargeted");
  } catch (error) { message(error.message); }
};
call("/api/motions").then((reply) => {
  document.getElementById("motions").innerHTML = reply.motions.map((m) => `<option>${m}</option>`).join("");
}).catch(() => {});
document.getElementById("rig").onclick = async () => {
  message("rigging …");
  try { const data = await call("/api/rig", { markers: state.markers }); build(data); message(data.warnings.join("\n") || "rigged"); }
  catch (error) { message(error.message); }
};
document.getElementById("save").onclick = async () => {
  try {
    const reply = await call("/api/save", { name: document.getElementById("name").value,
                                            layer: document.getElementById("as-layer").checked });
    message(`saved ${reply.saved}`);
  }
  catch (error) { message(error.message); }
};

window.kinskel = {
  state() {
    const data = state.data || { joints: [], parents: [], bind: [], frames: [] };
    const position = (rows) => [rows[0][3], rows[1][3], rows[2][3]];
    const posed = data.joints.length ? jointMatrices() : [];
    return JSON.stringify({
      drawn: state.drawn, markers: state.markers,
      joints: Object.fromEntries(data.joints.map((n, j) => [n, position(data.bind[j])])),
      posed: Object.fromEntries(data.joints.map((n, j) => [n, position(posed[j])])),
      parents: Object.fromEntries(data.joints.map((n, j) => [n, data.parents[j] >= 0 ? data.joints[data.parents[j]] : null])),
      frame: state.frame, frames: data.frames.length, meshes: state.mesh ? 1 + state.others.length : 0,
    });
  },
  project(point) {  // CSS pixels in the window of a world point, for tests and scripts
    const p = new THREE.Vector3(...point).project(camera);
    const rect = renderer.domElement.getBoundingClientRect();
    return [rect.left + (p.x + 1) / 2 * rect.width, rect.top + (1 - p.y) / 2 * rect.height];
  },
  pick(name) { state.picked = name; list(); },
  pause() { state.playing = false; state.frame = 0; pose(); },
};

resize();
requestAnimationFrame(tick);
call("/api/scene").then(build).catch((error) => message(error.message));
