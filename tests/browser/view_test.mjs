// Browser test of `vfkit view` (ctest label `browser`): Debian's headless Chromium loads the
// served page and the exported file of a shipped config and its run, and checks, through the
// page's own state (window.vfkitView) and a screenshot, that the robot, every task frame,
// every constrained fixture's regions and the trajectory are drawn, that the timeline moves
// the robot, and that nothing is fetched from outside this machine.
//
// With `live`, the page of `vfkit serve --view` instead, while tools/serve_scenario.py drives
// the config's scenario through the link: the page must follow the session to its last
// command.
//
// usage: node view_test.mjs run VFKIT CONFIG RUN_DIR WEB_DIR OUT_DIR
//        node view_test.mjs live VFKIT CONFIG SERVE_SCENARIO WEB_DIR OUT_DIR
//        node view_test.mjs q0 VFKIT CONFIG - WEB_DIR OUT_DIR
// Exits 77 (ctest: skipped) with a message when Chromium or playwright-core is absent.
import { spawn } from 'node:child_process';
import { existsSync, mkdirSync, readFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import path from 'node:path';

const [mode, vfkit, config, runDir, webDir, outDir] = process.argv.slice(2);
// mode: run (the served page and the exported file of a run), live (vfkit serve --view), or
// q0 (the exported file of CONFIG at q0; RUN_DIR is unused).
const serveScenario = runDir;
const CHROMIUM = process.env.VFKIT_CHROMIUM || '/usr/bin/chromium';
const SKIP = 77;

if (!existsSync(CHROMIUM)) {
  console.log(`SKIPPED: no Chromium at ${CHROMIUM} (tools/test.sh installs Debian's chromium)`);
  process.exit(SKIP);
}
let chromium;
try {
  ({ chromium } = createRequire(path.resolve(webDir, 'package.json'))('playwright-core'));
} catch (e) {
  console.log(`SKIPPED: playwright-core not installed in ${webDir} (npm ci): ${e.message}`);
  process.exit(SKIP);
}
mkdirSync(outDir, { recursive: true });

let failures = 0;
function check(ok, what) {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failures += 1;
}

function run(args, program = vfkit) {
  return new Promise((resolve, reject) => {
    const child = spawn(program, args, { stdio: ['ignore', 'pipe', 'inherit'] });
    let out = '';
    child.stdout.on('data', (d) => { out += d; });
    child.on('error', reject);
    // A failure carries the program's output: what it printed says why (a hold of the scenario).
    child.on('exit', (code) => (code === 0 ? resolve(out) : reject(new Error(`${program} ${args.join(' ')}: exit ${code}\n${out}`))));
  });
}

// Starts vfkit with `args`; resolves with the child, its output so far and the first URL it
// prints (`vfkit view` on a free port, or `vfkit serve --view 0`).
function serve(args) {
  return new Promise((resolve, reject) => {
    const child = spawn(vfkit, args, { stdio: ['ignore', 'pipe', 'inherit'] });
    let out = '';
    child.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/http:\/\/127\.0\.0\.1:\d+\//);
      if (m) resolve({ child, url: m[0], output: () => out });
    });
    child.on('error', reject);
    child.on('exit', (code) => reject(new Error(`vfkit view exited (${code}) before serving: ${out}`)));
  });
}

