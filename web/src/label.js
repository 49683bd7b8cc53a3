// `pointmaml label`: the scan with its block grid and the k suggested blocks; the user paints
// class labels on the points of those blocks (brush, box, eraser, undo). Every change is kept at
// once: in the browser's localStorage for a written page, on the server (which writes the support
// file atomically) for a served one.
import { decodeBase64, encodeBase64, pointArray } from './payload.js';
import { CloudView, ramp } from './scene.js';
import { el, fmtInt, rgbCss } from './ui.js';

const UNPAINTED = 255;
const kUndoLimit = 500;

export function mountLabeler(root, data) {
  const n = data.shown_points;
  const xyz = pointArray(data, 'xyz', Float32Array, n, 3);
  const rgb = pointArray(data, 'rgb', Uint8Array, n, 3);
  const rows = pointArray(data, 'index', Uint32Array, n);
  const blockOf = pointArray(data, 'block', Uint8Array, n);
  const classes = data.classes, colors = data.colors, blocks = data.blocks;
  const k = blocks.chosen.length;

  // The paintable points (every point of the chosen blocks) and their labels.
  const paintable = [];
  for (let i = 0; i < n; ++i) if (blockOf[i] !== UNPAINTED) paintable.push(i);
  const painted = new Uint8Array(n).fill(UNPAINTED);
  const rowToPoint = new Map();
  for (const i of paintable) rowToPoint.set(rows[i], i);
  const blockTotal = new Array(k).fill(0);
  for (const i of paintable) blockTotal[blockOf[i]]++;

  root.classList.add('pm-widget');
  let tool = 'brush', current = 0, erase = false, through = false, brushRadius = 18;
  const toolButtons = {};
  const toolBar = el('div', { class: 'pm-modes', role: 'group', 'aria-label': 'tool' });
  for (const [t, label, key] of [['orbit', 'orbit', 'O'], ['brush', 'brush', 'B'], ['box', 'box', 'X']]) {
    const b = el('button', { type: 'button', class: 'pm-tool', 'data-tool': t, title: `${label} (${key})` }, label);
    b.addEventListener('click', () => setTool(t));
    toolButtons[t] = b;
    toolBar.appendChild(b);
  }
  const eraseButton = el('button', { type: 'button', class: 'pm-erase', title: 'paint "unlabelled" (E)' }, 'eraser');
  eraseButton.addEventListener('click', () => setErase(!erase));
  const undoButton = el('button', { type: 'button', class: 'pm-undo', title: 'undo (Ctrl+Z)' }, 'undo');
  undoButton.addEventListener('click', () => undo());
  const radiusInput = el('input', { type: 'range', min: '4', max: '80', step: '1', value: String(brushRadius), 'aria-label': 'brush radius' });
  radiusInput.addEventListener('input', () => { brushRadius = Number(radiusInput.value); });
  const contextBox = el('input', { type: 'checkbox', class: 'pm-context', checked: '' });
  contextBox.addEventListener('change', () => {
    for (let i = 0; i < n; ++i) if (blockOf[i] === UNPAINTED) view.visible[i] = contextBox.checked ? 1 : 0;
    view.visibilityChanged();
  });
  const throughBox = el('input', { type: 'checkbox', class: 'pm-through' });
  throughBox.addEventListener('change', () => { through = throughBox.checked; });
  const saveButton = el('button', { type: 'button', class: 'pm-save' }, data.mode === 'serve' ? 'done' : 'save labels');
  saveButton.addEventListener('click', () => (data.mode === 'serve' ? finish() : download()));
  const status = el('span', { class: 'pm-status' }, '');
  const progress = el('span', { class: 'pm-count' }, '');
  const toolbar = el('div', { class: 'pm-toolbar' }, toolBar, eraseButton, undoButton,
    el('label', {}, 'brush ', radiusInput), el('label', {}, contextBox, ' rest of the scan'),
    el('label', {}, throughBox, ' paint hidden points too'), saveButton, progress, status);

  const stage = el('div', { class: 'pm-stage' });
  const boxEl = el('div', { class: 'pm-box' });
  const brushEl = el('div', { class: 'pm-brush' });
  const palette = el('div', { class: 'pm-legend' });
  const blockList = el('div', { class: 'pm-blocks' });
  const side = el('div', { class: 'pm-side' }, palette, blockList,
    el('div', { class: 'pm-keys' }, 'Keys: 1–9, 0 class · B brush · X box · O orbit · E eraser · Ctrl+Z undo. ' +
      'Left-drag paints; right-drag orbits, shift+right-drag pans, wheel zooms.'));
  root.append(toolbar, el('div', { class: 'pm-main' }, stage, side));

  const view = new CloudView(stage, xyz);
  stage.append(boxEl, brushEl);

  // The grid at the floor, the chosen blocks as boxes.
  {
    const s = blocks.size, x0 = blocks.origin[0], y0 = blocks.origin[1], z0 = blocks.zmin, z1 = blocks.zmax;
    const g = [];
    for (let i = 0; i <= blocks.nx; ++i) g.push(x0 + i * s, y0, z0, x0 + i * s, y0 + blocks.ny * s, z0);
    for (let j = 0; j <= blocks.ny; ++j) g.push(x0, y0 + j * s, z0, x0 + blocks.nx * s, y0 + j * s, z0);
    view.addLines(new Float32Array(g), 0x9a9a9a, 0.6);
    const b = [];
    for (const c of blocks.chosen) {
      const ax = x0 + c.bx * s, ay = y0 + c.by * s, bx = ax + s, by = ay + s;
      const corners = [[ax, ay], [bx, ay], [bx, by], [ax, by]];
      for (let q = 0; q < 4; ++q) {
        const [px, py] = corners[q], [qx, qy] = corners[(q + 1) % 4];
        b.push(px, py, z0, qx, qy, z0, px, py, z1, qx, qy, z1, px, py, z0, px, py, z1);
      }
    }
    view.addLines(new Float32Array(b), 0x2c6fb7, 1);
  }

  function baseColor(i, out, o) {
    if (rgb) { out[o] = rgb[3 * i]; out[o + 1] = rgb[3 * i + 1]; out[o + 2] = rgb[3 * i + 2]; }
    else ramp(data.ramp, (xyz[3 * i + 2] - view.lo[2]) / Math.max(1e-6, view.hi[2] - view.lo[2]), out, o);
  }
  function colorPoint(i) {
    const c = view.colors, o = 3 * i;
    if (painted[i] !== UNPAINTED) {
      const col = colors[painted[i]];
      c[o] = col[0]; c[o + 1] = col[1]; c[o + 2] = col[2];
      return;
    }
    baseColor(i, c, o);
    if (blockOf[i] === UNPAINTED) {  // outside the blocks to label: faded
      for (let a = 0; a < 3; ++a) c[o + a] = Math.round(c[o + a] * 0.35 + 255 * 0.65);
    }
  }
  for (let i = 0; i < n; ++i) colorPoint(i);
  view.colorsChanged();

  // ---- palette, blocks, progress ----
  const classButtons = [];
  function buildPalette() {
    palette.textContent = '';
    palette.appendChild(el('div', { class: 'pm-legend-title' }, 'class to paint'));
    classes.forEach((name, c) => {
      const b = el('button', { type: 'button', class: 'pm-class', 'data-class': String(c), title: c < 10 ? `key ${(c + 1) % 10}` : '' },
        el('span', { class: 'pm-swatch', style: `background:${rgbCss(colors[c])}` }), el('span', { class: 'pm-name' }, name),
        el('span', { class: 'pm-n' }, '0'));
      b.addEventListener('click', () => setClass(c));
      classButtons.push(b);
      palette.appendChild(b);
    });
  }
  buildPalette();
  const blockRows = [];
  blockList.appendChild(el('div', { class: 'pm-legend-title' }, `the ${k} blocks to label (${blocks.size} m; click to go there)`));
  blocks.chosen.forEach((c, q) => {
    const r = el('button', { type: 'button', class: 'pm-class pm-block', 'data-block': String(q) },
      el('span', { class: 'pm-name' }, `pick ${q + 1} (block ${c.id})`), el('span', { class: 'pm-n' }, ''));
    r.addEventListener('click', () => frameBlock(q));
    blockRows.push(r);
    blockList.appendChild(r);
  });
  function refreshCounts() {
    const perClass = new Array(classes.length).fill(0), perBlock = new Array(k).fill(0);
    let total = 0;
    for (const i of paintable) {
      if (painted[i] === UNPAINTED) continue;
      perClass[painted[i]]++;
      perBlock[blockOf[i]]++;
      total++;
    }
    classButtons.forEach((b, c) => { b.lastChild.textContent = fmtInt(perClass[c]); });
    blockRows.forEach((r, q) => { r.lastChild.textContent = `${fmtInt(perBlock[q])} / ${fmtInt(blockTotal[q])}`; });
    progress.textContent = `${fmtInt(total)} of ${fmtInt(paintable.length)} block points labelled`;
    undoButton.disabled = undoStack.length === 0;
    return total;
  }
  function frameBlock(q) {
    const c = blocks.chosen[q], s = blocks.size;
    const center = { x: blocks.origin[0] + (c.bx + 0.5) * s, y: blocks.origin[1] + (c.by + 0.5) * s, z: (blocks.zmin + blocks.zmax) / 2 };
    view.frame(Object.assign(view.controls.target.clone(), center), Math.max(s, blocks.zmax - blocks.zmin) * 2);
  }

  function setTool(t) {
    tool = t;
    for (const [name, b] of Object.entries(toolButtons)) b.classList.toggle('on', name === t);
    // Painting tools take the left button; the right one orbits (with shift: pans).
    view.controls.mouseButtons = t === 'orbit' ? { LEFT: 0, MIDDLE: 1, RIGHT: 2 } : { LEFT: null, MIDDLE: 1, RIGHT: 0 };
    brushEl.style.display = 'none';
  }
  function setClass(c) {
    if (c < 0 || c >= classes.length) return;
    current = c;
    setErase(false);
    classButtons.forEach((b, q) => b.classList.toggle('sel', q === c));
  }
  function setErase(on) {
    erase = on;
    eraseButton.classList.toggle('on', on);
  }

  // ---- painting ----
  const undoStack = [];
  let stroke = null;  // Map point → label before this stroke
  let depthGrid = null;
  const kCell = 4;  // px: the front-surface test's resolution
  function buildDepthGrid() {
    const p = view.project();
    const gw = Math.ceil(p.w / kCell) + 1, gh = Math.ceil(p.h / kCell) + 1;
    const grid = new Float32Array(gw * gh).fill(Infinity);
    for (let i = 0; i < n; ++i) {
      if (!(p.depth[i] > 0) || !view.visible[i]) continue;
      const cx = Math.floor(p.sx[i] / kCell), cy = Math.floor(p.sy[i] / kCell);
      if (cx < 0 || cy < 0 || cx >= gw || cy >= gh) continue;
      const o = cy * gw + cx;
      if (p.depth[i] < grid[o]) grid[o] = p.depth[i];
    }
    // The nearest surface around each cell: gaps between a front surface's points do not show the back.
    const near = new Float32Array(gw * gh).fill(Infinity);
    for (let y = 0; y < gh; ++y) {
      for (let x = 0; x < gw; ++x) {
        let m = Infinity;
        for (let dy = -1; dy <= 1; ++dy) {
          for (let dx = -1; dx <= 1; ++dx) {
            const xx = x + dx, yy = y + dy;
            if (xx >= 0 && yy >= 0 && xx < gw && yy < gh && grid[yy * gw + xx] < m) m = grid[yy * gw + xx];
          }
        }
        near[y * gw + x] = m;
      }
    }
    depthGrid = { near, gw, gh, tol: Math.max(0.03, 3 * view.pointSize) };
  }
  function inFront(i, p) {
    if (through) return true;
    const cx = Math.floor(p.sx[i] / kCell), cy = Math.floor(p.sy[i] / kCell);
    return p.depth[i] <= depthGrid.near[cy * depthGrid.gw + cx] + depthGrid.tol;
  }
  function setLabel(i, label) {
    if (painted[i] === label) return;
    if (!stroke.has(i)) stroke.set(i, painted[i]);
    painted[i] = label;
    colorPoint(i);
  }
  function paintWhere(test) {
    const p = view.project();
    const label = erase ? UNPAINTED : current;
    for (const i of paintable) {
      if (!(p.depth[i] > 0) || !test(p.sx[i], p.sy[i]) || !inFront(i, p)) continue;
      setLabel(i, label);
    }
    view.colorsChanged();
  }
  function beginStroke() {
    stroke = new Map();
    buildDepthGrid();
  }
  function endStroke() {
    if (stroke && stroke.size > 0) {
      const idx = Int32Array.from(stroke.keys()), old = Uint8Array.from(stroke.values());
      undoStack.push({ idx, old });
      if (undoStack.length > kUndoLimit) undoStack.shift();
      changed();
    }
    stroke = null;
  }
  function undo() {
    const s = undoStack.pop();
    if (!s) return;
    for (let q = 0; q < s.idx.length; ++q) {
      painted[s.idx[q]] = s.old[q];
      colorPoint(s.idx[q]);
    }
    view.colorsChanged();
    changed();
  }

  const canvas = view.renderer.domElement;
  const local = (e) => { const r = canvas.getBoundingClientRect(); return { x: e.clientX - r.left, y: e.clientY - r.top }; };
  let boxStart = null;
  canvas.addEventListener('pointerdown', (e) => {
    if (e.button !== 0 || tool === 'orbit') return;
    const p = local(e);
    beginStroke();
    if (tool === 'brush') paintWhere((x, y) => (x - p.x) ** 2 + (y - p.y) ** 2 <= brushRadius ** 2);
    else boxStart = p;
    canvas.setPointerCapture(e.pointerId);
  });
  canvas.addEventListener('pointermove', (e) => {
    const p = local(e);
    if (tool === 'brush') {
      Object.assign(brushEl.style, { display: 'block', left: `${p.x - brushRadius}px`, top: `${p.y - brushRadius}px`,
        width: `${2 * brushRadius}px`, height: `${2 * brushRadius}px` });
      if (stroke) paintWhere((x, y) => (x - p.x) ** 2 + (y - p.y) ** 2 <= brushRadius ** 2);
    } else if (tool === 'box' && boxStart) {
      Object.assign(boxEl.style, { display: 'block', left: `${Math.min(p.x, boxStart.x)}px`, top: `${Math.min(p.y, boxStart.y)}px`,
        width: `${Math.abs(p.x - boxStart.x)}px`, height: `${Math.abs(p.y - boxStart.y)}px` });
    }
  });
  canvas.addEventListener('pointerleave', () => { brushEl.style.display = 'none'; });
  canvas.addEventListener('pointerup', (e) => {
    if (!stroke) return;
    if (tool === 'box' && boxStart) {
      const p = local(e);
      const x0 = Math.min(p.x, boxStart.x), x1 = Math.max(p.x, boxStart.x), y0 = Math.min(p.y, boxStart.y), y1 = Math.max(p.y, boxStart.y);
      paintWhere((x, y) => x >= x0 && x <= x1 && y >= y0 && y <= y1);
      boxStart = null;
      boxEl.style.display = 'none';
    }
    endStroke();
  });
  root.tabIndex = 0;
  const onKey = (e) => {
    // Typing into a text field is not a shortcut; a checkbox or slider with focus does not take keys.
    if (e.target instanceof HTMLInputElement && !['checkbox', 'range'].includes(e.target.type)) return;
    if ((e.ctrlKey || e.metaKey) && e.key === 'z') { undo(); e.preventDefault(); return; }
    if (/^[0-9]$/.test(e.key)) setClass((Number(e.key) + 9) % 10);
    else if (e.key === 'b') setTool('brush');
    else if (e.key === 'x') setTool('box');
    else if (e.key === 'o') setTool('orbit');
    else if (e.key === 'e') setErase(!erase);
  };
  document.addEventListener('keydown', onKey);

  // ---- keeping the labels ----
  // The state as the server and `pointmaml label --apply` read it: scan rows and class indices.
  function state() {
    const r = [], l = [];
    for (const i of paintable) if (painted[i] !== UNPAINTED) { r.push(rows[i]); l.push(painted[i]); }
    return { rows: encodeBase64(Uint32Array.from(r)), labels: encodeBase64(Uint16Array.from(l)), count: r.length };
  }
  function restore(s) {
    if (!s || !s.rows) return 0;
    const r = decodeBase64(s.rows, Uint32Array, 'rows'), l = decodeBase64(s.labels, Uint16Array, 'labels');
    let kept = 0;
    for (let q = 0; q < r.length && q < l.length; ++q) {
      const i = rowToPoint.get(r[q]);
      if (i === undefined || l[q] >= classes.length) continue;
      painted[i] = l[q];
      colorPoint(i);
      kept++;
    }
    view.colorsChanged();
    return kept;
  }
  const storageKey = `pointmaml-label:${data.storage_key}`;
  let saveTimer = null, timerPending = false, saving = Promise.resolve(), saves = 0;
  const whenSaved = async () => {
    while (timerPending) await new Promise((r) => setTimeout(r, 30));
    await saving;
  };
  function changed() {
    refreshCounts();
    if (data.mode === 'serve') {
      clearTimeout(saveTimer);
      status.textContent = 'saving…';
      timerPending = true;
      saveTimer = setTimeout(() => {
        timerPending = false;
        saving = saving.then(pushToServer);
      }, 150);
    } else {
      try {
        localStorage.setItem(storageKey, JSON.stringify(state()));
        status.textContent = 'kept in this browser';
        saves++;
      } catch (e) {
        status.textContent = `not kept: this browser refused to store the labels (${e.name}); use pointmaml label --serve`;
      }
    }
  }
  async function pushToServer() {
    const s = state();
    try {
      const r = await fetch('labels', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(s) });
      const reply = await r.json();
      if (!r.ok) throw new Error(reply.error || r.statusText);
      saves++;
      status.textContent = `saved ${fmtInt(reply.saved)} labelled points to ${reply.file}`;
    } catch (e) {
      status.textContent = `NOT saved: ${e.message}`;
    }
  }
  function download() {
    const s = state();
    const file = Object.assign({ format: 'pointmaml-labels', version: 1 }, data.labels_header, { rows: s.rows, labels: s.labels });
    const a = el('a', { href: URL.createObjectURL(new Blob([JSON.stringify(file)], { type: 'application/json' })), download: data.labels_name });
    document.body.appendChild(a);
    a.click();
    a.remove();
    status.textContent = `downloaded ${data.labels_name}: now run  ${data.apply_command}`;
  }
  async function finish() {
    await whenSaved();
    try {
      await fetch('quit', { method: 'POST' });
      status.textContent = `done: the support file is ${data.out}; the server has stopped`;
    } catch (e) {
      status.textContent = `could not reach the server: ${e.message}`;
    }
  }

  setTool('brush');
  setClass(0);
  const ready = (async () => {
    let restored = 0;
    if (data.mode === 'serve') {
      try {
        const r = await fetch('labels');
        restored = restore(await r.json());
        status.textContent = restored ? `${fmtInt(restored)} labelled points from ${data.out}` : 'every change is saved to ' + data.out;
      } catch (e) {
        status.textContent = `could not read the saved labels: ${e.message}`;
      }
    } else {
      try { restored = restore(JSON.parse(localStorage.getItem(storageKey) || 'null')); } catch (e) { restored = 0; }
      status.textContent = restored ? `${fmtInt(restored)} labelled points restored from this browser` : 'changes are kept in this browser; save labels when done';
    }
    refreshCounts();
    return restored;
  })();

  const api = {
    view, data, ready, setTool, setClass, setErase, undo,
    get saves() { return saves; },
    get undoDepth() { return undoStack.length; },
    get tool() { return tool; },
    get currentClass() { return current; },
    whenSaved,
    paintedCount: () => refreshCounts(),
    painted: () => paintable.filter((i) => painted[i] !== UNPAINTED).map((i) => [rows[i], painted[i]]),
    blockPoints: (q) => paintable.filter((i) => blockOf[i] === q),
    screenOf: (i) => view.screenOf(i),
    frameBlock,
  };
  root.pm = api;
  return api;
}
