// Small DOM helpers and the widgets' stylesheet (one look for the viewer, the label page and the
// report they sit in: viz/html.cpp's page style, these widgets inside it).
export function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  for (const c of children) e.append(c instanceof Node ? c : String(c));
  return e;
}

export const fmtInt = (v) => Number(v).toLocaleString('en-US');
export const rgbCss = (c) => `rgb(${c[0]},${c[1]},${c[2]})`;

export const kStyle = `
.pm-widget{border:1px solid #d6d6d6;background:#fff;margin:1em 0;font-size:.92em}
.pm-toolbar{display:flex;flex-wrap:wrap;gap:.5em 1em;align-items:center;padding:.45em .6em;border-bottom:1px solid #e2e2e2;background:#f3f3f3}
.pm-toolbar button,.pm-side button.pm-act{font:inherit;border:1px solid #c8c8c8;background:#fff;padding:.2em .65em;border-radius:3px;cursor:pointer;color:#222}
.pm-toolbar button.on,.pm-side button.pm-act.on{background:#2c6fb7;border-color:#2c6fb7;color:#fff}
.pm-toolbar button:disabled{color:#aaa;cursor:default}
.pm-modes{display:inline-flex;gap:.3em}
.pm-count,.pm-status{color:#555}
.pm-main{display:flex;min-height:420px}
.pm-stage{flex:1;position:relative;height:560px;min-width:0;touch-action:none}
.pm-stage canvas{display:block;width:100%;height:100%}
.pm-side{width:240px;border-left:1px solid #e2e2e2;padding:.5em .6em;overflow:auto;max-height:560px}
.pm-legend-title{color:#555;margin:.2em 0 .3em;font-size:.9em}
button.pm-class{display:flex;align-items:center;gap:.45em;width:100%;font:inherit;border:0;background:none;padding:.12em .2em;cursor:pointer;text-align:left;color:#222}
button.pm-class:hover{background:#f3f3f3}
button.pm-class.off{opacity:.35;text-decoration:line-through}
button.pm-class.sel{outline:2px solid #2c6fb7}
.pm-swatch{display:inline-block;width:.95em;height:.95em;border:1px solid rgba(0,0,0,.25);flex:none}
.pm-name{flex:1}.pm-n{color:#777;font-variant-numeric:tabular-nums}
.pm-key{display:flex;gap:.45em;align-items:center;padding:.1em .2em}
.pm-ramp{height:.8em;border:1px solid #ccc}.pm-ramp-ends{display:flex;justify-content:space-between;color:#777;font-size:.85em}
.pm-info{margin-top:.8em;border-top:1px solid #e2e2e2;padding-top:.5em;color:#444}
table.pm-pick{margin:.2em 0;font-size:.95em}table.pm-pick th,table.pm-pick td{padding:.15em .4em}
.pm-note{color:#777;margin:.3em 0}
.pm-box{position:absolute;border:1px dashed #2c6fb7;background:rgba(44,111,183,.08);pointer-events:none;display:none}
.pm-brush{position:absolute;border:1px solid #2c6fb7;border-radius:50%;pointer-events:none;display:none}
.pm-error{color:#b00020;padding:1em}
.pm-keys{color:#666;font-size:.85em;margin-top:.6em}
`;

export function injectStyle() {
  if (document.getElementById('pm-widget-style')) return;
  const s = el('style', { id: 'pm-widget-style' });
  s.textContent = kStyle;
  document.head.appendChild(s);
}
