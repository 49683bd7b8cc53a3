// `pointmaml label` in headless Chromium, as a user: brush and box painting on the suggested
// blocks, undo, a reload that loses nothing, and the support file holding exactly the painted
// labels — served (every change saved by the server) and written (kept in the browser, saved as a
// labels file, applied by the CLI).
'use strict';
const fs = require('fs');
const path = require('path');
const u = require('./util.cjs');

u.skipUnlessReady();
const t = u.runner('web label');
const kClasses = 'wall,floor,chair';

// The screen box of block q's points (after framing it), inset a little.
async function blockBox(page, q) {
  return page.evaluate((q) => {
    const w = window.pointmaml.widgets[0];
    let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
    for (const i of w.blockPoints(q)) {
      const s = w.screenOf(i);
      if (!s) continue;
      x0 = Math.min(x0, s.x); y0 = Math.min(y0, s.y); x1 = Math.max(x1, s.x); y1 = Math.max(y1, s.y);
    }
    const r = w.view.renderer.domElement.getBoundingClientRect();
    return { x0: r.left + x0, y0: r.top + y0, x1: r.left + x1, y1: r.top + y1 };
  }, q);
}

async function brushAcross(page, b, rows = 3) {
  for (let k = 1; k <= rows; ++k) {
    const y = b.y0 + ((b.y1 - b.y0) * k) / (rows + 1);
    await page.mouse.move(b.x0 + 5, y);
    await page.mouse.down();
    for (let s = 1; s <= 12; ++s) await page.mouse.move(b.x0 + 5 + ((b.x1 - b.x0 - 10) * s) / 12, y);
    await page.mouse.up();
  }
}

async function boxSelect(page, b) {
  await page.mouse.move(b.x0 - 2, b.y0 - 2);
  await page.mouse.down();
  await page.mouse.move((b.x0 + b.x1) / 2, (b.y0 + b.y1) / 2, { steps: 5 });
  await page.mouse.move(b.x1 + 2, (b.y0 + b.y1) / 2, { steps: 5 });
  await page.mouse.up();
}

const painted = (page) => page.evaluate(() => window.pointmaml.widgets[0].painted().sort((a, b) => a[0] - b[0]));
const same = (a, b) => a.length === b.length && a.every((p, i) => p[0] === b[i][0] && p[1] === b[i][1]);

async function openLabeler(page, url) {
  await page.goto(url);
  await page.waitForFunction(() => window.pointmaml && window.pointmaml.ready && window.pointmaml.widgets.length === 1, { timeout: 20000 });
  await page.evaluate(() => window.pointmaml.widgets[0].ready);
}

// The support file's points as (x y z label) text lines, sorted, and the painted rows as the same.
function compareSupport(dir, support, rows) {
  u.cli(dir, 'convert', support, 'support.txt');
  const lines = (f) => fs.readFileSync(path.join(dir, f), 'utf8').split('\n').filter((l) => l && !l.startsWith('#'));
  const room = lines('room.txt');
  const got = lines('support.txt').map((l) => { const v = l.trim().split(/\s+/); return `${v[0]} ${v[1]} ${v[2]} ${v[6]}`; }).sort();
  const want = rows.map(([r, l]) => { const v = room[r].trim().split(/\s+/); return `${v[0]} ${v[1]} ${v[2]} ${l}`; }).sort();
  return { ok: got.length === want.length && got.every((g, i) => g === want[i]), got: got.length, want: want.length };
}