// Loads `url`, refusing every request that leaves `allowed`, and checks the drawing.
async function checkPage(browser, url, allowed, label, screenshot) {
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  const outside = [];
  await page.route('**/*', (route) => {
    const u = route.request().url();
    if (allowed(u)) return route.continue();
    outside.push(u);
    return route.abort();
  });
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(url);
  await page.waitForFunction(() => window.vfkitView && (window.vfkitView.error ||
    (window.vfkitView.ready && window.vfkitView.frames > 3)), null, { timeout: 60000 });
  const scene = JSON.parse(readFileSync(path.join(outDir, 'scene.json'), 'utf8'));
  const s = await page.evaluate(() => ({ ...window.vfkitView, setSample: undefined, play: undefined, focus: undefined }));
  check(s.error === null && errors.length === 0, `${label}: the page runs without errors ${s.error || ''} ${errors.join('; ')}`);
  check(outside.length === 0, `${label}: nothing fetched from outside (${outside.join(', ')})`);
  const run = Boolean(scene.trajectory);
  check(s.samples === scene.samples.length && (s.samples > 1 || !run), `${label}: the timeline has the run's ${scene.samples.length} cycles`);
  check(s.drawn.robotLinks > 0, `${label}: the robot is drawn (${s.drawn.robotLinks} links)`);
  check(s.drawn.frames === scene.frames.length, `${label}: every task frame is drawn (${s.drawn.frames})`);
  for (const f of scene.fixtures.filter((x) => x.constrained)) {
    const d = s.drawn.fixtures[f.name] || {};
    check(d.region === true && d.target === true, `${label}: fixture ${f.name} (${f.primitive}) has its regions and target drawn`);
  }
  if (run) {
    const points = scene.trajectory.frames.reduce((n, p) => n + p.length, 0);
    check(s.drawn.trajectoryPoints === points && points > 0, `${label}: the trajectory is drawn (${points} points)`);
  }
  const lines = (scene.geometry || []).filter((g) => g && g.length >= 2).length;
  check(s.drawn.geometry === lines, `${label}: every traced fixture geometry is drawn (${lines})`);
  const visuals = scene.robot.visuals || [];
  if (visuals.length > 0) {
    const solids = visuals.filter((v) => v.type !== 'mesh').length;
    check(s.drawn.visuals === solids && s.drawn.meshesNotDrawn === visuals.length - solids,
      `${label}: the URDF's ${solids} solid visuals are drawn, its ${visuals.length - solids} mesh(es) listed`);
  }

  // The timeline moves the robot: the last cycle's drawing differs from the first's.
  if (run) {
  const first = await page.evaluate(() => document.querySelector('canvas').toDataURL());
  // Two frames rendered after the move (the count read when the sample is set).
  const rendered = await page.evaluate(() => {
    window.vfkitView.setSample(window.vfkitView.samples - 1);
    return window.vfkitView.frames;
  });
  await page.waitForFunction((n) => window.vfkitView.frames > n + 2, rendered);
  const last = await page.evaluate(() => ({ url: document.querySelector('canvas').toDataURL(),
    sample: window.vfkitView.sample, clock: document.getElementById('clock').textContent }));
  check(last.sample === scene.samples.length - 1 && last.url !== first,
    `${label}: scrubbing to the last cycle redraws the scene (${last.clock})`);
  }

  // Not blank: a 64 x 64 copy of the canvas has many colours and a fair share of drawn pixels.
  const pixels = await page.evaluate(() => {
    const src = document.querySelector('canvas');
    const c = document.createElement('canvas');
    c.width = 64; c.height = 64;
    const g = c.getContext('2d');
    g.drawImage(src, 0, 0, 64, 64);
    const d = g.getImageData(0, 0, 64, 64).data;
    const colours = new Set();
    let drawn = 0;
    for (let i = 0; i < d.length; i += 4) {
      colours.add((d[i] >> 3) << 10 | (d[i + 1] >> 3) << 5 | (d[i + 2] >> 3));
      if (Math.abs(d[i] - 0xf4) + Math.abs(d[i + 1] - 0xf5) + Math.abs(d[i + 2] - 0xf7) > 24) drawn += 1;
    }
    return { colours: colours.size, drawn: drawn / (64 * 64) };
  });
  check(pixels.colours >= 8 && pixels.drawn > 0.01,
    `${label}: the picture is not blank (${pixels.colours} colours, ${(pixels.drawn * 100).toFixed(1)} % drawn)`);
  if (screenshot) {
    // The picture of docs/figures/view_port_and_path.png: a third into the run, looking at the
    // first constrained fixture.
    const first = scene.fixtures.find((f) => f.constrained);
    await page.evaluate((name) => {
      window.vfkitView.setSample(Math.floor(window.vfkitView.samples / 3));
      window.vfkitView.focus(name);
    }, first.name);
    await page.waitForTimeout(300);
    await page.screenshot({ path: screenshot });
    console.log(`     screenshot: ${screenshot}`);
  }
  await page.close();
}

