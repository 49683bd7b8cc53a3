// The 3D view both pages share: one point cloud (flat class colours, round points, per-point
// visibility), orbit/pan/zoom, rendering on demand only (an idle page costs nothing), and the
// projection of points to the screen that picking and painting use.
import {
  BufferAttribute,
  BufferGeometry,
  Color,
  LineBasicMaterial,
  LineSegments,
  Matrix4,
  PerspectiveCamera,
  Points,
  Scene,
  ShaderMaterial,
  Vector3,
  WebGLRenderer,
} from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

const kVertex = `
attribute vec3 pcolor;
attribute float pvis;
uniform float size;
uniform float scale;
varying vec3 vColor;
void main() {
  vec4 mv = modelViewMatrix * vec4(position, 1.0);
  gl_Position = projectionMatrix * mv;
  gl_PointSize = clamp(size * scale / -mv.z, 1.0, 64.0);
  vColor = pcolor;
  if (pvis < 0.5) gl_Position = vec4(2.0, 2.0, 2.0, 1.0);  // outside the clip volume: not drawn
}`;
const kFragment = `
varying vec3 vColor;
void main() {
  vec2 d = gl_PointCoord - vec2(0.5);
  if (dot(d, d) > 0.25) discard;
  gl_FragColor = vec4(vColor, 1.0);
}`;

export class CloudView {
  // xyz: Float32Array [n*3], centred on the cloud's box centre.
  constructor(container, xyz, { background = 0xffffff } = {}) {
    this.container = container;
    this.xyz = xyz;
    this.n = xyz.length / 3;
    this.renderer = new WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(1);  // pixel-exact colours: tests and picking count pixels
    this.renderer.setClearColor(new Color(background), 1);
    container.appendChild(this.renderer.domElement);
    this.renderer.domElement.className = 'pm-canvas';
    this.scene = new Scene();

    const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    for (let i = 0; i < this.n; ++i) {
      for (let a = 0; a < 3; ++a) {
        const v = xyz[3 * i + a];
        if (v < lo[a]) lo[a] = v;
        if (v > hi[a]) hi[a] = v;
      }
    }
    if (this.n === 0) { lo.fill(-0.5); hi.fill(0.5); }
    this.lo = lo;
    this.hi = hi;
    const ext = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
    this.diag = Math.max(1e-3, Math.hypot(ext[0], ext[1], ext[2]));
    // Points about as wide as their spacing over the floor plan.
    const area = Math.max(1e-4, Math.max(ext[0], 0.05) * Math.max(ext[1], 0.05));
    this.pointSize = Math.min(0.1, Math.max(0.003, 1.6 * Math.sqrt(area / Math.max(this.n, 1))));

    this.geometry = new BufferGeometry();
    this.geometry.setAttribute('position', new BufferAttribute(xyz, 3));
    this.colors = new Uint8Array(this.n * 3);
    this.visible = new Uint8Array(this.n).fill(1);
    this.colorAttr = new BufferAttribute(this.colors, 3, true);
    this.visAttr = new BufferAttribute(this.visible, 1, false);  // 0 / 1 as floats
    this.geometry.setAttribute('pcolor', this.colorAttr);
    this.geometry.setAttribute('pvis', this.visAttr);
    this.material = new ShaderMaterial({
      uniforms: { size: { value: this.pointSize }, scale: { value: 1 } },
      vertexShader: kVertex,
      fragmentShader: kFragment,
    });
    this.points = new Points(this.geometry, this.material);
    this.points.frustumCulled = false;
    this.scene.add(this.points);

    this.camera = new PerspectiveCamera(50, 1, this.diag / 1000, this.diag * 20);
    this.camera.up.set(0, 0, 1);  // z is up in every scan
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.enableDamping = false;
    this.controls.addEventListener('change', () => this.requestRender());
    this.resetCamera();
    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(container);
    this.resize();
  }

  resetCamera() {
    const c = new Vector3((this.lo[0] + this.hi[0]) / 2, (this.lo[1] + this.hi[1]) / 2, (this.lo[2] + this.hi[2]) / 2);
    this.frame(c, this.diag);
  }

