// The 3D view (three.js): a result's deformed surface coloured by a nodal field, with a
// colour bar in units, orbit controls, the undeformed shape as an overlay, and further parts
// (the lesion, the bra) drawn with it. The surfaces come as view surfaces
// (`/mesh?format=view`, crates/io/src/view_surface.rs), read straight into typed arrays.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

/** Reads a view surface: {vertices, triangles, reference, displacement, index, fields}. */
export function decodeView(buffer) {
  const bytes = new Uint8Array(buffer);
  const magic = new TextDecoder().decode(bytes.subarray(0, 8));
  if (magic !== 'MSVIEW01') throw new Error('not a view surface');
  const dv = new DataView(buffer);
  const h = dv.getUint32(8, true);
  const header = JSON.parse(new TextDecoder().decode(bytes.subarray(12, 12 + h)));
  const n = header.vertices;
  const m = header.triangles;
  let at = 12 + h;
  const take = (Type, count) => {
    const a = new Type(buffer, at, count);
    at += 4 * count;
    return a;
  };
  const reference = take(Float32Array, 3 * n);
  const displacement = take(Float32Array, 3 * n);
  const index = take(Uint32Array, 3 * m);
  const fields = header.fields.map((f) => ({ ...f, values: take(Float32Array, n) }));
  const magnitude = new Float32Array(n);
  for (let i = 0; i < n; i++) {
    const [a, b, c] = [displacement[3 * i], displacement[3 * i + 1], displacement[3 * i + 2]];
    magnitude[i] = Math.hypot(a, b, c);
  }
  fields.unshift({ name: 'displacement_mm', label: 'displacement', unit: 'mm', values: magnitude });
  return { vertices: n, triangles: m, reference, displacement, index, fields };
}

// viridis, sampled at eleven points
const STOPS = [
  [0.267, 0.005, 0.329], [0.283, 0.141, 0.458], [0.254, 0.265, 0.53], [0.207, 0.372, 0.553],
  [0.164, 0.471, 0.558], [0.128, 0.567, 0.551], [0.135, 0.659, 0.518], [0.267, 0.749, 0.441],
  [0.478, 0.821, 0.318], [0.741, 0.873, 0.15], [0.993, 0.906, 0.144],
];

export function colour(t) {
  const x = Math.min(1, Math.max(0, Number.isFinite(t) ? t : 0)) * (STOPS.length - 1);
  const i = Math.min(STOPS.length - 2, Math.floor(x));
  const f = x - i;
  return STOPS[i].map((a, k) => a + f * (STOPS[i + 1][k] - a));
}

function range(values) {
  let lo = Infinity;
  let hi = -Infinity;
  for (const v of values) {
    if (!Number.isFinite(v)) continue;
    if (v < lo) lo = v;
    if (v > hi) hi = v;
  }
  if (!Number.isFinite(lo)) return [0, 1];
  return hi > lo ? [lo, hi] : [lo, lo + 1e-9];
}

function fmtBar(x) {
  const a = Math.abs(x);
  if (a !== 0 && (a < 1e-2 || a >= 1e4)) return x.toExponential(1);
  return x.toFixed(a < 1 ? 3 : a < 100 ? 2 : 0);
}

