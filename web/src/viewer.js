// `pointmaml view` and the report's scans: a cloud coloured by rgb, truth, prediction, errors or
// confidence; classes toggled in the legend; a clicked point's label and confidence.
import { NO_LABEL, pointArray } from './payload.js';
import { CloudView, ramp } from './scene.js';
import { el, fmtInt, rgbCss } from './ui.js';

const kModes = [
  ['rgb', 'colour'],
  ['truth', 'truth'],
  ['pred', 'prediction'],
  ['errors', 'errors'],
  ['confidence', 'confidence'],
];

export function mountViewer(root, data) {
  const n = data.shown_points;
  const xyz = pointArray(data, 'xyz', Float32Array, n, 3);
  const rgb = pointArray(data, 'rgb', Uint8Array, n, 3);
  const truth = pointArray(data, 'truth', Uint16Array, n);
  const pred = pointArray(data, 'pred', Uint16Array, n);
  const conf = pointArray(data, 'confidence', Uint8Array, n);
  const rows = pointArray(data, 'index', Uint32Array, n);
  const classes = data.classes || [];
  const colors = data.colors || [];
  const hidden = new Set();

  root.classList.add('pm-widget');
  const modeBar = el('div', { class: 'pm-modes', role: 'group', 'aria-label': 'colour by' });
  const available = {
    rgb: true,
    truth: !!truth,
    pred: !!pred,
    errors: !!(truth && pred),
    confidence: !!conf,
  };
  const modeButtons = {};
  for (const [mode, label] of kModes) {
    const b = el('button', { class: 'pm-mode', 'data-mode': mode, type: 'button' }, label);
    if (!available[mode]) {
      b.disabled = true;
      b.title = mode === 'errors' ? 'needs truth and prediction' : `the cloud has no ${label}`;
    }
    b.addEventListener('click', () => setMode(mode));
    modeButtons[mode] = b;
    modeBar.appendChild(b);
  }
  const sizeInput = el('input', { type: 'range', min: '0.2', max: '4', step: '0.1', value: '1', class: 'pm-size', 'aria-label': 'point size' });
  const resetButton = el('button', { type: 'button', class: 'pm-reset' }, 'reset view');
  const count = el('span', { class: 'pm-count' },
    data.shown_points === data.total_points
      ? `${fmtInt(data.total_points)} points`
      : `showing ${fmtInt(data.shown_points)} of ${fmtInt(data.total_points)} points (uniform subsample)`);
  const toolbar = el('div', { class: 'pm-toolbar' }, modeBar, el('label', { class: 'pm-sizebox' }, 'size ', sizeInput), resetButton, count);
  const stage = el('div', { class: 'pm-stage' });
  const legend = el('div', { class: 'pm-legend' });
  const info = el('div', { class: 'pm-info' }, 'Click a point to see its label and confidence. Drag: orbit, right-drag or shift: pan, wheel: zoom.');
  const side = el('div', { class: 'pm-side' }, legend, info);
  root.append(toolbar, el('div', { class: 'pm-main' }, stage, side));

  const view = new CloudView(stage, xyz);
  const baseSize = view.pointSize;
  sizeInput.addEventListener('input', () => view.setPointSize(baseSize * Number(sizeInput.value)));
  resetButton.addEventListener('click', () => view.resetCamera());

  // The labelling that legend toggles act on: the truth in truth mode, else the prediction.
  let mode = 'rgb';
  const activeLabels = () => (mode === 'truth' ? truth || pred : pred || truth);

  function paint() {
    const c = view.colors;
    const unknown = data.unknown_color, correct = data.correct_color, wrong = data.wrong_color;
    const put = (i, col) => { c[3 * i] = col[0]; c[3 * i + 1] = col[1]; c[3 * i + 2] = col[2]; };
    const classColor = (l) => (l !== NO_LABEL && l < colors.length ? colors[l] : unknown);
    for (let i = 0; i < n; ++i) {
      if (mode === 'rgb') {
        if (rgb) put(i, [rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2]]);
        else ramp(data.ramp, (xyz[3 * i + 2] - view.lo[2]) / Math.max(1e-6, view.hi[2] - view.lo[2]), c, 3 * i);
      } else if (mode === 'truth') put(i, classColor(truth[i]));
      else if (mode === 'pred') put(i, classColor(pred[i]));
      else if (mode === 'errors') put(i, truth[i] === NO_LABEL ? unknown : truth[i] === pred[i] ? correct : wrong);
      else ramp(data.ramp, conf[i] / 255, c, 3 * i);
    }
    view.colorsChanged();
  }

  function applyVisibility() {
    const labels = activeLabels();
    for (let i = 0; i < n; ++i) view.visible[i] = labels && hidden.has(labels[i]) ? 0 : 1;
    view.visibilityChanged();
  }

  function buildLegend() {
    legend.textContent = '';
    const labels = activeLabels();
    if (!labels || classes.length === 0) {
      legend.appendChild(el('p', { class: 'pm-note' }, 'no labels in this cloud'));
      return;
    }
    const counts = new Array(classes.length).fill(0);
    for (let i = 0; i < n; ++i) if (labels[i] < classes.length) counts[labels[i]]++;
    legend.appendChild(el('div', { class: 'pm-legend-title' }, labels === truth ? 'truth (click to hide)' : 'prediction (click to hide)'));
    classes.forEach((name, k) => {
      if (counts[k] === 0) return;
      const item = el('button', { type: 'button', class: 'pm-class' + (hidden.has(k) ? ' off' : ''), 'data-class': String(k), title: `show/hide ${name}` },
        el('span', { class: 'pm-swatch', style: `background:${rgbCss(colors[k] || data.unknown_color)}` }),
        el('span', { class: 'pm-name' }, name), el('span', { class: 'pm-n' }, fmtInt(counts[k])));
      item.addEventListener('click', () => toggleClass(k));
      legend.appendChild(item);
    });
    if (mode === 'errors') {
      legend.appendChild(el('div', { class: 'pm-legend-title' }, 'colours'));
      legend.appendChild(el('div', { class: 'pm-key' }, el('span', { class: 'pm-swatch', style: `background:${rgbCss(data.correct_color)}` }), 'correct'));
      legend.appendChild(el('div', { class: 'pm-key' }, el('span', { class: 'pm-swatch', style: `background:${rgbCss(data.wrong_color)}` }), 'wrong'));
    } else if (mode === 'confidence') {
      const stops = data.ramp.map((s, k) => `${rgbCss(s)} ${(100 * k) / (data.ramp.length - 1)}%`).join(',');
      legend.appendChild(el('div', { class: 'pm-legend-title' }, 'confidence'));
      legend.appendChild(el('div', { class: 'pm-ramp', style: `background:linear-gradient(90deg,${stops})` }));
      legend.appendChild(el('div', { class: 'pm-ramp-ends' }, el('span', {}, '0'), el('span', {}, '1')));
    }
  }

  function setMode(m) {
    if (!available[m]) return;
    mode = m;
    for (const [k, b] of Object.entries(modeButtons)) b.classList.toggle('on', k === m);
    paint();
    applyVisibility();
    buildLegend();
  }

  function toggleClass(k) {
    if (hidden.has(k)) hidden.delete(k);
    else hidden.add(k);
    applyVisibility();
    buildLegend();
  }

  const name = (l) => (l === NO_LABEL ? '—' : l < classes.length ? classes[l] : `class ${l}`);
  let lastPick = -1;
  function showPick(i) {
    lastPick = i;
    info.textContent = '';
    if (i < 0) {
      info.appendChild(el('p', { class: 'pm-note' }, 'no point there'));
      return;
    }
    const row = (k, v, cls) => el('tr', cls ? { class: cls } : {}, el('th', {}, k), el('td', {}, v));
    const x = xyz[3 * i] + data.center[0] + data.origin[0], y = xyz[3 * i + 1] + data.center[1] + data.origin[1],
      z = xyz[3 * i + 2] + data.center[2] + data.origin[2];
    const t = el('table', { class: 'pm-pick' },
      row('point', fmtInt(rows[i])),
      row('x y z', `${x.toFixed(3)} ${y.toFixed(3)} ${z.toFixed(3)}`));
    if (rgb) t.appendChild(row('rgb', `${rgb[3 * i]} ${rgb[3 * i + 1]} ${rgb[3 * i + 2]}`));
    if (truth) t.appendChild(row('truth', name(truth[i]), 'pm-truth'));
    if (pred) t.appendChild(row('prediction', name(pred[i]), 'pm-pred'));
    if (conf) t.appendChild(row('confidence', (conf[i] / 255).toFixed(2), 'pm-conf'));
    info.appendChild(t);
  }

  let down = null;
  view.renderer.domElement.addEventListener('pointerdown', (e) => { down = { x: e.clientX, y: e.clientY }; });
  view.renderer.domElement.addEventListener('pointerup', (e) => {
    if (!down || Math.hypot(e.clientX - down.x, e.clientY - down.y) > 4) return;
    const r = view.renderer.domElement.getBoundingClientRect();
    showPick(view.pick(e.clientX - r.left, e.clientY - r.top));
  });

  setMode(pred ? 'pred' : truth && !rgb ? 'truth' : 'rgb');

  // For scripts and tests: the page's state, no private access needed.
  const api = {
    view, data, setMode, toggleClass,
    get mode() { return mode; },
    get lastPick() { return lastPick; },
    labelsOf: (i) => ({ truth: truth ? name(truth[i]) : null, pred: pred ? name(pred[i]) : null, confidence: conf ? conf[i] / 255 : null }),
    screenOf: (i) => view.screenOf(i),
  };
  root.pm = api;
  return api;
}
