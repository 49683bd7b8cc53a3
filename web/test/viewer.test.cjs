// `pointmaml view` in headless Chromium, network cut: the page renders the cloud, the colour modes
// change the picture, a legend toggle hides its class, a click shows the point's label and confidence.
'use strict';
const fs = require('fs');
const path = require('path');
const u = require('./util.cjs');

u.skipUnlessReady();
const t = u.runner('web viewer');

// A prediction as `pointmaml segment` writes it (label + confidence per point, class names in the
// sidecar), made from the room's truth: every 4th point wrong.
function writePrediction(dir, room) {
  u.cli(dir, 'convert', room, 'room.txt');
  const lines = fs.readFileSync(path.join(dir, 'room.txt'), 'utf8').split('\n').filter((l) => l && !l.startsWith('#'));
  const truth = [], pred = [], conf = [];
  const body = lines.map((l, i) => {
    const v = l.trim().split(/\s+/);
    const y = Number(v[6]);
    const p = i % 4 === 0 ? (y + 1) % 13 : y;
    const c = 0.3 + 0.7 * (((i * 7919) % 100) / 100);
    truth.push(y); pred.push(p); conf.push(c);
    return `${v[0]} ${v[1]} ${v[2]} ${v[3]} ${v[4]} ${v[5]} ${p} ${c.toFixed(4)}`;
  });
  const header = ['ply', 'format ascii 1.0', `element vertex ${lines.length}`, 'property float x', 'property float y', 'property float z',
    'property uchar red', 'property uchar green', 'property uchar blue', 'property int label', 'property float confidence', 'end_header'];
  fs.writeFileSync(path.join(dir, 'room.labels.ply'), header.concat(body).join('\n') + '\n');
  const classes = ['ceiling', 'floor', 'wall', 'beam', 'column', 'window', 'door', 'table', 'chair', 'sofa', 'bookcase', 'board', 'clutter'];
  fs.writeFileSync(path.join(dir, 'room.labels.ply.pointmaml.json'), JSON.stringify({ class_names: classes }));
  return { truth, pred, conf, classes };
}

