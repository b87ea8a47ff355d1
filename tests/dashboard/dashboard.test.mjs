// The dashboard in headless Chromium against the real `towerscan serve`:
//   node dashboard.test.mjs TOWERSCAN_BINARY NODE_MODULES_DIR
// (run by run.sh, ctest dashboard_browser). One segment is uploaded over the API, the
// other through the page's upload form; the page must then show, by polling alone, the
// automatic check's four corner errors equal to the report JSON's, to 2 decimals.
import { spawn, execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import assert from 'node:assert/strict';

const [binary, nodeModules] = process.argv.slice(2);
if (!binary || !nodeModules) {
  console.error('usage: node dashboard.test.mjs TOWERSCAN_BINARY NODE_MODULES_DIR');
  process.exit(2);
}
const { chromium } = createRequire(join(resolve(nodeModules), 'x.js'))('playwright-core');

const TOKEN = 'dashboard-test-token';
const TOWER = 'T1';
// Markup in a name must arrive as text, never as elements.
const UPPER_SEGMENT = 'S13 <img src=x id=injected>';
const LOWER_SEGMENT = 'S14';
const work = mkdtempSync(join(tmpdir(), 'towerscan-dashboard-'));
const failures = [];
let server;
let openServer;
let context;

function check(name, fn) {
  try {
    fn();
    console.log(`ok: ${name}`);
  } catch (e) {
    failures.push(name);
    console.log(`FAIL: ${name}\n  ${e.message.split('\n').join('\n  ')}`);
  }
}

// With `token` null the server has none (the default of `make serve`).
function startServer(dataDir = join(work, 'var'), token = TOKEN) {
  return new Promise((resolve, reject) => {
    const args = ['serve', '--port', '0', '--data-dir', dataDir];
    if (token) args.push('--token', token);
    const child = spawn(binary, args, { stdio: ['ignore', 'pipe', 'pipe'] });
    let out = '';
    let err = '';
    const timer = setTimeout(() => reject(new Error(`no "listening on" line in 20 s: ${err}`)), 20000);
    child.stdout.on('data', (d) => {
      out += d;
      const m = /listening on (http:\/\/[^\s]+)/.exec(out);
      if (m) {
        clearTimeout(timer);
        resolve({ child, base: m[1].replace(/\/$/, ''), log: () => err });
      }
    });
    child.stderr.on('data', (d) => {
      err += d;
    });
    child.on('exit', (code) => reject(new Error(`towerscan serve exited with ${code}: ${err}`)));
  });
}

async function api(path, init = {}) {
  const res = await fetch(server.base + path, {
    ...init,
    headers: { Authorization: `Bearer ${TOKEN}`, ...(init.headers || {}) },
  });
  return res;
}

async function waitFor(what, fn, timeoutMs) {
  const deadline = Date.now() + timeoutMs;
  for (;;) {
    const value = await fn();
    if (value) return value;
    if (Date.now() > deadline) throw new Error(`timed out after ${timeoutMs} ms waiting for ${what}`);
    await new Promise((r) => setTimeout(r, 250));
  }
}

// Waits until the <img> has decoded its picture; returns its src.
async function shownPicture(page, selector) {
  await page.waitForFunction(
    (sel) => {
      const img = document.querySelector(sel);
      return img && img.complete && img.naturalWidth > 0;
    },
    selector,
    { timeout: 15000 },
  );
  return page.getAttribute(selector, 'src');
}

async function main() {
  execFileSync(binary, ['synth', join(work, 'pair'), '--points', '200000', '--seed', '1'], {
    stdio: ['ignore', 'ignore', 'pipe'], // its "few points on the faces" warnings are expected
  });
  server = await startServer();
  const query = (segment, order) =>
    new URLSearchParams({ tower: TOWER, segment, order: String(order), units: 'mm' }).toString();
  const put = await api(`/api/v1/scans?${query(UPPER_SEGMENT, 13)}`, {
    method: 'PUT',
    body: readFileSync(join(work, 'pair', 'upper.ply')),
  });
  assert.equal(put.status, 202, await put.text());

  context = await chromium.launchPersistentContext(join(work, 'chromium-profile'), {
    executablePath: '/usr/bin/chromium',
    headless: true,
    args: [
      '--headless',
      '--no-sandbox',
      '--disable-gpu',
      '--disable-background-networking',
      '--disable-component-update',
      '--no-first-run',
      '--disable-sync',
      '--disable-quic',
    ],
  });
  const page = context.pages()[0] || (await context.newPage());
  const consoleErrors = [];
  page.on('console', (msg) => {
    if (msg.type() === 'error') consoleErrors.push(msg.text());
  });
  page.on('pageerror', (e) => consoleErrors.push(`page error: ${e.message}`));

  const response = await page.goto(`${server.base}/`);
  check('the page loads without a token', () => assert.equal(response.status(), 200));
  const headers = response.headers();
  check('the page has a strict Content-Security-Policy', () => {
    assert.match(headers['content-security-policy'], /script-src 'self'/);
    assert.doesNotMatch(headers['content-security-policy'], /unsafe-inline|unsafe-eval/);
  });
  check('the page is text/html', () => assert.match(headers['content-type'], /^text\/html/));

  await page.waitForFunction(() => document.getElementById('status').textContent.includes('401'));
  const refused = await page.$eval('#status', (p) => ({ text: p.textContent, error: p.classList.contains('error') }));
  check('without the token the page says it needs one', () => {
    assert.match(refused.text, /token/);
    assert.ok(refused.error);
  });

  await page.fill('#token', TOKEN);
  await page.click('#token-form button[type=submit]');
  await page.waitForSelector('#segments tbody tr');
  const stored = await page.evaluate(() => sessionStorage.getItem('towerscan.token'));
  check('sessionStorage holds the token', () => assert.equal(stored, TOKEN));

  // The second segment through the upload form.
  await page.fill('#upload input[name=tower]', TOWER);
  await page.fill('#upload input[name=segment]', LOWER_SEGMENT);
  await page.fill('#upload input[name=order]', '14');
  await page.setInputFiles('#upload input[name=file]', join(work, 'pair', 'lower.ply'));
  await page.click('#upload button[type=submit]');
  await page.waitForFunction(
    () => /stored; job \d+ queued/.test(document.getElementById('upload-result').textContent),
    null,
    { timeout: 30000 },
  );

  const summary = await waitFor(
    'the automatic check',
    async () => {
      const res = await api(`/api/v1/towers/${TOWER}/assembly-checks`);
      const doc = await res.json();
      return (doc.assembly_checks || []).find((c) => c.state === 'succeeded' || c.state === 'failed');
    },
    60000,
  );
  assert.equal(summary.state, 'succeeded', JSON.stringify(summary));
  const report = await (await api(`/api/v1/assembly-checks/${summary.id}`)).json();
  const plot = await api(`/api/v1/assembly-checks/${summary.id}/plot.svg`);
  check('the check\'s picture is served', () => assert.equal(plot.status, 200));

  // Polling alone (no reload) must bring the table.
  const rowSelector = `article.check[data-check="${summary.id}"] table.corners tbody tr`;
  await page.waitForFunction((sel) => document.querySelectorAll(sel).length === 4, rowSelector, {
    timeout: 30000,
  });
  const rows = await page.$$eval(rowSelector, (trs) =>
    trs.map((tr) => ({
      corner: tr.cells[0].textContent,
      cells: [...tr.cells].slice(1, 5).map((td) => td.textContent),
      beyond: tr.classList.contains('beyond'),
      flag: tr.cells[5].textContent,
    })),
  );
  check('the table lists the report\'s four corners in order', () =>
    assert.deepEqual(
      rows.map((r) => r.corner),
      report.pairs.map((p) => p.corner),
    ),
  );
  for (const [i, pair] of report.pairs.entries()) {
    const row = rows[i];
    check(`${pair.corner}: error_mm, dx_mm, dy_mm, dz_mm as in the report`, () => {
      const want = [pair.error_mm, pair.dx_mm, pair.dy_mm, pair.dz_mm];
      row.cells.forEach((text, k) => {
        assert.ok(Math.abs(Number(text) - want[k]) <= 0.005 + 1e-9, `${text} vs ${want[k]}`);
        assert.equal(text, want[k].toFixed(2));
      });
    });
    check(`${pair.corner}: beyond-tolerance flag`, () => {
      const beyond = pair.error_mm > report.tolerance_mm;
      assert.equal(row.beyond, beyond);
      assert.equal(row.flag, beyond ? 'beyond tolerance' : 'ok');
    });
  }
  const card = `article.check[data-check="${summary.id}"]`;
  const verdict = await page.textContent(`${card} .verdict`);
  const maxError = await page.textContent(`${card} .max-error`);
  const tolerance = await page.textContent(`${card} .tolerance`);
  check('verdict, max error and tolerance', () => {
    assert.equal(verdict, report.within_tolerance ? 'PASS' : 'FAIL');
    assert.equal(maxError, `${report.max_error_mm.toFixed(2)} mm`);
    assert.equal(tolerance, `${report.tolerance_mm.toFixed(2)} mm`);
  });

  const src = await shownPicture(page, `${card} img`);
  check('the picture is shown from a blob: URL', () => assert.match(src, /^blob:/));

  const names = await page.$$eval('#segments tbody tr td:first-child', (tds) => tds.map((td) => td.textContent));
  const injected = await page.$$('#injected');
  check('names with markup are shown as text', () => {
    assert.ok(names.includes(UPPER_SEGMENT), JSON.stringify(names));
    assert.equal(injected.length, 0);
  });

  await page.click(`#segments tbody tr[data-scan="1"] button`);
  await page.waitForSelector('#scan:not([hidden]) dd');
  const scanTitle = await page.textContent('#scan-title');
  check('a scan\'s details open from its row', () => assert.equal(scanTitle, `Scan 1: ${TOWER} / ${UPPER_SEGMENT}`));
  // Each face picture the server has is shown; a face it has none of says so.
  for (const face of ['upper', 'lower']) {
    const status = (await api(`/api/v1/scans/1/faces/${face}/plot.svg`)).status;
    const figure = `#scan-faces figure[data-face="${face}"]`;
    if (status === 200) {
      const faceSrc = await shownPicture(page, `${figure} img`);
      check(`scan 1's ${face} face picture is shown from a blob: URL`, () => assert.match(faceSrc, /^blob:/));
    } else {
      await page.waitForSelector(`${figure} .picture-unavailable`, { timeout: 15000 });
      const note = await page.textContent(`${figure} .picture-unavailable`);
      check(`scan 1's ${face} face: "picture unavailable" for HTTP ${status}`, () =>
        assert.match(note, new RegExp(`HTTP ${status}`)),
      );
    }
  }

  const shot = process.env.DASHBOARD_SCREENSHOT; // a full-page PNG to look at
  if (shot) await page.screenshot({ path: shot, fullPage: true });

  // A reload keeps the token (sessionStorage) and shows the table again.
  await page.reload();
  await page.waitForFunction((sel) => document.querySelectorAll(sel).length === 4, rowSelector, {
    timeout: 15000,
  });
  const kept = await page.inputValue('#token');
  check('after a reload the token is still there and used', () => assert.equal(kept, TOKEN));

  check('no console errors (CSP violations included)', () => {
    const unexpected = consoleErrors.filter(
      // The first load is refused for want of a token; a missing face answers 404.
      (text) => !/status of 401|status of 404/.test(text),
    );
    assert.deepEqual(unexpected, []);
  });

  // Without a token the server refuses other sites' pages (Origin, Sec-Fetch-Site); the
  // page's own upload is same-origin and must still pass.
  openServer = await startServer(join(work, 'open-var'), null);
  await page.goto(`${openServer.base}/`);
  await page.fill('#upload input[name=tower]', 'T2');
  await page.fill('#upload input[name=segment]', 'S1');
  await page.setInputFiles('#upload input[name=file]', join(work, 'pair', 'lower.ply'));
  await page.click('#upload button[type=submit]');
  const openResult = await page.waitForFunction(
    () => {
      const text = document.getElementById('upload-result').textContent;
      return /stored; job \d+ queued|failed/.test(text) && text;
    },
    null,
    { timeout: 30000 },
  );
  const openText = await openResult.jsonValue();
  check('without a token the page\'s own upload is accepted', () =>
    assert.match(openText, /stored; job \d+ queued/),
  );
}

try {
  await main();
} catch (e) {
  failures.push(e.message);
  console.log(`FAIL: ${e.stack}`);
  if (server) console.log(`server log:\n${server.log()}`);
} finally {
  if (context) await context.close();
  if (server) server.child.kill('SIGTERM');
  if (openServer) openServer.child.kill('SIGTERM');
  rmSync(work, { recursive: true, force: true });
}
console.log(failures.length ? `${failures.length} check(s) failed` : 'dashboard: all checks passed');
process.exit(failures.length ? 1 : 0);
