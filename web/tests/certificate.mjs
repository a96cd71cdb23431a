// Browser test of an acceptance certificate (daemon/acceptance/certificate.hpp): headless Debian
// chromium via playwright-core opens the HTML file with every network request refused, checks
// that it needs none, that every plot is drawn, that nothing overflows the page and that it
// prints (PDF), and keeps a screenshot and the PDF.
//   node web/tests/certificate.mjs CERTIFICATE.html ARTIFACT_DIR PLOT_ID...
import { chromium } from 'playwright-core';
import { mkdirSync, mkdtempSync, rmSync, statSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { pathToFileURL } from 'node:url';

const [file, artifacts, ...plotIds] = process.argv.slice(2);
if (!file || !artifacts || plotIds.length === 0) {
  console.error('usage: certificate.mjs CERTIFICATE.html ARTIFACT_DIR PLOT_ID...');
  process.exit(2);
}
mkdirSync(artifacts, { recursive: true });
const failures = [];
const check = (ok, what) => { if (!ok) failures.push(what); };

const profileDir = mkdtempSync(join(tmpdir(), 'jointrig-cert-'));
const context = await chromium.launchPersistentContext(profileDir, {
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  headless: true,
  viewport: { width: 1100, height: 900 },
  offline: true,
  args: ['--no-sandbox', '--disable-gpu', '--no-first-run', '--disable-background-networking',
    '--disable-component-update', '--disable-sync', '--disable-dev-shm-usage'],
});
try {
  const url = pathToFileURL(resolve(file)).href;
  const requested = [];
  await context.route('**/*', (route) => {
    const u = route.request().url();
    if (u === url) return route.continue();
    requested.push(u);
    return route.abort();
  });
  const page = await context.newPage();
  const errors = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(url, { waitUntil: 'load' });
  check(requested.length === 0, `it requested ${requested.join(', ')}`);
  check(errors.length === 0, `console errors: ${errors.join('; ')}`);
  const verdict = await page.textContent('#verdict');
  check(/^(PASS|MARGINAL|FAIL|ERROR|INCOMPLETE)$/.test((verdict || '').trim()), `verdict "${verdict}"`);
  const rows = await page.$$eval('#measurements tr', (r) => r.length - 1);
  check(rows > 0, 'no measurement rows');
  for (const id of plotIds) {
    const info = await page.$eval(`#plot-${id}`, (f) => {
      const svg = f.querySelector('svg');
      const lines = [...f.querySelectorAll('polyline')];
      const box = svg ? svg.getBoundingClientRect() : { width: 0, height: 0 };
      const points = lines.reduce((n, l) => n + l.points.numberOfItems, 0);
      return { width: box.width, height: box.height, lines: lines.length, points };
    }).catch(() => null);
    check(info !== null, `plot ${id} missing`);
    if (info) {
      check(info.width > 300 && info.height > 100, `plot ${id} is ${info.width}x${info.height}`);
      check(info.lines > 0 && info.points > 2, `plot ${id} has ${info.lines} lines, ${info.points} points`);
    }
  }
  const overflow = await page.evaluate(() => document.documentElement.scrollWidth - document.documentElement.clientWidth);
  check(overflow <= 0, `horizontal overflow ${overflow}px`);
  await page.screenshot({ path: join(artifacts, 'certificate.png'), fullPage: true });
  await page.emulateMedia({ media: 'print' });
  await page.pdf({ path: join(artifacts, 'certificate.pdf'), format: 'A4', printBackground: true });
  check(statSync(join(artifacts, 'certificate.pdf')).size > 10000, 'the PDF is nearly empty');
  await page.screenshot({ path: join(artifacts, 'certificate-print.png'), fullPage: true });
} finally {
  await context.close();
  rmSync(profileDir, { recursive: true, force: true });
}
if (failures.length > 0) {
  for (const f of failures) console.error(`FAIL: ${f}`);
  process.exit(1);
}
console.log(`certificate ok: ${plotIds.length} plots, screenshots and PDF in ${artifacts}`);