async function main() {
  const dir = u.tempDir('viewer');
  const room = u.makeRoom(dir);
  const ref = writePrediction(dir, room);
  const out = u.cli(dir, 'view', room, '--pred', 'room.labels.ply', '--out', 'view.html');
  t.check('view writes the page', fs.existsSync(path.join(dir, 'view.html')), out.trim());

  const browser = await u.launch();
  try {
    const { page, blocked, errors } = await u.offlinePage(browser);
    await page.setOfflineMode(true);
    await page.goto('file://' + path.join(dir, 'view.html'));
    await page.waitForFunction(() => window.pointmaml && window.pointmaml.ready && window.pointmaml.widgets.length === 1, { timeout: 20000 });
    await page.waitForFunction(() => window.pointmaml.widgets[0].view.frames > 0, { timeout: 20000 });
    t.check('the page loads with the network disabled: no request leaves it', blocked.length === 0, blocked.join(' '));
    t.check('no script errors', errors.length === 0, errors.join(' | '));

    const first = await u.canvasPixels(page);
    const drawn = u.nonBackground(first);
    t.check('the canvas is not blank', drawn > 2000, `${drawn} of ${first.w * first.h} pixels drawn`);
    const count = await page.$eval('.pm-count', (e) => e.textContent);
    t.check('the point count is shown', count.includes('8,099') || /\d/.test(count), count);

    // Each colour mode gives another picture.
    let prev = first;
    for (const mode of ['truth', 'rgb', 'errors', 'confidence', 'pred']) {
      await page.click(`button[data-mode="${mode}"]`);
      const px = await u.canvasPixels(page);
      const changed = u.differing(prev, px);
      t.check(`switching to ${mode} changes the pixels`, changed > 500, `${changed} pixels changed`);
      prev = px;
    }

    // A legend toggle hides its class (truth mode: flat class colours).
    await page.click('button[data-mode="truth"]');
    const data = await page.evaluate(() => ({ colors: window.pointmaml.widgets[0].data.colors }));
    const wall = 2;
    const before = u.countColor(await u.canvasPixels(page), data.colors[wall]);
    await page.click(`button.pm-class[data-class="${wall}"]`);
    const hiddenPx = await u.canvasPixels(page);
    const after = u.countColor(hiddenPx, data.colors[wall]);
    t.check('a legend toggle hides its class', before > 500 && after === 0, `wall pixels ${before} → ${after}`);
    t.check('the other classes stay', u.nonBackground(hiddenPx) > 1000, `${u.nonBackground(hiddenPx)} pixels drawn`);
    const off = await page.$eval(`button.pm-class[data-class="${wall}"]`, (e) => e.classList.contains('off'));
    t.check('the legend marks the hidden class', off);
    await page.click(`button.pm-class[data-class="${wall}"]`);
    const back = u.countColor(await u.canvasPixels(page), data.colors[wall]);
    t.check('toggling again shows it again', back === before, `${back} vs ${before}`);

    // Picking: click on a drawn point; the panel names its label and confidence as the files say.
    const target = await page.evaluate(() => {
      const w = window.pointmaml.widgets[0];
      for (let i = 0; i < w.data.shown_points; i += 97) {
        const s = w.screenOf(i);
        if (s && s.x > 100 && s.y > 100 && s.x < 700 && s.y < 460) return s;
      }
      return null;
    });
    const box = await page.$eval('canvas.pm-canvas', (c) => { const r = c.getBoundingClientRect(); return { x: r.left, y: r.top }; });
    await page.mouse.click(box.x + target.x, box.y + target.y);
    await page.waitForSelector('table.pm-pick', { timeout: 5000 });
    const picked = await page.evaluate(() => {
      const w = window.pointmaml.widgets[0];
      const i = w.lastPick;
      const rowIndex = Number(document.querySelector('table.pm-pick tr td').textContent.replace(/,/g, ''));
      return { i, row: rowIndex, truth: document.querySelector('tr.pm-truth td').textContent,
        pred: document.querySelector('tr.pm-pred td').textContent, conf: document.querySelector('tr.pm-conf td').textContent };
    });
    t.check('picking a point shows its truth label', picked.i >= 0 && picked.truth === ref.classes[ref.truth[picked.row]],
      `point ${picked.row}: shown ${picked.truth}, file says ${ref.classes[ref.truth[picked.row]]}`);
    t.check('… its predicted label', picked.pred === ref.classes[ref.pred[picked.row]], `${picked.pred}`);
    t.check('… and its confidence', Math.abs(Number(picked.conf) - ref.conf[picked.row]) <= 0.006,
      `shown ${picked.conf}, file says ${ref.conf[picked.row].toFixed(4)}`);
    if (process.env.PM_SCREENSHOTS) {
      await page.click('button[data-mode="pred"]');
      await page.screenshot({ path: path.join(process.env.PM_SCREENSHOTS, 'viewer.png') });
    }
    await page.close();

    // A cloud larger than --max-points: a subsample, its size on the page.
    u.cli(dir, 'view', room, '--max-points', '3000', '--out', 'small.html');
    const p2 = await u.offlinePage(browser);
    await p2.page.goto('file://' + path.join(dir, 'small.html'));
    await p2.page.waitForFunction(() => window.pointmaml && window.pointmaml.ready, { timeout: 20000 });
    const text = await p2.page.$eval('.pm-count', (e) => e.textContent);
    const total = ref.truth.length.toLocaleString('en-US');
    t.check('a subsampled cloud shows how many of its points are drawn', text.includes(`showing 3,000 of ${total}`),
      `${text} (the room has ${total} points)`);
  } finally {
    await browser.close();
  }
  t.finish();
}

u.withTimeout(main(), 60, 'viewer test').catch((e) => {
  console.error(e);
  process.exit(1);
});