const browser = await chromium.launch({
  executablePath: CHROMIUM,
  headless: true,
  // Software WebGL: the test machine has no GPU.
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});
// The live page: follows `vfkit serve --view` while the scenario is driven through the link.
async function checkLive() {
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  const outside = [];
  await page.route('**/*', (route) => {
    const u = route.request().url();
    if (u.startsWith(server.url)) return route.continue();
    outside.push(u);
    return route.abort();
  });
  await page.goto(server.url);
  await page.waitForFunction(() => window.vfkitView && (window.vfkitView.ready || window.vfkitView.error));
  const listening = server.output().match(/listening on (127\.0\.0\.1:\d+)/);
  check(listening !== null, `vfkit serve printed its address (${listening && listening[1]})`);
  // Paced on the fixture's period (8.3 s): unpaced the session can end within a couple of the
  // page's polls when software WebGL keeps the page's thread busy, and the page then sees one
  // sample, not the session being followed.
  const driven = await run([serveScenario, config, '--server', listening[1], '--pace'], '/usr/bin/python3');
  const finalQ = JSON.parse(driven.match(/final q (\[.*\])/)[1]);
  // The page polls every 100 ms: wait until it shows the session's last command.
  await page.waitForFunction((q) => {
    const v = window.vfkitView;
    const s = v.lastSample;
    return s && s.q.length === q.length && s.q.every((x, j) => Math.abs(x - q[j]) <= 1e-6 * Math.max(1, Math.abs(q[j])));
  }, finalQ, { timeout: 30000 }).catch(() => {});
  const s = await page.evaluate(() => ({ ...window.vfkitView, setSample: undefined, play: undefined, focus: undefined }));
  check(s.error === null, `live page: runs without errors ${s.error || ''}`);
  check(outside.length === 0, `live page: nothing fetched from outside (${outside.join(', ')})`);
  check(s.live.on && s.live.received >= 2, `live page: follows the session (${s.live.received} samples received)`);
  const q = s.lastSample ? s.lastSample.q : [];
  const off = Math.max(...finalQ.map((x, j) => Math.abs(x - (q[j] ?? Infinity))));
  check(off <= 1e-6, `live page: its last sample is the session's last command (|q - q_final| ${off.toExponential(2)})`);
  check(s.drawn.robotLinks > 0 && s.drawn.trajectoryPoints > 0, `live page: the robot (${s.drawn.robotLinks} links) and its trail (${s.drawn.trajectoryPoints} points) are drawn`);
  const scene = await page.evaluate(() => fetch('scene.json').then((r) => r.json()));
  for (const f of scene.fixtures.filter((x) => x.constrained)) {
    const d = s.drawn.fixtures[f.name] || {};
    check(d.region === true, `live page: fixture ${f.name} (${f.primitive}) has its regions drawn`);
  }
  await page.screenshot({ path: path.join(outDir, 'live.png') });
  await page.close();
}

let server;
try {
  if (mode === 'q0') {
    const html = path.join(outDir, 'view_q0.html');
    await run(['view', config, '--scene', path.join(outDir, 'scene.json')]);
    await run(['view', config, '--export', html]);
    await checkPage(browser, `file://${html}`, (u) => u.startsWith('file://'), 'exported file at q0', path.join(outDir, 'view_q0.png'));
  } else if (mode === 'live') {
    // The Python client is not periodic: no state is late for the watchdog here.
    server = await serve(['serve', config, '--bind', '127.0.0.1:0', '--view', '0', '--duration', '300',
      '--late-factor', '1e6', '--timeout-periods', '1000000']);
    await checkLive();
  } else {
  await run(['view', config, runDir, '--scene', path.join(outDir, 'scene.json')]);
  server = await serve(['view', config, runDir, '--port', '0', '--duration', '300']);
  const local = (u) => u.startsWith(server.url);
  await checkPage(browser, server.url, local, 'served page', path.join(outDir, 'view.png'));
  const html = path.join(outDir, 'view.html');
  await run(['view', config, runDir, '--export', html]);
  await checkPage(browser, `file://${html}`, (u) => u.startsWith('file://'), 'exported file', null);
  }
} catch (e) {
  check(false, String(e && e.stack ? e.stack : e));
} finally {
  await browser.close();
  if (server) server.child.kill('SIGTERM');
}
console.log(failures === 0 ? 'all checks passed' : `${failures} check(s) failed`);
process.exit(failures === 0 ? 0 : 1);
