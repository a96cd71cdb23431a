#!/usr/bin/env node
// Browser end-to-end test of the dashboard, with playwright-core driving Debian's chromium.
//
//   BASE_URL=http://127.0.0.1:8080 TOKEN=... node tests/e2e.mjs
// Without BASE_URL it starts the dev mock (tests/mock_server.mjs) on a free port and signs in
// with its admin token (E2E_MOCK_AUTH=off: the mock has no tokens, as a loopback-only daemon). Screenshots go to ARTIFACTS_DIR (default <repo>/test-artifacts/e2e).
// Prints one line per check and, last, "N passed, M failed[, K skipped]"; exits 1 on a failure.
// Waits on conditions only; the whole run is capped at E2E_TIMEOUT_S (default 600) seconds (about 3 minutes on an idle
// 2-core machine; a loaded one takes longer).

import { chromium } from 'playwright-core';
import { mkdirSync, mkdtempSync, readdirSync, readFileSync, rmSync, statSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const HERE = dirname(fileURLToPath(import.meta.url));
const REPO = resolve(HERE, '..', '..');
const ARTIFACTS = resolve(process.env.ARTIFACTS_DIR || join(REPO, 'test-artifacts', 'e2e'));
const LIMIT_MS = Number(process.env.E2E_TIMEOUT_S || 600) * 1000;
const T0 = Date.now();
const remaining = () => Math.max(1000, LIMIT_MS - (Date.now() - T0) - 3000);
const within = (ms) => Math.min(ms, remaining());

const results = [];
let context = null;
let mock = null;
let profileDir = null;

function report() {
  const passed = results.filter((r) => r.status === 'pass').length;
  const failed = results.filter((r) => r.status === 'fail').length;
  const skipped = results.filter((r) => r.status === 'skip').length;
  console.log(`${passed} passed, ${failed} failed${skipped ? `, ${skipped} skipped` : ''}`);
  return failed;
}

async function shutdown(code) {
  try { await context?.close(); } catch { /* already gone */ }
  try { await mock?.close(); } catch { /* already gone */ }
  // Chromium may still be writing its profile as it exits.
  if (profileDir) try { rmSync(profileDir, { recursive: true, force: true, maxRetries: 5 }); } catch { /* left in tmp */ }
  process.exit(code);
}

const watchdog = setTimeout(() => {
  console.log(`FAIL - time limit: the run took longer than ${LIMIT_MS / 1000} s`);
  results.push({ name: 'time limit', status: 'fail' });
  report();
  shutdown(1);
}, LIMIT_MS);

/** Runs one check; a thrown error fails it. `needs`: names of checks that must have passed. */
async function check(name, fn, { needs = [] } = {}) {
  const missing = needs.filter((n) => !results.some((r) => r.name === n && r.status === 'pass'));
  if (missing.length) {
    results.push({ name, status: 'fail' });
    console.log(`FAIL - ${name}: not run, it needs: ${missing.join(', ')}`);
    return undefined;
  }
  const t = Date.now();
  try {
    const out = await fn();
    if (out === 'skip') {
      results.push({ name, status: 'skip' });
      console.log(`skip - ${name}`);
      return undefined;
    }
    results.push({ name, status: 'pass' });
    console.log(`ok - ${name} (${Date.now() - t} ms)`);
    return out;
  } catch (e) {
    results.push({ name, status: 'fail' });
    console.log(`FAIL - ${name}: ${String(e?.message || e).split('\n').slice(0, 4).join(' | ')}`);
    return undefined;
  }
}

let shotN = 0;
async function shot(page, name) {
  shotN += 1;
  const file = join(ARTIFACTS, `${String(shotN).padStart(2, '0')}-${name}.png`);
  try {
    // Full-page shots from the top, so that the sticky top bar is drawn where it belongs.
    await page.evaluate(() => window.scrollTo(0, 0));
    await page.screenshot({ path: file, fullPage: true });
  } catch (e) {
    console.log(`  (screenshot ${name} failed: ${e.message})`);
  }
}

const tid = (id) => `[data-testid="${id}"]`;

// Counts saturated (series-coloured) pixels on the canvases under `selector`: axes, grid and
// text are grey or black, the plotted series are the palette's saturated colours.
async function colouredPixels(page, selector) {
  return page.$$eval(`${selector} canvas`, (canvases) => canvases.reduce((sum, c) => {
    const ctx = c.getContext('2d');
    if (!ctx || !c.width || !c.height) return sum;
    const d = ctx.getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) {
      if (d[i + 3] < 128) continue;
      const mx = Math.max(d[i], d[i + 1], d[i + 2]);
      const mn = Math.min(d[i], d[i + 1], d[i + 2]);
      if (mx - mn > 60) n++;
    }
    return sum + n;
  }, 0));
}


const FAST = process.env.E2E_FAST === '1';
let daemonKilled = false;

// Every example plan's result page, on a second daemon in fast mode (EXAMPLES_URL): submitted
// through the API, opened when final, and checked for what a user must never see.
const EXPECT = {
  step: { testids: ['step-plot'], labels: { 'step-plot': [/reference/, /analysis prediction/] } },
  ke_sweep: { testids: ['points-table', 'points-plot'] },
  frf: { testids: ['bode-plot', 'frf-identified', 'bode-plot-coherence'], labels: { 'bode-plot-mag': [/measured/, /fit/] } },
  contact: { testids: ['contact-plot'] },
  backdrive: { testids: ['bode-plot'], labels: { 'bode-plot-mag': [/measured/, /analytic/] } },
};

async function pageProblems(page) {
  return page.evaluate(() => {
    const problems = [];
    const main = document.querySelector('main');
    const text = `${document.querySelector('header')?.innerText || ''}\n${main?.innerText || ''}`;
    for (const bad of ['[object Object]', 'NaN', 'undefined', 'every 1th', 'Infinity']) {
      const re = new RegExp(`(^|[^A-Za-z])${bad.replace(/[[\]]/g, '\\$&')}([^A-Za-z]|$)`);
      const m = text.match(re);
      if (m) {
        const i = text.indexOf(bad);
        problems.push(`"${bad}" in the page: …${text.slice(Math.max(0, i - 60), i + 40).replace(/\s+/g, ' ')}…`);
      }
    }
    const sw = document.documentElement.scrollWidth;
    const cw = document.documentElement.clientWidth;
    if (sw > cw + 1) problems.push(`horizontal overflow: the page is ${sw} px wide in a ${cw} px window`);
    for (const el of main.querySelectorAll('*')) {
      const r = el.getBoundingClientRect();
      if (r.width > 0 && r.right > cw + 1 && !el.closest('.table-wrap')) { problems.push(`overflow: <${el.tagName.toLowerCase()} class="${el.className}"> reaches ${Math.round(r.right)} px of ${cw}`); break; }
    }
    for (const p of main.querySelectorAll('.plot')) {
      if (!(Number(p.dataset.finite) > 0)) problems.push(`empty plot ${p.dataset.testid}: ${p.dataset.finite} finite values`);
    }
    return problems;
  });
}