  // Looks at `center` from the south-west, above, from far enough to see a `size`-wide region.
  frame(center, size) {
    const d = size * 0.85;
    this.camera.position.set(center.x - 0.55 * d, center.y - 0.95 * d, center.z + 0.75 * d);
    this.controls.target.copy(center);
    this.camera.lookAt(center);
    this.controls.update();
    this.requestRender();
  }

  resize() {
    const w = Math.max(1, this.container.clientWidth), h = Math.max(1, this.container.clientHeight);
    this.renderer.setSize(w, h, true);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.material.uniforms.scale.value = h / (2 * Math.tan((this.camera.fov * Math.PI) / 360));
    this.requestRender();
  }

  setPointSize(size) {
    this.pointSize = size;
    this.material.uniforms.size.value = size;
    this.requestRender();
  }

  colorsChanged() {
    this.colorAttr.needsUpdate = true;
    this.requestRender();
  }

  visibilityChanged() {
    this.visAttr.needsUpdate = true;
    this.requestRender();
  }

  addLines(positions, color, opacity = 1) {
    const g = new BufferGeometry();
    g.setAttribute('position', new BufferAttribute(positions, 3));
    const m = new LineBasicMaterial({ color, transparent: opacity < 1, opacity });
    const lines = new LineSegments(g, m);
    lines.frustumCulled = false;
    this.scene.add(lines);
    this.requestRender();
    return lines;
  }

  requestRender() {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => this.renderNow());
  }

  renderNow() {
    this.pending = false;
    this.renderer.render(this.scene, this.camera);
    this.frames = (this.frames || 0) + 1;
    if (this.onRender) this.onRender();
  }

  // Screen position (CSS pixels in the canvas) and view depth of every point: {sx, sy, depth}
  // (depth ≤ 0 or NaN: behind the camera). Recomputed only when the camera moved.
  project() {
    const key = this.camera.matrixWorld.elements.join(',') + this.camera.projectionMatrix.elements.join(',');
    if (this.projection && this.projection.key === key) return this.projection;
    this.camera.updateMatrixWorld();
    const m = new Matrix4().multiplyMatrices(this.camera.projectionMatrix, this.camera.matrixWorldInverse).elements;
    const w = this.renderer.domElement.clientWidth, h = this.renderer.domElement.clientHeight;
    const sx = new Float32Array(this.n), sy = new Float32Array(this.n), depth = new Float32Array(this.n);
    const p = this.xyz;
    for (let i = 0; i < this.n; ++i) {
      const x = p[3 * i], y = p[3 * i + 1], z = p[3 * i + 2];
      const cw = m[3] * x + m[7] * y + m[11] * z + m[15];
      depth[i] = cw;
      if (cw <= 0) { sx[i] = NaN; sy[i] = NaN; continue; }
      sx[i] = ((m[0] * x + m[4] * y + m[8] * z + m[12]) / cw * 0.5 + 0.5) * w;
      sy[i] = (0.5 - (m[1] * x + m[5] * y + m[9] * z + m[13]) / cw * 0.5) * h;
    }
    this.projection = { key, sx, sy, depth, w, h };
    return this.projection;
  }

  // The visible point drawn nearest the viewer within `radius` px of (x, y), or -1.
  pick(x, y, radius = 6) {
    const { sx, sy, depth } = this.project();
    let best = -1, bestDepth = Infinity;
    const r2 = radius * radius;
    for (let i = 0; i < this.n; ++i) {
      if (!this.visible[i]) continue;
      const dx = sx[i] - x, dy = sy[i] - y;
      if (dx * dx + dy * dy <= r2 && depth[i] < bestDepth) {
        bestDepth = depth[i];
        best = i;
      }
    }
    return best;
  }

  // Point i's screen position, or null when behind the camera or off screen.
  screenOf(i) {
    const { sx, sy, w, h } = this.project();
    if (!(sx[i] >= 0 && sx[i] < w && sy[i] >= 0 && sy[i] < h)) return null;
    return { x: sx[i], y: sy[i] };
  }
}

// The colour ramp of viz/palette.h (ramp_color), from the stops the page data carries.
export function ramp(stops, t, out, o) {
  const x = (t > 0 ? Math.min(1, t) : 0) * (stops.length - 1);
  const k = Math.min(stops.length - 2, Math.floor(x)), f = x - k;
  for (let c = 0; c < 3; ++c) out[o + c] = Math.round(stops[k][c] + f * (stops[k + 1][c] - stops[k][c]));
}
