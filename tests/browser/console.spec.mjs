// Browser test of the operator console: Debian's chromium, headless, driven by playwright-core
// against a real thermoformd --hil. Open the console, log in, upload a model and see its job
// finish with its pictures, start a cycle and see the phases advance and the chart grow,
// inject a fault and see the banner, acknowledge, reset.
//   node console.spec.mjs BUILD_DIR     (scripts/test runs it; exit 0 = pass)
import { chromium } from 'playwright-core';
import { spawn } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const root = resolve(here, '..', '..');
const build = resolve(process.argv[2] || join(root, 'build'));
const data = mkdtempSync(join(tmpdir(), 'tfd-browser-'));
const deadline = Date.now() + 150_000;
let daemon, browser, failed = false;

function check(cond, what) {
  if (!cond) throw new Error('FAILED: ' + what);
  console.log('ok - ' + what);
}

async function main() {
  daemon = spawn(join(build, 'bin', 'thermoformd'), ['--hil', '--hil-speed', '50', '--data', data, '--http', '127.0.0.1:0'],
                 { stdio: ['ignore', 'pipe', 'pipe'] });
  let log = '';
  daemon.stderr.on('data', (d) => { log += d; });
  const url = await new Promise((res, rej) => {
    let out = '';
    daemon.stdout.on('data', (d) => { out += d; const m = out.match(/listening on (http:\/\/127\.0\.0\.1:\d+)\//); if (m) res(m[1]); });
    daemon.on('exit', (c) => rej(new Error('thermoformd exited ' + c + ': ' + log)));
    setTimeout(() => rej(new Error('thermoformd did not start: ' + log)), 30000);
  });
  const creds = JSON.parse(readFileSync(join(data, 'admin-credentials.json'), 'utf8'));
  // A fresh profile (--user-data-dir) per run: playwright passes it for a persistent context.
  browser = await chromium.launchPersistentContext(join(data, 'chromium-profile'), {
    executablePath: '/usr/bin/chromium', headless: true, bypassCSP: true /* waitForFunction evaluates code; the console's own CSP forbids eval */, viewport: { width: 1024, height: 1366 },  // a tablet, portrait
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
           '--disable-component-update', '--disable-sync'],
  });
  const page = browser.pages()[0] || await browser.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(url + '/');
  await page.getByTestId('login-password').fill(creds.password);
  await page.getByTestId('login-submit').click();
  await page.waitForFunction(() => document.getElementById('link').textContent === 'controller connected', null, { timeout: 20000 });
  check(true, 'console opened, logged in, controller connected');

  // A job: the bundled pyramid at a low triangle count, so prepare finishes in seconds.
  await page.locator('#triangles').fill('300');
  await page.getByTestId('model-file').setInputFiles(join(root, 'examples', 'pyramid.stl'));
  await page.locator('#upload button[type=submit]').click();
  await page.waitForSelector('[data-job][data-status="completed"]', { timeout: 120000 });
  await page.waitForFunction(() => [...document.querySelectorAll('[data-testid=job-picture]')].filter((i) => i.complete && i.naturalWidth > 0).length >= 2,
                             null, { timeout: 20000 });
  const pics = await page.locator('[data-testid=job-picture]').count();
  check(pics >= 2, `job finished with its pictures (${pics} shown)`);

  // A cycle: confirmation, phases, chart.
  await page.waitForFunction(() => !document.getElementById('start').disabled, null, { timeout: 20000 });
  await page.getByTestId('start').click();
  await page.getByTestId('confirm').click();
  await page.waitForSelector('#phases li.current[data-phase=heat]', { timeout: 15000 });
  const n1 = Number(await page.getByTestId('chart-count').textContent());
  await page.waitForSelector('#phases li.current[data-phase=soak], #phases li.current[data-phase=raise], #phases li.current[data-phase=vacuum]',
                             { timeout: 60000 });
  await page.waitForFunction((n) => Number(document.getElementById('chart-count').textContent) > n + 4, n1, { timeout: 20000 });
  check(true, 'phases advanced past heat and the chart grew');

  // A fault: the banner with its cause and remedy, acknowledge, reset.
  await page.getByRole('button', { name: 'Simulator' }).click();
  await page.getByTestId('hil-fault-guard_open').click();
  await page.waitForSelector('#banner:not(.hidden)', { timeout: 15000 });
  const text = await page.getByTestId('banner').textContent();
  check(/guard_open/.test(text) && /guard/i.test(await page.locator('#banner-remedy').textContent()), 'the fault banner shows the cause and remedy');
  await page.getByTestId('ack').click();
  await page.waitForSelector('#banner.acknowledged', { timeout: 5000 });
  check(true, 'acknowledged: the alarm stays latched');
  await page.getByTestId('hil-clear-all').click();
  await page.waitForTimeout(700);  // the dangerous buttons are locked briefly after any dialog
  await page.getByTestId('reset').click();
  await page.getByTestId('confirm').click();
  await page.waitForSelector('#banner.hidden', { state: 'attached', timeout: 15000 });
  check(!/fault/.test(await page.getByTestId('state').textContent()), 'reset cleared the fault and the banner');
  check(errors.length === 0, 'no script errors (' + errors.join('; ') + ')');
  if (Date.now() > deadline) throw new Error('the browser test took too long');
}

main().catch((e) => { failed = true; console.error(e.message); }).finally(async () => {
  if (browser) await browser.close();
  if (daemon) daemon.kill('SIGTERM');
  await new Promise((r) => setTimeout(r, 500));
  rmSync(data, { recursive: true, force: true });
  process.exit(failed ? 1 : 0);
});