async function served(browser, dir, room) {
  const server = await u.start(dir, ['label', room, '--shots', '2', '--out', 'support.ply', '--classes', kClasses, '--serve', '0'],
    /serving (http:\/\/127\.0\.0\.1:\d+\/)/);
  const url = server.match[1];
  const exited = new Promise((r) => server.child.on('exit', (code) => r(code)));
  const { page, blocked, errors } = await u.offlinePage(browser, { allow: [url] });
  try {
    await openLabeler(page, url);
    t.check('served: the page loads with nothing but its own server reachable', blocked.length === 0, blocked.join(' '));

    // Block 1 (pick 1), class wall (key 1), brush; block 2, class floor (key 2), box.
    await page.click('button.pm-block[data-block="0"]');
    await page.keyboard.press('1');
    await page.keyboard.press('b');
    await brushAcross(page, await blockBox(page, 0));
    await page.click('button.pm-block[data-block="1"]');
    await page.keyboard.press('2');
    await page.keyboard.press('x');
    await boxSelect(page, await blockBox(page, 1));
    await page.evaluate(() => window.pointmaml.widgets[0].whenSaved());
    const p1 = await painted(page);
    const walls = p1.filter((p) => p[1] === 0).length, floors = p1.filter((p) => p[1] === 1).length;
    t.check('brush strokes paint points of block 1', walls > 20, `${walls} wall points`);
    t.check('a box paints points of block 2', floors > 20, `${floors} floor points`);
    const status = await page.$eval('.pm-status', (e) => e.textContent);
    t.check('the server confirms each save', status.startsWith('saved'), status);

    // Another stroke, then undo: back to the state before it.
    await page.click('input.pm-context');  // the rest of the scan hidden: nothing in front of the block
    await page.keyboard.press('3');
    await page.keyboard.press('b');
    await brushAcross(page, await blockBox(page, 1), 1);
    const p2 = await painted(page);
    await page.click('button.pm-undo');
    await page.evaluate(() => window.pointmaml.widgets[0].whenSaved());
    const p3 = await painted(page);
    t.check('undo takes the last stroke back', !same(p2, p1) && same(p3, p1), `${p2.length} → ${p3.length} painted`);
    if (process.env.PM_SCREENSHOTS) {
      await page.click('button.pm-block[data-block="0"]');
      await page.screenshot({ path: path.join(process.env.PM_SCREENSHOTS, 'label.png') });
    }

    await page.reload();
    await openLabeler(page, url);
    const p4 = await painted(page);
    t.check('served: nothing painted is lost on a reload', same(p4, p1), `${p4.length} of ${p1.length} painted points back`);
    t.check('no script errors', errors.length === 0, errors.join(' | '));

    await page.click('button.pm-save');  // done: the server stops
    const code = await u.withTimeout(exited, 10, 'label --serve exit');
    t.check('done stops the server cleanly', code === 0, `exit ${code}`);
    const cmp = compareSupport(dir, 'support.ply', p1);
    t.check('served: the support file holds exactly the painted labels', cmp.ok, `${cmp.got} points in the file, ${cmp.want} painted`);
    const info = u.cli(dir, 'info', 'support.ply');
    t.check('the support file names its classes', /classes: wall floor chair/.test(info), info.split('\n').find((l) => l.includes('classes')));
  } finally {
    await page.close();
    server.child.kill();
  }
}

async function written(browser, dir, room) {
  const out = u.cli(dir, 'label', room, '--shots', '2', '--out', 'written.ply', '--classes', kClasses);
  const apply = out.split('\n').map((l) => l.trim()).find((l) => l.startsWith('pointmaml label'));
  t.check('label writes the page and says how to apply its labels', fs.existsSync(path.join(dir, 'written.label.html')) && !!apply, apply);
  const url = 'file://' + path.join(dir, 'written.label.html');
  const { page, blocked } = await u.offlinePage(browser);
  try {
    await page.setOfflineMode(true);
    await openLabeler(page, url);
    await page.click('input.pm-context');  // the rest of the scan hidden: nothing in front of the block
    await page.click('button.pm-block[data-block="1"]');
    await page.keyboard.press('3');
    await brushAcross(page, await blockBox(page, 1));
    const p1 = await painted(page);
    t.check('written: brush strokes paint', p1.length > 20, `${p1.length} painted`);
    await page.reload();
    await openLabeler(page, url);
    const p2 = await painted(page);
    t.check('written: nothing painted is lost on a reload (kept in the browser)', p1.length > 0 && same(p1, p2), `${p2.length} of ${p1.length}`);
    t.check('written: no request leaves the page', blocked.length === 0, blocked.join(' '));

    const cdp = await page.createCDPSession();
    await cdp.send('Browser.setDownloadBehavior', { behavior: 'allow', downloadPath: dir });
    const labels = path.join(dir, 'written.labels.json');
    await page.click('button.pm-save');
    const t0 = Date.now();
    while (!fs.existsSync(labels) && Date.now() - t0 < 10000) await new Promise((r) => setTimeout(r, 100));
    t.check('save labels downloads the labels file', fs.existsSync(labels));
    u.cli(dir, 'label', room, '--shots', '2', '--out', 'written.ply', '--classes', kClasses, '--apply', labels);
    const cmp = compareSupport(dir, 'written.ply', p1);
    t.check('written: the applied support file holds exactly the painted labels', cmp.ok, `${cmp.got} in the file, ${cmp.want} painted`);
    // Labels made for other classes are refused, saying why.
    let refused = '';
    try { u.cli(dir, 'label', room, '--shots', '2', '--out', 'x.ply', '--classes', 'a,b', '--apply', labels); } catch (e) { refused = e.message; }
    t.check('labels of another task are refused with the reason', refused.includes('other classes'), refused.split('\n').find((l) => l.includes('error')));
  } finally {
    await page.close();
  }
}

async function main() {
  const dir = u.tempDir('label');
  const room = u.makeRoom(dir);
  u.cli(dir, 'convert', room, 'room.txt');
  const browser = await u.launch();
  try {
    await served(browser, dir, room);
    await written(browser, dir, room);
  } finally {
    await browser.close();
  }
  t.finish();
}

u.withTimeout(main(), 90, 'label test').catch((e) => {
  console.error(e);
  process.exit(1);
});