async function resultPages(page, pageErrors) {
  const base = (process.env.EXAMPLES_URL || '').replace(/\/+$/, '');
  if (!base) { await check('result pages of every example plan', async () => 'skip'); return; }
  const tok = process.env.EXAMPLES_TOKEN || '';
  const api = async (method, path, body) => {
    const r = await fetch(`${base}/api/v1${path}`, { method, headers: { ...(tok ? { Authorization: `Bearer ${tok}` } : {}), ...(body ? { 'Content-Type': 'application/json' } : {}) }, body: body ? JSON.stringify(body) : undefined });
    const text = await r.text();
    if (!r.ok) throw new Error(`${method} ${path}: ${r.status} ${text.slice(0, 200)}`);
    return JSON.parse(text);
  };
  // The plans as they are in the source tree; the daemon must serve the same.
  const dir = join(REPO, 'rigs', 'plans');
  const examples = readdirSync(dir).filter((f) => f.endsWith('.json')).sort()
    .map((file) => ({ file, plan: JSON.parse(readFileSync(join(dir, file), 'utf8')) }));
  await check('the daemon serves the example plans of rigs/plans', async () => {
    const served = (await api('GET', '/plans/examples')).plans;
    const a = JSON.stringify(served.map((x) => [x.file, x.plan]));
    const b = JSON.stringify(examples.map((x) => [x.file, x.plan]));
    if (a !== b) throw new Error(`served: ${served.map((x) => x.file).join(', ')}; in rigs/plans: ${examples.map((x) => x.file).join(', ')}`);
  });
  const final = async (id) => {
    for (let i = 0; i < 600; i++) {
      const e = await api('GET', `/experiments/${id}`);
      if (['completed', 'failed', 'tripped', 'cancelled', 'interrupted'].includes(e.status)) return e;
      await new Promise((r) => setTimeout(r, 100));
    }
    throw new Error(`experiment ${id} did not finish (queue: ${JSON.stringify(await api('GET', '/queue'))})`);
  };
  // One at a time: a tripped example (ke_sweep_rrc trips at its 5.5 K_en point on purpose,
  // Fig. 2.20) latches the trip and pauses the queue, so it is reset and the queue resumed, as an
  // admin would, before the next.
  const ids = {};
  for (const x of examples) {
    ids[x.file] = (await api('POST', '/experiments', x.plan)).id;
    if ((await final(ids[x.file])).status === 'tripped') {
      await api('POST', '/reset');
      await api('POST', '/queue/resume');
    }
  }
  // Signed in on the examples daemon's origin (its own localStorage).
  await page.goto(`${base}/#/signin`);
  if (tok) {
    await page.waitForSelector(tid('signin-token'), { timeout: within(10000) });
    await page.fill(tid('signin-token'), tok);
    await page.click(tid('signin-submit'));
    await page.waitForFunction(() => location.hash.startsWith('#/rig'), null, { timeout: within(10000) });
  }
  for (const x of examples) {
    const name = x.file.replace(/\.json$/, '');
    await check(`result page of ${x.file} (${x.plan.type})`, async () => {
      const e = await final(ids[x.file]);
      await page.goto(`${base}/#/results/${e.id}`);
      // What the user must never see is checked first, so that its report names it.
      const ready = await page.waitForSelector('main[data-ready="true"]', { timeout: within(20000) }).then(() => true, () => false);
      const seen = await pageProblems(page);
      if (!ready) { await shot(page, `result-${name}`); throw new Error(['the page never finished loading', ...seen].join(' | ')); }
      if (seen.length) { await shot(page, `result-${name}`); throw new Error(seen.join(' | ')); }
      const want = EXPECT[x.plan.type] || { testids: [] };
      for (const t of ['verdict-status', 'metrics-table', ...want.testids]) await page.waitForSelector(tid(t), { timeout: within(5000) });
      // The simulated rig has no bus: its run's bus health says so (RigHealth null).
      if (e.run?.timing) {
        const bus = await page.getAttribute(tid('run-bus-table'), 'data-state', { timeout: within(5000) });
        if (bus !== 'no-bus') throw new Error(`the simulated rig's run shows bus health "${bus}"`);
      }
      for (const [plot, res] of Object.entries(want.labels || {})) {
        const labels = await page.$$eval(`${tid(plot)} .u-legend .u-series`, (els) => els.map((el) => el.textContent));
        for (const re of res) if (!labels.some((l) => re.test(l))) throw new Error(`${plot} has no series matching ${re} (series: ${labels.join(' | ')})`);
      }
      if (x.plan.type === 'ke_sweep') {
        const rows = await page.$$eval(`${tid('points-table')} tbody tr`, (r) => r.length);
        if (rows !== x.plan.points.length) throw new Error(`${rows} rows in the points table for ${x.plan.points.length} points`);
        const series = Number(await page.getAttribute(tid('points-plot'), 'data-series'));
        if (series < x.plan.points.length) throw new Error(`the points plot overlays ${series} series for ${x.plan.points.length} points`);
        // One numbering (from 1) for the verdict's reasons, the trips table, the points table and
        // the overlay's legend: "point N (K_e/K_en R)" is the points table's row N, ratio R.
        const table = await page.$$eval(`${tid('points-table')} tbody tr`, (rs) => rs.map((r) => [...r.children].map((c) => c.textContent)));
        const ratioOf = new Map(table.map((c) => [c[0], Number(c[3])]));
        const tripped = table.filter((c) => c[8]).map((c) => c[0]);
        const said = await page.$$eval(`${tid('verdict-reasons')} li`, (li) => li.map((x) => x.textContent));
        for (const r of said) {
          for (const [, n, ratio] of r.matchAll(/point (\d+) \(K_e\/K_en ([0-9.e+-]+)\)/g)) {
            if (!ratioOf.has(n) || Math.abs(ratioOf.get(n) - Number(ratio)) > 0.01 * Math.abs(Number(ratio))) {
              throw new Error(`the verdict says "point ${n} (K_e/K_en ${ratio})" but the points table's row ${n} is K_e/K_en ${ratioOf.get(n)}`);
            }
          }
        }
        const tripRows = await page.$$eval(`${tid('trips-table')} tbody tr`, (rs) => rs.map((r) => r.children[0].textContent)).catch(() => []);
        for (const n of tripRows.filter((t) => t !== 'experiment')) {
          if (!tripped.includes(n)) throw new Error(`the trips table names point ${n}, the points table shows trips at ${tripped.join(', ') || 'none'}`);
        }
        const legend = await page.$$eval(`${tid('points-plot')} .u-legend .u-series`, (els) => els.map((el) => el.textContent));
        for (const l of legend) {
          const m = l.match(/point (\d+): K_e\/K_en ([0-9.e+-]+)/);
          if (m && Math.abs(ratioOf.get(m[1]) - Number(m[2])) > 0.01 * Math.abs(Number(m[2]))) throw new Error(`the legend's "${l}" is not the points table's row ${m[1]}`);
        }
      }
      if (x.plan.type === 'frf') {
        const caption = await page.textContent(tid('bode-caption'));
        if (!/a_m \/ τ_m/.test(caption)) throw new Error(`the FRF plotted is not the one the experiment excites: "${caption}"`);
        const unitCells = await page.$$eval(`${tid('frf-identified')} tbody tr`, (rs) => rs.map((r) => r.children[2].textContent));
        if (!unitCells.includes('rad/s') || !unitCells.includes('kg·m²') || !unitCells.includes('N·m/rad')) throw new Error(`identified units: ${unitCells.join(', ')}`);
      }
      if (x.plan.type === 'contact') {
        const caption = await page.textContent(tid('contact-caption'));
        if (!/\b[1-9]\d* found in the plotted samples/.test(caption)) throw new Error(`no contact instant marked: "${caption}"`);
      }
      const problems = await pageProblems(page);
      const px = await colouredPixels(page, 'main [data-testid^="result-"]');
      if (px < 300) problems.push(`only ${px} coloured pixels on the result plots`);
      const verdict = await page.getAttribute(tid('verdict-status'), 'data-state');
      const reasons = verdict === 'fail' ? (await page.$$eval(`${tid('verdict-reasons')} li`, (li) => li.map((x) => x.textContent))).join('; ') : '';
      console.log(`  ${x.file}: ${e.status}, verdict ${verdict}${reasons ? ` (${reasons.replace(/\s+/g, ' ').slice(0, 160)})` : ''}`);
      await shot(page, `result-${name}`);
      if (e.status !== 'completed' && verdict !== 'fail') problems.push(`status ${e.status} but verdict ${verdict}`);
      if (problems.length) throw new Error(problems.join(' | '));
    });
  }
  const step = ids['step.json'];
  await check('a plot downloads as PNG', async () => {
    if (!step) return 'skip';
    await page.goto(`${base}/#/results/${step}`);
    await page.waitForSelector('main[data-ready="true"]', { timeout: within(20000) });
    const [download] = await Promise.all([page.waitForEvent('download', { timeout: within(10000) }), page.click(tid('png-step-plot'))]);
    const file = join(ARTIFACTS, download.suggestedFilename());
    await download.saveAs(file);
    const head = readFileSync(file).subarray(0, 8);
    if (!head.equals(Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]))) throw new Error(`${file} is not a PNG`);
    if (statSync(file).size < 5000) throw new Error(`${file} has only ${statSync(file).size} bytes`);
  });
  await check('gain units come from the design document, not a stray suffix', async () => {
    const ke = ids['ke_sweep.json'];
    if (!ke) return 'skip';
    await page.goto(`${base}/#/results/${ke}`);
    await page.waitForSelector('main[data-ready="true"]', { timeout: within(20000) });
    const gains = await page.textContent(tid('run-gains'));
    if (!/Kps_A_s_rad\s*\[A·s\/rad\]/.test(gains)) throw new Error(`Kps_A_s_rad is shown as: ${gains.match(/Kps_A_s_rad[^0-9]*/)?.[0]}`);
    if (!/Kp\s*\[\(rad\/s\)\/\(N·m\)\]/.test(gains)) throw new Error(`Kp has no unit from the design document: ${gains.match(/Kp[^0-9]*/)?.[0]}`);
  });
  await check('compare two runs: metrics side by side, plots overlaid with the prediction', async () => {
    const a = ids['step.json'];
    const b = ids['backdrive.json'];
    if (!a || !b) return 'skip';
    await page.goto(`${base}/#/results`);
    await page.waitForSelector(tid(`compare-pick-${a}`), { timeout: within(10000) });
    await page.check(tid(`compare-pick-${a}`));
    await page.check(tid(`compare-pick-${b}`));
    await page.click(tid('compare-selected'));
    await page.waitForSelector('main[data-ready="true"]', { timeout: within(20000) });
    const heads = await page.$$eval(`${tid('compare-table')} thead th`, (t) => t.map((x) => x.textContent));
    if (!heads.includes(`#${a}`) || !heads.includes(`#${b}`)) throw new Error(`compare table columns: ${heads.join(', ')}`);
    const labels = await page.$$eval(`${tid('compare-plot-tau_s_Nm')} .u-legend .u-series`, (els) => els.map((el) => el.textContent));
    if (labels.length < 4 || !labels.some((l) => /analysis prediction/.test(l))) throw new Error(`overlay series: ${labels.join(' | ')}`);
    const problems = await pageProblems(page);
    await shot(page, 'compare');
    if (problems.length) throw new Error(problems.join(' | '));
  });
  await check('edit as new and load an example plan fill the form', async () => {
    const a = ids['contact.json'];
    if (!a) return 'skip';
    await page.goto(`${base}/#/results/${a}`);
    await page.click(tid('edit-as-new'));
    await page.waitForFunction(() => JSON.parse(document.querySelector('[data-testid="plan-json"]')?.value || '{}').type === 'contact', null, { timeout: within(10000) });
    const plan = JSON.parse(await page.inputValue(tid('plan-json')));
    if (plan.controller?.type !== 'force_impulse') throw new Error(`edit as new gave ${JSON.stringify(plan).slice(0, 200)}`);
    const ctrl = await page.$(`${tid('generated-form')} select[data-testid="field-controller.type"]`);
    if (!ctrl) throw new Error('the controller is not a drop-down');
    const options = await ctrl.$$eval('option', (o) => o.map((x) => x.textContent.trim()));
    if (!options.includes('errc_ltc') || !options.includes('ttc_mnc')) throw new Error(`controller options: ${options.join(', ')}`);
    const folded = await page.$eval(tid('collapsed-rig'), (d) => !d.open).catch(() => null);
    if (folded !== true) throw new Error('the sim overrides are not folded');
    const i = await page.$eval(tid('example-plan'), (s) => [...s.options].findIndex((o) => o.textContent.startsWith('frf.json')));
    if (i < 0) throw new Error('no frf.json among the example plans');
    await page.selectOption(tid('example-plan'), { index: i });
    await page.waitForFunction(() => JSON.parse(document.querySelector('[data-testid="plan-json"]')?.value || '{}').type === 'frf', null, { timeout: within(5000) });
    // A new step starts with a step reference.
    const stepOpt = await page.$eval(tid('plan-type'), (s) => [...s.options].find((o) => o.dataset.value === 'step')?.value ?? null);
    await page.selectOption(tid('plan-type'), stepOpt);
    await page.waitForFunction(() => JSON.parse(document.querySelector('[data-testid="plan-json"]')?.value || '{}').type === 'step', null, { timeout: within(5000) });
    const ref = JSON.parse(await page.inputValue(tid('plan-json'))).reference;
    if (ref?.type !== 'step') throw new Error(`a new step's reference is ${JSON.stringify(ref)}`);
    await shot(page, 'queue-edit-as-new');
  });
  await check('the Rig page says "no bus" for the simulated rig, since start and for the last run', async () => {
    await page.goto(`${base}/#/rig`);
    await page.waitForSelector(`${tid('bus-now-table')}[data-state="no-bus"]`, { timeout: within(10000) });
    await page.waitForSelector(`${tid('bus-last-table')}[data-state="no-bus"]`, { timeout: within(10000) });
    const text = await page.textContent(tid('rig-bus-health'));
    if (!/no bus \(simulated rig\)/.test(text)) throw new Error(`the bus health card reads "${text}"`);
    await shot(page, 'rig-no-bus');
  });
  await check('the E-STOP keeps its place: tripped or not, at 1440 and 1024 px', async () => {
    await page.goto(`${base}/#/rig`);
    await page.waitForSelector(`${tid('supervisor-state')}[data-state="ok"]`, { timeout: within(10000) });
    const box = async () => { const b = await page.locator(tid('estop')).boundingBox(); return b && `${Math.round(b.x)},${Math.round(b.y)},${Math.round(b.width)}x${Math.round(b.height)}`; };
    const wide = await box();
    await page.setViewportSize({ width: 1024, height: 768 });
    const narrow = await box();
    await page.click(tid('estop'));
    await page.waitForSelector(`${tid('supervisor-state')}[data-state="tripped"]`, { timeout: within(10000) });
    const trippedNarrow = await box();
    await shot(page, 'estop-1024-tripped');
    await page.setViewportSize({ width: 1440, height: 900 });
    const trippedWide = await box();
    await page.evaluate(() => window.scrollTo(0, document.body.scrollHeight));
    const inView = await page.locator(tid('estop')).evaluate((el) => { const r = el.getBoundingClientRect(); return r.top >= 0 && r.bottom <= window.innerHeight; });
    if (!inView) throw new Error('the E-STOP scrolls out of view');
    // Right-aligned: the same distance from the right edge at both widths.
    const right = (b, w) => w - (Number(b.split(',')[0]) + Number(b.split(',')[2].split('x')[0]));
    if (wide !== trippedWide || narrow !== trippedNarrow || right(wide, 1440) !== right(narrow, 1024) || wide.split(',')[1] !== narrow.split(',')[1]) {
      throw new Error(`the E-STOP moves: ${wide} (1440) ${narrow} (1024) ${trippedNarrow} (1024, tripped) ${trippedWide} (1440, tripped)`);
    }
    await api('POST', '/reset').catch(() => {});
    await api('POST', '/queue/resume').catch(() => {});  // an e-stop pauses the queue
  });
}

