// Shared by the browser tests: headless Debian Chromium (WebGL through SwiftShader) driven by
// puppeteer-core, with every network request refused, and the pointmaml CLI for the test data.
'use strict';
const { execFileSync, spawn } = require('child_process');
const fs = require('fs');
const os = require('os');
const path = require('path');

const kChromium = process.env.PM_CHROMIUM || '/usr/bin/chromium';
const kCli = process.env.PM_CLI;

function skipUnlessReady() {
  if (!fs.existsSync(kChromium)) {
    console.log(`SKIP: ${kChromium} not installed (bash scripts/install-deps.sh --test)`);
    process.exit(77);
  }
  if (!kCli || !fs.existsSync(kCli)) {
    console.error(`expected PM_CLI to name the pointmaml binary, got '${kCli}'`);
    process.exit(1);
  }
}

function tempDir(name) {
  const d = fs.mkdtempSync(path.join(os.tmpdir(), `pm_web_${name}_`));
  process.on('exit', () => { if (!process.env.PM_KEEP) fs.rmSync(d, { recursive: true, force: true }); });
  return d;
}

// Runs `pointmaml args` in `cwd`; its output (throws with it on failure).
function cli(cwd, ...args) {
  try {
    return execFileSync(kCli, args, { cwd, encoding: 'utf8', stdio: ['ignore', 'pipe', 'pipe'] });
  } catch (e) {
    throw new Error(`pointmaml ${args.join(' ')} failed (${e.status}):\n${e.stdout}\n${e.stderr}`);
  }
}

// Starts `pointmaml args` in the background; resolves with the child once a line matches `ready`.
function start(cwd, args, ready) {
  const child = spawn(kCli, args, { cwd, stdio: ['ignore', 'pipe', 'pipe'] });
  let out = '';
  return new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`pointmaml ${args.join(' ')}: no '${ready}' within 30 s:\n${out}`)), 30000);
    const look = (d) => {
      out += d;
      const m = out.match(ready);
      if (m) { clearTimeout(timer); resolve({ child, match: m, output: () => out }); }
    };
    child.stdout.on('data', look);
    child.stderr.on('data', look);
    child.on('exit', (code) => { clearTimeout(timer); reject(new Error(`pointmaml ${args.join(' ')} exited ${code}:\n${out}`)); });
  });
}

// A small labelled room in `dir` (synth → prepare): its .npy path.
function makeRoom(dir) {
  cli(dir, '-q', 'synth', '--out', 'raw', '--areas', '1', '--rooms-per-area', '1', '--density', '60', '--seed', '1');
  cli(dir, '-q', 'prepare', '--s3dis', 'raw', '--out', 'prep');
  const npy = fs.readdirSync(path.join(dir, 'prep')).find((f) => f.endsWith('.npy'));
  return path.join(dir, 'prep', npy);
}

async function launch() {
  const puppeteer = require('puppeteer-core');
  return puppeteer.launch({
    executablePath: kChromium,
    headless: true,
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist',
      '--disable-quic', '--no-first-run', '--disable-background-networking', '--disable-component-update', '--disable-sync',
      '--disable-dev-shm-usage'],
  });
}

// A page on which every request but the page's own file / the local server is refused and counted.
async function offlinePage(browser, { allow = [] } = {}) {
  const page = await browser.newPage();
  await page.setViewport({ width: 1100, height: 760 });
  const blocked = [];
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  await page.setRequestInterception(true);
  page.on('request', (r) => {
    const u = r.url();
    if (u.startsWith('file:') || u.startsWith('data:') || u.startsWith('blob:') || allow.some((a) => u.startsWith(a))) r.continue();
    else { blocked.push(u); r.abort('internetdisconnected'); }
  });
  return { page, blocked, errors };
}

// Pixels of the page's WebGL canvas (read back in the page): {w, h, data: number[] rgba}.
async function canvasPixels(page, selector = 'canvas.pm-canvas') {
  return page.evaluate(async (sel) => {
    await new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r)));
    const c = document.querySelector(sel);
    const t = document.createElement('canvas');
    t.width = c.width;
    t.height = c.height;
    const g = t.getContext('2d');
    g.drawImage(c, 0, 0);
    return { w: t.width, h: t.height, data: Array.from(g.getImageData(0, 0, t.width, t.height).data) };
  }, selector);
}

function countColor(px, rgb) {
  let n = 0;
  for (let i = 0; i < px.data.length; i += 4) if (px.data[i] === rgb[0] && px.data[i + 1] === rgb[1] && px.data[i + 2] === rgb[2]) n++;
  return n;
}

function nonBackground(px) {
  let n = 0;
  for (let i = 0; i < px.data.length; i += 4) if (px.data[i] !== 255 || px.data[i + 1] !== 255 || px.data[i + 2] !== 255) n++;
  return n;
}

function differing(a, b) {
  let n = 0;
  for (let i = 0; i < a.data.length; i += 4) {
    if (a.data[i] !== b.data[i] || a.data[i + 1] !== b.data[i + 1] || a.data[i + 2] !== b.data[i + 2]) n++;
  }
  return n;
}

// A tiny test runner: named checks, each failure reported, exit code 1 if any failed.
function runner(name) {
  const results = [];
  return {
    check(what, ok, detail = '') {
      results.push({ what, ok });
      console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}${detail ? ` (${detail})` : ''}`);
    },
    finish() {
      const failed = results.filter((r) => !r.ok).length;
      console.log(`${name}: ${results.length - failed} passed, ${failed} failed`);
      process.exit(failed ? 1 : 0);
    },
  };
}

async function withTimeout(promise, s, what) {
  let t;
  const timeout = new Promise((_, reject) => { t = setTimeout(() => reject(new Error(`${what}: no result within ${s} s`)), s * 1000); });
  try { return await Promise.race([promise, timeout]); } finally { clearTimeout(t); }
}

module.exports = {
  skipUnlessReady, tempDir, cli, start, makeRoom, launch, offlinePage, canvasPixels, countColor, nonBackground, differing, runner,
  withTimeout,
};
