// node web/screenshots.cjs OUT_DIR: the README's pictures of the viewer and the label page, made
// from a synthetic room (PM_CLI: the pointmaml binary; NODE_PATH: the build's web/node_modules).
'use strict';
const fs = require('fs');
const path = require('path');
const u = require('./test/util.cjs');

async function main() {
  const outDir = path.resolve(process.argv[2] || '.');
  u.skipUnlessReady();
  const dir = u.tempDir('shots');
  u.cli(dir, '-q', 'synth', '--out', 'raw', '--areas', '1', '--rooms-per-area', '1', '--density', '250', '--seed', '3');
  u.cli(dir, '-q', 'prepare', '--s3dis', 'raw', '--out', 'prep');
  const room = path.join(dir, 'prep', fs.readdirSync(path.join(dir, 'prep')).find((f) => f.endsWith('.npy')));
  u.cli(dir, 'convert', room, 'room.txt');
  const truth = fs.readFileSync(path.join(dir, 'room.txt'), 'utf8').split('\n').filter((l) => l && !l.startsWith('#'))
    .map((l) => Number(l.trim().split(/\s+/)[6]));
  const browser = await u.launch();
  try {
    // The viewer: truth colours, the ceiling hidden from the legend, a point picked.
    u.cli(dir, 'view', room, '--out', 'view.html');
    const { page } = await u.offlinePage(browser);
    await page.setViewport({ width: 1000, height: 720 });
    await page.goto('file://' + path.join(dir, 'view.html'));
    await page.waitForFunction(() => window.pointmaml && window.pointmaml.ready);
    await page.click('button[data-mode="truth"]');
    await page.click('button.pm-class[data-class="0"]');
    const s = await page.evaluate(() => {
      const w = window.pointmaml.widgets[0];
      const r = w.view.renderer.domElement.getBoundingClientRect();
      for (let i = 0; i < w.data.shown_points; i += 13) {
        const p = w.screenOf(i);
        if (p && w.view.visible[i] && p.x > 300 && p.x < 420 && p.y > 250 && p.y < 330) return { x: r.left + p.x, y: r.top + p.y };
      }
      return { x: r.left + 350, y: r.top + 280 };
    });
    await page.mouse.click(s.x, s.y);
    const view = await page.$('.pm-widget');
    await view.screenshot({ path: path.join(outDir, 'viewer.png') });

    // The label page: two of its five blocks partly labelled (here with the room's own labels).
    u.cli(dir, 'label', room, '--shots', '5', '--out', 'support.ply');
    const url = 'file://' + path.join(dir, 'support.label.html');
    await page.goto(url);
    await page.waitForFunction(() => window.pointmaml && window.pointmaml.ready);
    await page.evaluate((truth) => {
      const w = window.pointmaml.widgets[0];
      const rows = [], labels = [];
      const idx = w.data.index;  // base64 rows of the shown points
      const bin = atob(idx), bytes = new Uint8Array(bin.length);
      for (let k = 0; k < bin.length; ++k) bytes[k] = bin.charCodeAt(k);
      const shownRows = new Uint32Array(bytes.buffer);
      for (const q of [0, 1]) {
        const pts = w.blockPoints(q);
        for (const i of q === 0 ? pts : pts.filter((_, k) => k % 2 === 0)) { rows.push(shownRows[i]); labels.push(truth[shownRows[i]]); }
      }
      const b64 = (a) => { const b = new Uint8Array(a.buffer); let s = ''; for (const c of b) s += String.fromCharCode(c); return btoa(s); };
      localStorage.setItem(`pointmaml-label:${w.data.storage_key}`, JSON.stringify({ rows: b64(Uint32Array.from(rows)), labels: b64(Uint16Array.from(labels)) }));
    }, truth);
    await page.reload();
    await page.waitForFunction(() => window.pointmaml && window.pointmaml.ready);
    await page.evaluate(() => window.pointmaml.widgets[0].ready);
    await page.click('button.pm-block[data-block="0"]');
    const label = await page.$('.pm-widget');
    await label.screenshot({ path: path.join(outDir, 'label.png') });
    console.log(`wrote ${path.join(outDir, 'viewer.png')} and ${path.join(outDir, 'label.png')}`);
  } finally {
    await browser.close();
  }
}

main().catch((e) => { console.error(e); process.exit(1); });