// The acceptance page (issue 14) on the examples daemon (fast mode, so that a battery of ~41 s
// simulated takes about a second) or the mock: joints and calibrations made through the page's
// forms (client and daemon field errors), a past-due calibration refused, an acceptance queued
// and watched as its rows appear, the battery verdict, the certificate opened with the token,
// the history against golden units, and a viewer who sees it all without the forms.
async function acceptancePages(page, base, tok) {
  if (!base) { await check('acceptance page', async () => 'skip'); return; }
  const api = async (method, path, body, t = tok) => {
    const r = await fetch(`${base}/api/v1${path}`, { method, headers: { ...(t ? { Authorization: `Bearer ${t}` } : {}), ...(body ? { 'Content-Type': 'application/json' } : {}) }, body: body ? JSON.stringify(body) : undefined });
    const text = await r.text();
    if (!r.ok) throw new Error(`${method} ${path}: ${r.status} ${text.slice(0, 200)}`);
    return JSON.parse(text);
  };
  const stamp = Date.now().toString(36).toUpperCase();
  const S = { main: `E2E-${stamp}-A`, past: `E2E-${stamp}-PAST`, g1: `E2E-${stamp}-G1`, g2: `E2E-${stamp}-G2` };
  const today = new Date().toISOString().slice(0, 10);
  const nextYear = `${Number(today.slice(0, 4)) + 1}${today.slice(4)}`;
  const problemsOrShot = async (name) => {
    const problems = await pageProblems(page);
    await shot(page, name);
    if (problems.length) throw new Error(problems.join(' | '));
  };
  const fillJoint = async (serial, cal) => {
    const f = tid('joint-form');
    await page.fill(`${f} ${tid('joint-form-serial')}`, serial);
    await page.fill(`${f} ${tid('joint-form-firmware_version')}`, '2.4.1');
    await page.fill(`${f} ${tid('joint-form-calibration.sensor_serial')}`, `TS-${serial}`);
    await page.fill(`${f} ${tid('joint-form-calibration.calibrated_on')}`, cal.calibrated_on);
    await page.fill(`${f} ${tid('joint-form-calibration.due_on')}`, cal.due_on);
    await page.fill(`${f} ${tid('joint-form-calibration.scale')}`, '1');
    await page.fill(`${f} ${tid('joint-form-calibration.offset_Nm')}`, '0');
  };
  const rowOf = (serial) => tid(`joint-row-${serial}`);

  await check('acceptance: add joints with their first calibration through the page; errors at their fields', async () => {
    await page.goto(`${base}/#/acceptance`);
    await page.waitForSelector('main[data-ready="true"]', { timeout: within(15000) });
    await page.waitForSelector(tid('joint-form'), { timeout: within(10000) });
    // The page's own check: a due date before the calibration date, at its field.
    await fillJoint(S.main, { calibrated_on: today, due_on: '2001-01-01' });
    await page.click(tid('joint-form-submit'));
    const local = await page.textContent(tid('joint-form-error-calibration.due_on'));
    if (!/before the calibration date/.test(local)) throw new Error(`the due date's field error reads "${local}"`);
    await fillJoint(S.main, { calibrated_on: today, due_on: nextYear });
    await page.click(tid('joint-form-submit'));
    await page.waitForSelector(rowOf(S.main), { timeout: within(10000) });
    // The daemon's check: a duplicate serial is 409 naming "serial", shown at that field.
    await fillJoint(S.main, { calibrated_on: today, due_on: nextYear });
    await page.click(tid('joint-form-submit'));
    await page.waitForFunction(() => document.querySelector('[data-testid="joint-form-error-serial"]')?.textContent, null, { timeout: within(10000) });
    const box = await page.getAttribute(`${tid('joint-form-errors')} ${tid('error')}`, 'data-field');
    if (box !== 'serial') throw new Error(`the duplicate's error names the field "${box}"`);
    await shot(page, 'acceptance-field-error');
    // A joint whose calibration is past due: listed with a loud warning.
    await fillJoint(S.past, { calibrated_on: '2024-01-02', due_on: '2025-01-02' });
    await page.click(tid('joint-form-submit'));
    await page.waitForSelector(`${rowOf(S.past)}[data-calibration="past_due"]`, { timeout: within(10000) });
    const warning = await page.textContent(tid('calibration-warning'));
    if (!warning.includes(S.past) || !/PAST DUE/.test(warning)) throw new Error(`the calibration warning reads "${warning}"`);
    // The golden units of the history check, through the API (the form is checked above).
    for (const g of [S.g1, S.g2]) {
      await api('POST', '/joints', { serial: g, variant: 'default', profile: (await api('GET', '/health')).profile, firmware_version: '2.4.1' });
      await api('POST', `/joints/${g}/calibrations`, { sensor_serial: `TS-${g}`, calibrated_on: today, due_on: nextYear, scale: 1, offset_Nm: 0 });
    }
    await page.reload();
    await page.waitForSelector(rowOf(S.g2), { timeout: within(10000) });
    await problemsOrShot('acceptance-joints');
  });

  await check('acceptance: a past-due calibration is refused, and a new calibration version fixes it', async () => {
    await page.selectOption(`${tid('queue-acceptance')} ${tid('queue-acceptance-serial')}`, S.past);
    const said = await page.textContent(tid('queue-calibration'));
    if (!/PAST DUE/.test(said)) throw new Error(`the queue form says "${said}" for a past-due joint`);
    await page.click(tid('queue-acceptance-submit'));
    await page.waitForSelector(`${tid('queue-acceptance-errors')} ${tid('error')}`, { timeout: within(10000) });
    const field = await page.getAttribute(`${tid('queue-acceptance-errors')} ${tid('error')}`, 'data-field');
    const code = await page.getAttribute(`${tid('queue-acceptance-errors')} ${tid('error')}`, 'data-code');
    if (field !== 'calibration.due_on') throw new Error(`the refusal names the field "${field}" (code ${code})`);
    await shot(page, 'acceptance-past-due-refused');
    const f = tid('calibration-form');
    await page.selectOption(`${f} ${tid('calibration-form-serial')}`, S.past);
    await page.fill(`${f} ${tid('calibration-form-sensor_serial')}`, `TS2-${S.past}`);
    await page.fill(`${f} ${tid('calibration-form-calibrated_on')}`, today);
    await page.fill(`${f} ${tid('calibration-form-due_on')}`, nextYear);
    await page.click(tid('calibration-form-submit'));
    await page.waitForSelector(`${rowOf(S.past)}[data-calibration="ok"]`, { timeout: within(10000) });
    const cell = await page.textContent(tid(`joint-calibration-${S.past}`));
    if (!/^v2 · due /.test(cell)) throw new Error(`after a new calibration the joint reads "${cell}"`);
  }, { needs: ['acceptance: add joints with their first calibration through the page; errors at their fields'] });

  let accId = null;
  await check('acceptance: queue a battery; its measurements appear live; the battery verdict', async () => {
    await page.goto(`${base}/#/acceptance`);
    await page.waitForSelector(tid('queue-acceptance'), { timeout: within(15000) });
    await page.selectOption(`${tid('queue-acceptance')} ${tid('queue-acceptance-serial')}`, S.main);
    // What the page shows as it changes, recorded in the page from before the submission.
    await page.evaluate(() => {
      window.__acc = [];
      const mainEl = document.querySelector('main');
      new MutationObserver(() => {
        const st = mainEl.dataset.state;
        if (!st) return;
        const rows = mainEl.querySelectorAll('[data-testid^="measurement-"]').length;
        const last = window.__acc.at(-1);
        if (!last || last.state !== st || last.rows !== rows) window.__acc.push({ t: performance.now(), state: st, rows });
      }).observe(mainEl, { subtree: true, childList: true, attributes: true });
    });
    await page.click(tid('queue-acceptance-submit'));
    await page.waitForFunction(() => /^#\/acceptance\/\d+$/.test(location.hash), null, { timeout: within(10000) });
    accId = Number((await page.evaluate(() => location.hash)).split('/').pop());
    await page.waitForFunction(() => ['finished', 'cancelled', 'interrupted'].includes(document.querySelector('main')?.dataset.state), null, { timeout: within(90000), polling: 100 });
    await page.waitForSelector(`${tid('battery-verdict')}`, { timeout: within(5000) });
    const seen = await page.evaluate(() => window.__acc);
    const finalState = await page.getAttribute('main', 'data-state');
    if (finalState !== 'finished') throw new Error(`the battery ended ${finalState}: ${await page.textContent(tid('acceptance-verdict'))}`);
    const server = await api('GET', `/acceptance/${accId}`);
    const total = server.records.filter((r) => r.record === 'measurement').length;
    const rows = await page.$$eval('[data-testid^="measurement-"]', (r) => r.length);
    if (rows !== total || total === 0) throw new Error(`${rows} measurement rows on the page, ${total} in the daemon's report`);
    // Live: the page showed the battery running with some but not all of its rows.
    const live = seen.filter((x) => x.state === 'running' && x.rows > 0 && x.rows < total);
    console.log(`  acceptance #${accId}: ${seen.length} page states; running with rows: ${live.map((x) => x.rows).join(', ') || 'none'}; ${total} measurements`);
    if (!live.length) throw new Error(`the rows never appeared while the battery ran (page states: ${JSON.stringify(seen).slice(0, 300)})`);
    const v = await page.getAttribute(tid('battery-verdict'), 'data-verdict');
    const label = (await page.textContent(tid('battery-verdict'))).trim();
    if (v !== server.verdict || label !== server.verdict) throw new Error(`the page's battery verdict "${label}" (${v}); the daemon's ${server.verdict}`);
    // Every row's verdict badge is the report's.
    const pageRows = await page.$$eval('[data-testid^="measurement-"]', (rs) => rs.map((r) => [r.dataset.testid, r.dataset.verdict]));
    for (const m of server.records.filter((r) => r.record === 'measurement')) {
      const row = pageRows.find(([t]) => t === `measurement-${m.test}-${m.name}`);
      if (!row || row[1] !== m.verdict.toUpperCase()) throw new Error(`${m.test}.${m.name}: the page shows ${row?.[1]}, the report ${m.verdict}`);
    }
    const kt = await page.textContent(`${tid('measurement-kt-kt_Nm_A')} ${tid('m-value')}`).catch(() => null);
    if (kt !== null && !/^[0-9.]+ N·m\/A$/.test(kt)) throw new Error(`K_t reads "${kt}"`);
    await problemsOrShot('acceptance-run');
  }, { needs: ['acceptance: add joints with their first calibration through the page; errors at their fields'] });

  await check('acceptance: the certificate opens (with the token) and renders styled, with its plots', async () => {
    if (!accId) throw new Error('no battery');
    const [cert] = await Promise.all([context.waitForEvent('page', { timeout: within(10000) }), page.click(tid('open-certificate'))]);
    await cert.waitForFunction(() => document.querySelector('#verdict') && document.adoptedStyleSheets.length + document.styleSheets.length > 0, null, { timeout: within(15000) });
    await cert.waitForFunction(() => getComputedStyle(document.body).maxWidth === '980px' || document.title.startsWith('Certificate'), null, { timeout: within(5000) });
    const info = await cert.evaluate(() => ({
      verdict: document.querySelector('#verdict')?.textContent.trim() ?? null,
      styled: getComputedStyle(document.body).maxWidth,
      plots: [...document.querySelectorAll('[id^="plot-"]')].map((f) => ({ id: f.id, w: f.querySelector('svg')?.getBoundingClientRect().width ?? 0, lines: f.querySelectorAll('polyline').length })),
      text: document.body.innerText.slice(0, 2000),
    }));
    await cert.screenshot({ path: join(ARTIFACTS, `${String(++shotN).padStart(2, '0')}-acceptance-certificate.png`), fullPage: true }).catch(() => {});
    await cert.close();
    const server = await api('GET', `/acceptance/${accId}`);
    if (!info.text.includes(server.serial)) throw new Error(`the certificate does not name ${server.serial}`);
    if (info.verdict !== server.verdict) throw new Error(`the certificate's verdict ${info.verdict}, the daemon's ${server.verdict}`);
    if (info.styled !== '980px') throw new Error(`the certificate's CSS is not applied (body max-width ${info.styled})`);
    const empty = info.plots.filter((p) => !(p.w > 300 && p.lines > 0));
    if (!info.plots.length || empty.length) throw new Error(`certificate plots: ${JSON.stringify(info.plots)}`);
  }, { needs: ['acceptance: queue a battery; its measurements appear live; the battery verdict'] });

  await check('acceptance: with the stream down the battery page polls, and still shows every row and the verdict', async () => {
    // A tab whose WebSocket is refused (routeWebSocket closes it): the page must say so and poll.
    const p = await context.newPage();
    try {
      await p.routeWebSocket(/\/api\/v1\/stream/, (ws) => ws.close());
      if (tok) await p.addInitScript((t) => localStorage.setItem('jointrig.token', t), tok);
      // Queued behind a paused queue, so that the page is open before the battery starts.
      const recipe = (await api('GET', '/recipes')).recipes[0].name;
      await api('POST', '/queue/pause');
      let a;
      try {
        a = await api('POST', '/acceptance', { serial: S.main, recipe });
        await p.goto(`${base}/#/acceptance/${a.id}`);
        await p.waitForSelector('main[data-ready="true"]', { timeout: within(15000) });
        await p.waitForFunction(() => /Stream down: polled/.test(document.querySelector('[data-testid="live-source"]')?.textContent || ''), null, { timeout: within(10000) });
      } finally {
        await api('POST', '/queue/resume');
      }
      // Then only polling (every 2 s) can bring it to its end.
      await p.waitForFunction(() => ['finished', 'cancelled', 'interrupted'].includes(document.querySelector('main')?.dataset.state), null, { timeout: within(90000), polling: 200 });
      const server = await api('GET', `/acceptance/${a.id}`);
      const rows = await p.$$eval('[data-testid^="measurement-"]', (r) => r.length);
      const total = server.records.filter((r) => r.record === 'measurement').length;
      const label = (await p.textContent(tid('battery-verdict'))).trim();
      if (server.state !== 'finished' || (await p.getAttribute('main', 'data-state')) !== 'finished') throw new Error(`the battery is ${server.state}, the page ${await p.getAttribute('main', 'data-state')}`);
      if (rows !== total || label !== server.verdict) throw new Error(`${rows} rows of ${total}, verdict "${label}" (daemon ${server.verdict})`);
    } finally {
      await p.close();
    }
  }, { needs: ['acceptance: queue a battery; its measurements appear live; the battery verdict'] });

  await check("acceptance: its experiment's result page leads back to the battery", async () => {
    if (mock && !process.env.EXAMPLES_URL) return 'skip'; // the mock's batteries are not experiments
    const server = await api('GET', `/acceptance/${accId}`);
    await page.goto(`${base}/#/results/${server.experiment_id}`);
    await page.waitForSelector('main[data-ready="true"]', { timeout: within(15000) });
    await page.waitForSelector(`${tid('acceptance-of-experiment')} a[href="#/acceptance/${accId}"]`, { timeout: within(10000) });
    await problemsOrShot('acceptance-experiment');
    return undefined;
  }, { needs: ['acceptance: queue a battery; its measurements appear live; the battery verdict'] });

  await check('acceptance: the history of a serial, against golden units', async () => {
    // Two golden units with a battery each (queued through the API; the page queued the first).
    const ids = [];
    for (const g of [S.g1, S.g2]) ids.push((await api('POST', '/acceptance', { serial: g, recipe: (await api('GET', '/recipes')).recipes[0].name })).id);
    for (const i of ids) {
      for (let n = 0; n < 600; n++) {
        const a = await api('GET', `/acceptance/${i}`);
        if (['finished', 'cancelled', 'interrupted'].includes(a.state)) { if (a.state !== 'finished') throw new Error(`golden battery #${i} ended ${a.state}`); break; }
        if (n === 599) throw new Error(`golden battery #${i} did not finish`);
        await new Promise((r) => setTimeout(r, 100));
      }
    }
    await page.goto(`${base}/#/acceptance/${accId}`);
    await page.click(tid('history-link'));
    await page.waitForSelector(`${tid(`history-row-${accId}`)}`, { timeout: within(10000) });
    const hv = await page.getAttribute(tid(`history-verdict-${accId}`), 'data-state');
    const server = await api('GET', `/acceptance/${accId}`);
    if (hv !== String(server.verdict).toLowerCase()) throw new Error(`history verdict ${hv}, the daemon's ${server.verdict}`);
    await page.check(tid(`golden-${S.g1}`));
    await page.check(tid(`golden-${S.g2}`));
    await page.click(tid('golden-apply'));
    await page.waitForSelector(tid('golden-serials'), { timeout: within(10000) });
    const golden = await page.$$eval('[data-testid^="golden-"]:not([data-testid="golden-pick"]):not([data-testid="golden-serials"]):not([data-testid="golden-apply"]):not([data-testid="golden-clear"])', (els) => els.filter((e) => e.tagName === 'TD').map((e) => e.textContent));
    if (!golden.length || !golden.every((g) => /±/.test(g) && /\(n 2\)/.test(g))) throw new Error(`golden cells: ${golden.slice(0, 4).join(' | ')}`);
    const zs = await page.$$eval('[data-testid^="z-"]', (els) => els.map((e) => e.textContent.trim()));
    if (!zs.length || !zs.every((z) => /^z ([+−]\d+\.\d\d σ|sd 0)$/.test(z))) throw new Error(`z cells: ${zs.slice(0, 4).join(' | ')}`);
    await problemsOrShot('acceptance-history-golden');
  }, { needs: ['acceptance: queue a battery; its measurements appear live; the battery verdict'] });

  await check('acceptance: a viewer sees the joints, the battery and the certificate, but no forms', async () => {
    let viewer = null;
    if (process.env.BASE_URL || process.env.EXAMPLES_URL) {
      if (!tok) return 'skip'; // no tokens: everyone is admin
      viewer = (await api('POST', '/tokens', { name: `e2e-viewer-${stamp}`, role: 'viewer' })).token;
    } else {
      viewer = 'viewer-secret'; // the mock's
    }
    // A second tab of the same profile: its token is the origin's localStorage, set before the
    // page's scripts run, and the first tab's restored after.
    const p = await context.newPage();
    try {
      await p.addInitScript((t) => localStorage.setItem('jointrig.token', t), viewer);
      await p.goto(`${base}/#/acceptance`);
      await p.waitForSelector(rowOf(S.main), { timeout: within(15000) });
      await p.waitForSelector(tid('viewer-note'), { timeout: within(10000) });
      for (const t of ['joint-form', 'calibration-form', 'queue-acceptance']) {
        if (await p.$(tid(t))) throw new Error(`a viewer is shown the ${t}`);
      }
      await p.goto(`${base}/#/acceptance/${accId}`);
      await p.waitForSelector(tid('battery-verdict'), { timeout: within(10000) });
      if (await p.$(tid('acceptance-abort')) || await p.$(tid('acceptance-cancel'))) throw new Error('a viewer is shown abort or cancel');
      if (!(await p.$(tid('open-certificate')))) throw new Error('a viewer has no certificate');
      const problems = await pageProblems(p);
      await shot(p, 'acceptance-viewer');
      if (problems.length) throw new Error(problems.join(' | '));
    } finally {
      await p.close();
      await page.evaluate((t) => localStorage.setItem('jointrig.token', t), tok || '').catch(() => {});
    }
    return undefined;
  }, { needs: ['acceptance: queue a battery; its measurements appear live; the battery verdict'] });
}

// Signed out on a daemon with tokens: the E-STOP is shown and says what it needs.
async function signedOutEstop() {
  const base = (process.env.BASE_URL || '').replace(/\/+$/, '');
  await check('signed out, the E-STOP says a token is needed', async () => {
    if (!base || !process.env.TOKEN) return 'skip';
    const fresh = await context.browser()?.newContext?.().catch(() => null);
    const p = fresh ? await fresh.newPage() : await context.newPage();
    try {
      await p.goto(`${base}/#/rig`);
      if (!fresh) await p.evaluate(() => localStorage.removeItem('jointrig.token'));
      await p.goto(`${base}/#/signin`);
      await p.reload();
      await p.waitForSelector(tid('signin-token'), { timeout: within(10000) });
      await p.click(tid('estop'));
      await p.waitForSelector(`${tid('estop-alert')}:not([hidden])`, { timeout: within(5000) });
      const text = await p.textContent(tid('estop-alert'));
      if (!/token is needed/.test(text) || /401/.test(text)) throw new Error(`the e-stop alert reads "${text}"`);
      await shot(p, 'estop-signed-out');
    } finally {
      await p.close();
      await fresh?.close();
    }
  });
}

// The daemon stops (DAEMON_PID, the examples daemon): within seconds the supervisor and queue
// read "unknown" with the time since the last update, and an E-STOP says it was NOT delivered.
async function staleState(page) {
  const pid = Number(process.env.STALE_PID || 0);
  const base = (process.env.EXAMPLES_URL || '').replace(/\/+$/, '');
  await check('with the daemon stopped, the state is unknown, never a stale OK', async () => {
    if (!pid || !base) return 'skip';
    await page.goto(`${base}/#/queue`);
    await page.waitForSelector(`${tid('supervisor-state')}[data-state="ok"]`, { timeout: within(10000) });
    await page.waitForSelector(`${tid('ws-status')}[data-state="open"]`, { timeout: within(10000) });
    daemonKilled = true;
    process.kill(pid, 'SIGKILL');
    await page.waitForSelector(`${tid('supervisor-state')}[data-state="unknown"]`, { timeout: within(10000) });
    await page.waitForSelector(`${tid('queue-status')}[data-state="unknown"]`, { timeout: within(5000) });
    await page.waitForSelector(`${tid('queue-state-badge')}[data-state="unknown"]`, { timeout: within(5000) });
    await page.waitForTimeout(2100);
    const sup = await page.textContent(tid('supervisor-state'));
    const m = sup.match(/last update (\d+) s ago/);
    if (!m || Number(m[1]) < 2) throw new Error(`the supervisor badge reads "${sup}"`);
    if (/\bOK\b/.test(sup)) throw new Error(`the supervisor badge still says OK: "${sup}"`);
    await shot(page, 'stale-unknown');
  });
  await check('a failed e-stop says loudly that it was NOT delivered', async () => {
    if (!pid || !base) return 'skip';
    await page.click(tid('estop'));
    await page.waitForSelector(`${tid('estop-alert')}:not([hidden])`, { timeout: within(10000) });
    const text = await page.textContent(tid('estop-alert'));
    if (!/E-STOP NOT DELIVERED/.test(text)) throw new Error(`the e-stop alert reads "${text}"`);
    await shot(page, 'estop-not-delivered');
  });
}

async function main() {
  mkdirSync(ARTIFACTS, { recursive: true });
  let baseUrl = process.env.BASE_URL;
  let tokenValue = process.env.TOKEN;
  if (!baseUrl) {
    const { startMock } = await import('./mock_server.mjs');
    mock = await startMock({ port: 0, auth: process.env.E2E_MOCK_AUTH !== 'off' });
    baseUrl = mock.url;
    tokenValue ??= 'admin-secret';
    console.log(`# mock daemon at ${baseUrl}`);
  } else {
    console.log(`# daemon at ${baseUrl}`);
  }
  baseUrl = baseUrl.replace(/\/+$/, '');
  console.log(`# screenshots in ${ARTIFACTS}`);

  profileDir = mkdtempSync(join(tmpdir(), 'jointrig-e2e-'));
  context = await chromium.launchPersistentContext(profileDir, {
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    headless: true,
    viewport: { width: 1440, height: 900 },
    args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
      '--disable-component-update', '--disable-sync', '--disable-dev-shm-usage'],
  });
  const page = context.pages()[0] || await context.newPage();
  page.setDefaultTimeout(15000);
  const pageErrors = [];
  page.on('pageerror', (e) => pageErrors.push(`pageerror: ${e.message}`));
  page.on('console', (m) => {
    if (m.type() !== 'error') return;
    // After the stale check killed its daemon, the page's reconnects fail: expected.
    if (daemonKilled && /WebSocket connection to .* failed|ERR_CONNECTION_REFUSED/.test(m.text())) return;
    pageErrors.push(`console: ${m.text()}`);
  });

  if (process.env.E2E_ONLY === 'acceptance') {  // iterating: the acceptance page's checks only
    const base = (process.env.EXAMPLES_URL || baseUrl).replace(/\/+$/, '');
    const tok = process.env.EXAMPLES_URL ? process.env.EXAMPLES_TOKEN || '' : tokenValue;
    await page.goto(`${base}/#/signin`);
    if (tok) await page.evaluate((t) => localStorage.setItem('jointrig.token', t), tok);
    await page.reload();
    await acceptancePages(page, base, tok);
    return;
  }
  if (process.env.E2E_ONLY === 'results') {  // iterating: the examples daemon's checks only
    await resultPages(page, pageErrors);
    await signedOutEstop();
    await staleState(page);
    return;
  }
  let auth = true;
  await check('dashboard loads and reads /health', async () => {
    await page.goto(`${baseUrl}/#/rig`, { waitUntil: 'domcontentloaded', timeout: within(15000) });
    await page.waitForSelector(`${tid('estop')}`, { timeout: within(10000) });
    await page.waitForFunction(() => document.querySelector('[data-testid="daemon-info"]')?.textContent.includes('jointrigd'), null, { timeout: within(10000) });
    auth = !(await page.textContent(tid('daemon-info'))).includes('auth off');
  });

  await check('sign in with the token', async () => {
    if (!auth) {
      await page.goto(`${baseUrl}/#/signin`);
      await page.waitForSelector(tid('signin-noauth'), { timeout: within(10000) });
      await shot(page, 'signin-noauth');
      await page.click(tid('signin-continue'));
    } else {
      if (!tokenValue) throw new Error('the daemon has tokens configured: set TOKEN');
      await page.waitForSelector(tid('signin-token'), { timeout: within(10000) });
      await page.fill(tid('signin-token'), tokenValue);
      await shot(page, 'signin');
      await page.click(tid('signin-submit'));
    }
    const outcome = await page.waitForFunction(() => {
      if (location.hash.startsWith('#/rig')) return 'ok';
      const err = document.querySelector('[data-testid="signin"] [data-testid="error"]');
      return err ? err.textContent.replace(/×$/, '').trim() : false;
    }, null, { timeout: within(10000) });
    const o = await outcome.jsonValue();
    if (o !== 'ok') throw new Error(`sign-in refused: ${o}`);
    await page.waitForFunction(() => /signed in|no tokens/.test(document.querySelector('[data-testid="who"]')?.textContent || ''), null, { timeout: within(10000) });
  }, { needs: ['dashboard loads and reads /health'] });

  let planId = null;
  let rigPage = null;
  await check('generated form offers backdrive and shows field errors', async () => {
    await page.goto(`${baseUrl}/#/queue`);
    const select = await page.waitForSelector(tid('plan-type'), { timeout: within(15000) });
    const value = await select.evaluate((s) => {
      const o = [...s.options].find((x) => x.dataset.value === 'backdrive' || x.textContent.trim() === 'backdrive');
      return o ? o.value : null;
    });
    if (value === null) throw new Error('no "backdrive" alternative in the experiment type selector');
    await page.selectOption(tid('plan-type'), value);
    await page.waitForFunction(() => JSON.parse(document.querySelector('[data-testid="plan-json"]').value || '{}').type === 'backdrive', null, { timeout: within(5000) });
    // Client-side validation: a bounded number set far out of range must be flagged at its field.
    const bounded = await page.$('[data-testid="generated-form"] input[type="number"][max]:visible');
    if (bounded) {
      const before = await bounded.inputValue();
      const max = Number(await bounded.getAttribute('max'));
      await bounded.fill(String(max * 10 + 1));
      await page.click(tid('submit-plan'));
      await page.waitForSelector(`${tid('form-errors')}:not([hidden])`, { timeout: within(5000) });
      const fieldError = await bounded.evaluate((el) => el.closest('.field')?.querySelector('.field-error')?.textContent || '');
      if (!fieldError) throw new Error('the out-of-range field shows no error next to it');
      await shot(page, 'queue-form-error');
      await bounded.fill(before);
    }
  }, { needs: ['sign in with the token'] });

  await check('submit a backdrive experiment from the generated form', async () => {
    const sup = await page.getAttribute(tid('supervisor-state'), 'data-state');
    if (sup === 'tripped') throw new Error('the supervisor was already tripped before the test; reset it first');
    // Defaults stay as the schema gives them. What the schema leaves without a default (the
    // daemon's schema has few defaults) is filled like the daemon's own example,
    // rigs/plans/backdrive.json: the TTC with MNC, pushed by a 5 N m, 10 ms disturbance pulse.
    // The run lasts 4 s (real time; the example's 2 s, doubled, to give the rig page, open in a
    // second tab from before the submission, time to show it streaming; much longer, and the
    // pushed load drifts out of the daemon's load-angle window and trips it). A name, where the
    // schema has one, marks the run.
    const form = tid('generated-form');
    const fillIfEmpty = async (selector, value) => {
      const input = await page.$(`${form} ${selector}`);
      if (input && !(await input.inputValue())) await input.fill(String(value));
      return input;
    };
    const name = await page.$(`${form} [data-testid="field-name"]`);
    if (name) await name.fill(`e2e backdrive ${new Date().toISOString()}`);
    await fillIfEmpty('input[type="text"][data-testid="field-controller.type"]', 'ttc_mnc');
    // The daemon's schema makes the controller a drop-down of its enum.
    const ctrl = await page.$(`${form} select[data-testid="field-controller.type"]`);
    if (ctrl) {
      const v = await ctrl.evaluate((s) => [...s.options].find((o) => o.textContent.trim() === 'ttc_mnc')?.value ?? null);
      if (v === null) throw new Error('no ttc_mnc in the controller drop-down');
      await ctrl.selectOption(v);
    }
    const duration = await page.$(`${form} input[type="number"][data-testid="field-duration_s"]`);
    if (duration) await duration.fill('4');
    // The example's free load (a unilateral wall has no analytic response to compare with),
    // among the sim overrides, which the form keeps folded.
    await page.$eval(`${form} ${tid('collapsed-rig')}`, (d) => { d.open = true; }).catch(() => {});
    const mode = await page.$(`${form} select[data-testid="field-rig.environment.mode"]`);
    if (mode) {
      const none = await mode.evaluate((s) => [...s.options].find((o) => o.textContent.trim() === 'none')?.value ?? null);
      if (none !== null) await mode.selectOption(none);
    }
    const kind = await page.$(`${form} select[data-testid="oneof-disturbance"]`);
    if (kind) {
      // A disturbance kind whose required numbers have no default: the example's pulse.
      const unset = await page.$$eval(`${form} [data-path="disturbance"] input[type="number"][aria-required="true"]`,
        (els) => els.length === 0 || els.some((e) => e.value === ''));
      const pulse = await kind.evaluate((s) => [...s.options].find((o) => o.dataset.value === 'pulse')?.value ?? null);
      if (unset && pulse !== null) {
        await kind.selectOption(pulse);
        await fillIfEmpty('[data-testid="field-disturbance.amplitude"]', 5);
        await fillIfEmpty('[data-testid="field-disturbance.start_s"]', 0.1);
        await fillIfEmpty('[data-testid="field-disturbance.width_s"]', 0.01);
      }
    }
    for (const input of await page.$$(`${form} input[type="text"][aria-required="true"]`)) {
      if (!(await input.inputValue())) await input.fill('e2e');
    }
    // The rig page, in a second tab, listens to the stream before the experiment starts.
    rigPage = await context.newPage();
    rigPage.on('pageerror', (e) => pageErrors.push(`rig tab pageerror: ${e.message}`));
    await rigPage.goto(`${baseUrl}/#/rig`, { waitUntil: 'domcontentloaded', timeout: within(15000) });
    await rigPage.waitForSelector(`${tid('ws-status')}[data-state="open"]`, { timeout: within(15000) });
    await page.bringToFront();
    await page.click(tid('submit-plan'));
    const outcome = await page.waitForFunction(() => {
      const link = document.querySelector('[data-testid="submitted-link"]');
      if (link) return { id: link.dataset.id };
      const summary = document.querySelector('[data-testid="form-errors"]:not([hidden])');
      if (summary) return { error: `form: ${summary.textContent}` };
      const err = document.querySelector('[data-testid="plan-form"] ~ div [data-testid="error"], form [data-testid="error"]');
      if (err) return { error: `daemon: ${err.textContent.replace(/×$/, '').trim()}` };
      return false;
    }, null, { timeout: within(15000) });
    const o = await outcome.jsonValue();
    if (o.error) throw new Error(o.error);
    planId = Number(o.id);
    if (!Number.isInteger(planId) || planId <= 0) throw new Error(`bad id in the submit result: ${planId}`);
    // Progress over the stream, on the queue page (the 4 s run is paced in real time).
    const prog = await page.waitForSelector(`${tid(`progress-${planId}`)}[data-state="known"]`, { timeout: within(6000) }).catch(() => null);
    if (prog) {
      const text = await prog.textContent();
      if (!/elapsed [0-9.]+ s of 4 s · [0-9.]+ s remaining/.test(text)) throw new Error(`the queue page's progress reads "${text}"`);
      await shot(page, 'queue-submitted-progress');
    } else if (!FAST) {
      throw new Error('no progress of the running experiment on the queue page within 6 s');
    } else {
      await shot(page, 'queue-submitted');
    }
  }, { needs: ['generated form offers backdrive and shows field errors'] });

  await check('rig page streams live telemetry of the running experiment', async () => {
    // The daemon streams telemetry while an experiment runs (not while idle): the rig tab,
    // opened before the submission, must show this experiment's samples arriving.
    const rig = rigPage;
    await rig.bringToFront();
    const seen = () => rig.evaluate(() => ({
      live: document.querySelector('[data-testid="live-experiment"]')?.textContent ?? null,
      points: document.querySelector('[data-testid="live-plot-tau_s_Nm"]')?.dataset.points ?? null,
    }));
    try {
      await rig.waitForFunction((id) => document.querySelector('[data-testid="live-experiment"]')?.textContent.includes(`#${id}`),
        planId, { timeout: within(15000) });
      // The top bar says which experiment runs, from the stream's "started" event, while
      // its telemetry streams (it read "idle" until the next health poll).
      const badge = await rig.evaluate(() => document.getElementById('queue-status')?.textContent ?? null);
      if (badge !== `running #${planId}`) throw new Error(`the queue badge reads "${badge}" while #${planId} runs`);
      await rig.waitForFunction(() => Number(document.querySelector('[data-testid="live-plot-tau_s_Nm"]')?.dataset.points || 0) > 100, null, { timeout: within(15000) });
      await rig.waitForSelector(`${tid('timing-table')} td`, { timeout: within(10000) });
      const px = await colouredPixels(rig, tid('live-plots'));
      if (px < 100) throw new Error(`only ${px} coloured pixels on the live plots`);
      await shot(rig, 'rig-live');
    } catch (e) {
      await shot(rig, 'rig-live-missing');
      throw new Error(`${e.message.split('\n')[0]}; the rig page shows ${JSON.stringify(await seen())}`);
    } finally {
      await rig.close();
      rigPage = null;
      await page.bringToFront();
    }
  }, { needs: ['submit a backdrive experiment from the generated form'] });

  await check('the experiment completes (results list)', async () => {
    await page.goto(`${baseUrl}/#/results`);
    await page.waitForSelector(tid(`results-row-${planId}`), { timeout: within(15000) });
    const final = await page.waitForFunction((id) => {
      const s = document.querySelector(`[data-testid="status-${id}"]`)?.dataset.state;
      return ['completed', 'failed', 'tripped', 'cancelled', 'interrupted'].includes(s) ? s : false;
    }, planId, { timeout: within(90000), polling: 250 });
    const status = await final.jsonValue();
    await shot(page, 'results');
    if (status !== 'completed') throw new Error(`experiment ${planId} ended ${status}`);
  }, { needs: ['submit a backdrive experiment from the generated form'] });

  await check("the result's Bode plot is drawn", async () => {
    await page.click(tid(`results-link-${planId}`));
    await page.waitForFunction((id) => location.hash === `#/results/${id}`, planId, { timeout: within(5000) });
    await page.waitForSelector(`${tid('bode-plot')} canvas`, { timeout: within(20000) });
    await page.waitForSelector(`${tid('metrics-table')}`, { timeout: within(5000) });
    const series = await page.$$eval(`${tid('bode-plot-mag')} .u-legend .u-series`, (els) => els.length - 1);
    if (series < 2) throw new Error(`the magnitude plot has ${series} series; expected the measurement and a reference (analytic or the ideal 1/J_ln) at least`);
    const points = Number(await page.getAttribute(tid('bode-plot-mag'), 'data-points'));
    if (!(points > 10)) throw new Error(`the magnitude plot has ${points} points`);
    const px = await colouredPixels(page, tid('bode-plot'));
    if (px < 300) throw new Error(`only ${px} coloured pixels on the Bode canvases`);
    await page.waitForSelector(`${tid('time-plots')} canvas`, { timeout: within(10000) });
    const labels = await page.$$eval(`${tid('bode-plot-mag')} .u-legend .u-series`, (els) => els.map((e) => e.textContent));
    if (!labels.some((l) => /analytic/.test(l))) throw new Error(`no analytic curve on the magnitude plot (series: ${labels.join(' | ')})`);
    await shot(page, 'result-bode');
  }, { needs: ['the experiment completes (results list)'] });

  await check('the analysis page draws a Bode plot, margins, the command response and the back-drivability', async () => {
    await page.goto(`${baseUrl}/#/analysis`);
    await page.waitForSelector(`${tid('analysis-form')} select`, { timeout: within(15000) });
    const points = Number(await page.inputValue(`${tid('analysis-form')} input[type="number"][max="5000"]`));
    await page.click(tid('analysis-bode'));
    await page.waitForSelector(`${tid('analysis-bode-plot')} canvas`, { timeout: within(15000) });
    await page.waitForSelector(`${tid('margins-table')} ${tid('margins-row-0')}`, { timeout: within(15000) });
    const drawn = Number(await page.getAttribute(tid('analysis-bode-plot-mag'), 'data-points'));
    if (!(drawn >= points && points > 10)) throw new Error(`the Bode magnitude plot has ${drawn} points for a ${points}-point request`);
    const stability = await page.getAttribute(tid('margins-stability-0'), 'data-state');
    if (!['stable', 'marginal', 'unstable'].includes(stability)) throw new Error(`margins row 0 reads closed loop "${stability}"`);
    const px = await colouredPixels(page, tid('analysis-bode-plot'));
    if (px < 300) throw new Error(`only ${px} coloured pixels on the analysis Bode canvases`);
    await page.click(tid('analysis-drivability'));
    await page.waitForSelector(`${tid('drivability-plot')} canvas`, { timeout: within(15000) });
    const series = await page.$$eval(`${tid('drivability-plot-mag')} .u-legend .u-series`, (els) => els.map((e) => e.textContent));
    if (!series.some((l) => /ideal/.test(l))) throw new Error(`no ideal 1/J_ln line on the back-drivability plot (series: ${series.join(' | ')})`);
    await page.click(tid('analysis-response'));
    await page.waitForSelector(`${tid('response-plot')} canvas`, { timeout: within(15000) });
    const caption = await page.textContent(tid('response-caption'));
    if (!/from ref to plant\.tau_s_true_Nm/.test(caption) || !/DC gain 1\b/.test(caption) || !/bandwidth [0-9.]+ rad\/s/.test(caption)) {
      throw new Error(`the command response caption reads "${caption}"`);
    }
    const respPoints = Number(await page.getAttribute(tid('response-plot-mag'), 'data-points'));
    if (!(respPoints >= points)) throw new Error(`the command response plot has ${respPoints} points for a ${points}-point request`);
    await shot(page, 'analysis');
  }, { needs: ['sign in with the token'] });

  await check('E-STOP trips the supervisor and shows it', async () => {
    await page.click(tid('estop'));
    await page.waitForSelector(`${tid('supervisor-state')}[data-state="tripped"]`, { timeout: within(10000) });
    await page.waitForSelector(`${tid('trip-banner')}:not([hidden])`, { timeout: within(5000) });
    const text = await page.textContent(tid('supervisor-state'));
    if (!/TRIPPED/.test(text)) throw new Error(`supervisor badge reads "${text}"`);
    await shot(page, 'estop-tripped');
  }, { needs: ['sign in with the token'] });

  await check('Reset clears the trip (admin)', async () => {
    const button = await page.waitForSelector(tid('reset'), { state: 'visible', timeout: within(5000) });
    if (await button.isDisabled()) return 'skip'; // not an admin token: nothing to check
    await button.click();
    await page.waitForSelector(`${tid('supervisor-state')}[data-state="ok"]`, { timeout: within(10000) });
    await shot(page, 'reset');
    return undefined;
  }, { needs: ['E-STOP trips the supervisor and shows it'] });

  await resultPages(page, pageErrors);
  if (process.env.EXAMPLES_URL) await acceptancePages(page, process.env.EXAMPLES_URL.replace(/\/+$/, ''), process.env.EXAMPLES_TOKEN || '');
  else if (mock) await acceptancePages(page, baseUrl, tokenValue);
  else await check('acceptance page', async () => 'skip');
  await signedOutEstop();
  await staleState(page);

  await check('no uncaught errors in the page', async () => {
    // 401/403 of the admin probe and 409s the pages handle are logged by chromium as failed
    // resources; they are not script errors.
    const real = pageErrors.filter((e) => !/Failed to load resource/.test(e));
    if (real.length) throw new Error(real.slice(0, 3).join(' | '));
  });
}

try {
  await main();
} catch (e) {
  results.push({ name: 'harness', status: 'fail' });
  console.log(`FAIL - harness: ${e?.stack || e}`);
}
clearTimeout(watchdog);
const failed = report();
await shutdown(failed ? 1 : 0);