/** A viewer in `container`: `add(name, view, {coloured})`, `colourBy(field)`, `overlay(on)`. */
export class Viewer {
  constructor(container) {
    this.container = container;
    this.parts = [];
    const canvasBox = document.createElement('div');
    canvasBox.className = 'view3d-canvas';
    container.append(canvasBox);
    this.bar = document.createElement('div');
    this.bar.className = 'colour-bar';
    container.append(this.bar);
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    this.renderer.setClearColor(0xf4f6f8);
    canvasBox.append(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.camera = new THREE.PerspectiveCamera(35, 1, 1, 1e5);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x8090a0, 1.6));
    this.light = new THREE.DirectionalLight(0xffffff, 1.4);
    this.scene.add(this.light);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.addEventListener('change', () => this.render());
    this.resize = () => {
      const w = canvasBox.clientWidth || 600;
      const hgt = Math.round(Math.min(520, Math.max(260, w * 0.75)));
      this.renderer.setSize(w, hgt);
      this.camera.aspect = w / hgt;
      this.camera.updateProjectionMatrix();
      this.render();
    };
    new ResizeObserver(this.resize).observe(canvasBox);
    this.resize();
  }

  /** Adds a surface; the first coloured part sets the fields the view can colour by. */
  add(name, view, { coloured = true, colour: flat = 0xc8a080, opacity = 1 } = {}) {
    const n = view.vertices;
    const deformed = new Float32Array(3 * n);
    for (let i = 0; i < 3 * n; i++) deformed[i] = view.reference[i] + view.displacement[i];
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(deformed, 3));
    geometry.setIndex(new THREE.BufferAttribute(view.index, 1));
    geometry.computeVertexNormals();
    const material = new THREE.MeshLambertMaterial({
      color: coloured ? 0xffffff : flat,
      vertexColors: coloured,
      side: THREE.DoubleSide,
      transparent: opacity < 1,
      opacity,
      // a see-through part must not hide what lies behind it (the lesion in the breast)
      depthWrite: opacity >= 1,
    });
    if (coloured) geometry.setAttribute('color', new THREE.BufferAttribute(new Float32Array(3 * n), 3));
    const mesh = new THREE.Mesh(geometry, material);
    mesh.name = name;
    this.scene.add(mesh);
    const refGeometry = new THREE.BufferGeometry();
    refGeometry.setAttribute('position', new THREE.BufferAttribute(view.reference, 3));
    refGeometry.setIndex(new THREE.BufferAttribute(view.index, 1));
    const ghost = new THREE.Mesh(
      refGeometry,
      new THREE.MeshBasicMaterial({ color: 0x556677, wireframe: true, transparent: true, opacity: 0.25 }),
    );
    ghost.visible = false;
    this.scene.add(ghost);
    const part = { name, view, mesh, ghost, coloured };
    this.parts.push(part);
    if (this.parts.length === 1) this.frame();
    if (coloured && !this.field) this.colourBy(view.fields[0].name);
    this.render();
    return part;
  }

  /** The fields of the coloured parts, by name. */
  fields() {
    const seen = new Map();
    for (const p of this.parts) if (p.coloured) for (const f of p.view.fields) if (!seen.has(f.name)) seen.set(f.name, f);
    return [...seen.values()];
  }

  colourBy(name) {
    this.field = name;
    const lists = this.parts.filter((p) => p.coloured).map((p) => p.view.fields.find((f) => f.name === name));
    const all = lists.filter(Boolean);
    if (!all.length) return;
    let [lo, hi] = [Infinity, -Infinity];
    for (const f of all) {
      const [a, b] = range(f.values);
      lo = Math.min(lo, a);
      hi = Math.max(hi, b);
    }
    for (const p of this.parts.filter((q) => q.coloured)) {
      const f = p.view.fields.find((g) => g.name === name);
      const c = p.mesh.geometry.getAttribute('color');
      for (let i = 0; i < p.view.vertices; i++) {
        // a vertex the field does not cover (NaN: not on the measured surface) is grey
        const v = f ? f.values[i] : NaN;
        const rgb = Number.isFinite(v) ? colour((v - lo) / (hi - lo)) : [0.72, 0.72, 0.72];
        c.setXYZ(i, rgb[0], rgb[1], rgb[2]);
      }
      c.needsUpdate = true;
    }
    const f = all[0];
    this.range = [lo, hi];
    this.drawBar(f.label, f.unit, lo, hi);
    this.render();
  }

  drawBar(label, unit, lo, hi) {
    const stops = STOPS.map((s, i) => `rgb(${s.map((v) => Math.round(255 * v)).join(',')}) ${(100 * i) / (STOPS.length - 1)}%`);
    this.bar.innerHTML = '';
    const title = document.createElement('div');
    title.className = 'colour-bar-title';
    title.textContent = unit ? `${label} (${unit})` : label;
    const ramp = document.createElement('div');
    ramp.className = 'colour-bar-ramp';
    ramp.style.background = `linear-gradient(to right, ${stops.join(', ')})`;
    const ticks = document.createElement('div');
    ticks.className = 'colour-bar-ticks';
    for (const v of [lo, (lo + hi) / 2, hi]) {
      const t = document.createElement('span');
      t.textContent = fmtBar(v);
      ticks.append(t);
    }
    this.bar.append(title, ramp, ticks);
  }

  overlay(on) {
    for (const p of this.parts) p.ghost.visible = on;
    this.render();
  }

  /** Looks at the first part from the front (+z, y up), the whole of it in view. */
  frame() {
    const box = new THREE.Box3().setFromObject(this.parts[0].mesh);
    const sphere = box.getBoundingSphere(new THREE.Sphere());
    const r = sphere.radius || 100;
    const d = r / Math.sin((this.camera.fov * Math.PI) / 360);
    this.camera.near = d / 100;
    this.camera.far = d * 10;
    this.camera.position.set(sphere.center.x + 0.35 * d, sphere.center.y + 0.2 * d, sphere.center.z + d);
    this.camera.up.set(0, 1, 0);
    this.controls.target.copy(sphere.center);
    this.camera.updateProjectionMatrix();
    this.controls.update();
  }

  render() {
    if (!this.parts) return;
    this.light.position.copy(this.camera.position);
    this.renderer.render(this.scene, this.camera);
  }

  /** Pixels of the canvas that are not the background (what the tests read back). */
  paintedPixels() {
    const gl = this.renderer.getContext();
    const w = gl.drawingBufferWidth;
    const hgt = gl.drawingBufferHeight;
    const px = new Uint8Array(4 * w * hgt);
    gl.readPixels(0, 0, w, hgt, gl.RGBA, gl.UNSIGNED_BYTE, px);
    let painted = 0;
    for (let i = 0; i < px.length; i += 4) {
      if (Math.abs(px[i] - 0xf4) + Math.abs(px[i + 1] - 0xf6) + Math.abs(px[i + 2] - 0xf8) > 24) painted++;
    }
    return painted;
  }
}
