// The dashboard in headless Chromium against the real `towerscan serve`:
//   node dashboard.test.mjs TOWERSCAN_BINARY NODE_MODULES_DIR
// (run by run.sh, ctest dashboard_browser). One segment is uploaded over the API, the
// other through the page's upload form; the page must then show, by polling alone, the
// automatic check's four corner errors equal to the report JSON's, to 2 decimals.
import { execFileSync } from 'node:child_process';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import assert from 'node:assert/strict';
import { check, fetchWithToken, run, startServer, testSetup } from '../support/harness.mjs';

const { binary, lib: { chromium }, work } = testSetup('dashboard', 'playwright-core');
const TOKEN = 'dashboard-test-token';
const TOWER = 'T1';
// Markup in a name must arrive as text, never as elements.
const UPPER_SEGMENT = 'S13 <img src=x id=injected>';
const LOWER_SEGMENT = 'S14';
let server;
let context;

const api = (path, init) => fetchWithToken(server.base + path, TOKEN, init);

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
  server = await startServer(binary, join(work, 'var'), TOKEN);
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
  // The units: metres detected for a PTX file (and said so), no default for a PLY one.
  await page.setInputFiles('#upload input[name=file]', { name: 'station.ptx', mimeType: 'text/plain', buffer: Buffer.from('') });
  const ptxUnits = await page.inputValue('#upload select[name=units]');
  const ptxNote = await page.textContent('#units-note');
  await page.setInputFiles('#upload input[name=file]', join(work, 'pair', 'lower.ply'));
  const plyUnits = await page.inputValue('#upload select[name=units]');
  const refusedBlank = await page.$eval('#upload', (form) => !form.checkValidity());
  check('the units: m detected and shown for PTX; none by default for PLY, which the form refuses', () => {
    assert.equal(ptxUnits, 'm');
    assert.match(ptxNote, /PTX coordinates are metres/);
    assert.equal(plyUnits, '');
    assert.ok(refusedBlank);
  });
  await page.selectOption('#upload select[name=units]', 'mm');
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

  // The placement of N+1 on N and the predicted contact, as the report gives them.
  const shownPlacement = await page.$eval(`${card} p.placement`, (p) => {
    const text = (cls) => (p.querySelector(`.${cls}`) ? p.querySelector(`.${cls}`).textContent : null);
    return {
      mode: text('mode'),
      rule: text('rule'),
      lean: text('lean'),
      leanTop: text('lean-top'),
      twist: text('twist'),
      orientation: text('orientation'),
      ambiguous: p.querySelector('.ambiguous').classList.contains('yes'),
      ambiguousText: text('ambiguous'),
      contact: text('contact-ratio'),
    };
  });
  check('the placement: mode, rule, lean, twist, orientation and ambiguity as in the report', () => {
    const pl = report.placement;
    assert.equal(shownPlacement.mode, pl.mode);
    assert.equal(shownPlacement.rule, pl.mode === 'seated' ? pl.rule : null);
    assert.equal(shownPlacement.lean, `${pl.lean_mrad.toFixed(3)} mrad`);
    assert.equal(shownPlacement.leanTop, `${pl.lean_mm_at_top.toFixed(2)} mm`);
    assert.equal(shownPlacement.twist, `${pl.twist_deg.toFixed(4)}°`);
    assert.equal(shownPlacement.orientation, `${pl.orientation.chosen_deg.toFixed(0)}°`);
    assert.equal(shownPlacement.ambiguous, pl.orientation.ambiguous);
    assert.match(shownPlacement.ambiguousText, pl.orientation.ambiguous ? /^ambiguous/ : /^(unambiguous|as the files lie)$/);
  });
  check('the contact ratio at g as in the report', () => {
    const ratio = report.joint.contact_ratio;
    assert.equal(shownPlacement.contact, ratio === null ? 'no cell has a verdict' : `${(100 * ratio).toFixed(1)} %`);
  });
  const seatedColumns = await page.$$eval(`${card} table.corners tbody tr`, (trs) =>
    trs.map((tr) => [9, 10].map((i) => tr.cells[i].textContent)),
  );
  check('the corner table gives each corner\'s in-plane step and gap as in the report', () => {
    for (const [i, pair] of report.pairs.entries()) {
      assert.deepEqual(seatedColumns[i], [pair.in_plane_mm.toFixed(2), pair.gap_mm.toFixed(2)]);
    }
  });

  const src = await shownPicture(page, `${card} img`);
  check('the picture is shown from a blob: URL', () => assert.match(src, /^blob:/));
  const size = await page.$eval(`${card} img`, (img) => ({ shown: img.width, natural: img.naturalWidth }));
  check('the picture is shown at its full size', () => {
    assert.ok(size.natural >= 1000, JSON.stringify(size));
    assert.equal(size.shown, size.natural);
  });
  const links = await page.$$eval(`${card} a[download]`, (as) => as.map((a) => ({ name: a.download, href: a.href })));
  check('the check links its SVG and its report for download', () => {
    assert.ok(links.some((l) => l.name === `check-${summary.id}.svg` && l.href.startsWith('blob:')), JSON.stringify(links));
    assert.ok(links.some((l) => l.name === `check-${summary.id}.json` && l.href.startsWith('blob:')), JSON.stringify(links));
  });
  const [download] = await Promise.all([page.waitForEvent('download'), page.click(`${card} a[download$=".json"]`)]);
  const downloaded = JSON.parse(readFileSync(await download.path(), 'utf8'));
  check('the report download is the check\'s report', () => assert.deepEqual(downloaded.pairs, report.pairs));
  const titleText = await page.textContent(`${card} h4`);
  check('the check names its segments and its kind', () => {
    assert.ok(titleText.includes(UPPER_SEGMENT) && titleText.includes(LOWER_SEGMENT), titleText);
    assert.match(titleText, /automatic/);
  });
  const joint = await page.$$eval('#joints tbody tr', (trs) => trs.map((tr) => [...tr.cells].map((td) => td.textContent)));
  check('the tower overview has one joint with the check\'s verdict', () => {
    assert.equal(joint.length, 1, JSON.stringify(joint));
    assert.equal(joint[0][0], `${UPPER_SEGMENT} / ${LOWER_SEGMENT}`);
    assert.equal(joint[0][1], report.within_tolerance ? 'PASS' : 'FAIL');
    assert.equal(joint[0][2], `${report.max_error_mm.toFixed(2)} mm`);
  });

  // The tower's erection: the chain joint by joint and its verdict, as GET …/erection gives it.
  const erection = await (await api(`/api/v1/towers/${TOWER}/erection`)).json();
  await page.waitForFunction(
    (n) => document.querySelectorAll('#erection tbody tr').length === n,
    erection.joints.length,
    { timeout: 30000 },
  );
  const chain = await page.$$eval('#erection tbody tr', (trs) => trs.map((tr) => [...tr.cells].map((td) => td.textContent)));
  check('the erection table lists the chain\'s joints with their figures and verdicts', () => {
    assert.equal(chain.length, erection.joints.length);
    for (const [i, j] of erection.joints.entries()) {
      assert.equal(chain[i][0], `${j.lower_segment} / ${j.upper_segment}`);
      assert.equal(chain[i][5], typeof j.joint_lean_mrad === 'number' ? `${j.joint_lean_mrad.toFixed(3)} mrad` : '–');
      assert.equal(chain[i][4], typeof j.lean_mrad === 'number' ? `${j.lean_mrad.toFixed(3)} mrad` : '–');
      const want = !j.seated ? /^chain broken/ : j.pass === null ? /^unknown$/ : j.pass ? /^PASS$/ : /^FAIL$/;
      assert.match(chain[i][8], want);
    }
  });
  const towerVerdict = await page.textContent('#erection-verdict .verdict');
  const shownWarnings = await page.$$eval('#erection-warnings li', (lis) => lis.map((li) => li.textContent));
  check('the tower\'s erection verdict and warnings as in the document', () => {
    assert.equal(towerVerdict, erection.pass ? 'PASS' : 'FAIL');
    assert.deepEqual(shownWarnings, erection.warnings);
  });
  const elevation = await shownPicture(page, '#erection-picture img');
  check('the erection elevation is shown from a blob: URL', () => assert.match(elevation, /^blob:/));
  // The step along the face's sides is the same length as dx, dy, dz.
  const sides = await page.$$eval(`${card} table.corners tbody tr`, (trs) =>
    trs.map((tr) => [6, 7, 8].map((i) => Number(tr.cells[i].textContent))),
  );
  check('the corner table gives the step along the section\'s sides too, and states its frames', () => {
    for (const [i, pair] of report.pairs.entries()) {
      const length = Math.hypot(...sides[i]);
      const full = Math.hypot(pair.dx_mm, pair.dy_mm, pair.dz_mm);
      assert.ok(Math.abs(length - full) < 0.02, `${length} vs ${full}`);
    }
  });
  const caption = await page.textContent(`${card} table.corners caption`);
  const figcaption = await page.textContent(`${card} figcaption`);
  check('the table and the picture name their frames', () => {
    assert.match(caption, /axes of segment N's scan file/);
    assert.match(figcaption, /frame of segment N's upper face/);
  });
  const when = await page.textContent(`${card} time`);
  const status = await page.textContent('#status');
  check('times are local, in one format', () => {
    assert.match(when, /^\d{4}-\d\d-\d\d \d\d:\d\d:\d\d$/);
    assert.match(status, /Updated \d{4}-\d\d-\d\d \d\d:\d\d:\d\d/);
  });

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
      await page.waitForSelector(`${figure} .face-missing`, { timeout: 15000 });
      const note = await page.textContent(`${figure} .face-missing`);
      check(`scan 1's ${face} face: a notice that it has none, not an error (HTTP ${status})`, () => {
        assert.equal(status, 404);
        assert.match(note, new RegExp(`no ${face} end face`));
        assert.doesNotMatch(note, /HTTP/);
      });
    }
  }

  // Another tolerance: a new manual check of the same scans.
  await page.fill(`${card} .tolerance-form input`, '100');
  await page.click(`${card} .tolerance-form button`);
  const manual = await waitFor(
    'the manual check',
    async () => {
      const doc = await (await api(`/api/v1/towers/${TOWER}/assembly-checks`)).json();
      return doc.assembly_checks.find((c) => c.kind === 'manual' && c.state === 'succeeded');
    },
    30000,
  );
  check('the tolerance entered makes a manual check at that tolerance', () => {
    assert.equal(manual.tolerance_mm, 100);
    assert.equal(manual.within_tolerance, true);
  });
  await page.waitForSelector(`article.check[data-check="${manual.id}"] .verdict.pass`, { timeout: 15000 });

  // A re-scan of N+1 supersedes both checks: only the new one is shown until asked.
  const rescan = await api(`/api/v1/scans?${query(LOWER_SEGMENT, 14)}`, {
    method: 'PUT',
    body: readFileSync(join(work, 'pair', 'lower.ply')),
  });
  const rescanned = await rescan.json();
  const fresh = await waitFor(
    'the re-scan\'s check',
    async () => {
      const doc = await (await api(`/api/v1/towers/${TOWER}/assembly-checks`)).json();
      return doc.assembly_checks.find((c) => c.lower_scan === rescanned.scan_id && c.state === 'succeeded');
    },
    60000,
  );
  await page.waitForSelector(`article.check[data-check="${fresh.id}"] .verdict`, { timeout: 15000 });
  const shownByDefault = await page.$$eval('article.check', (cards) => cards.map((c) => Number(c.dataset.check)));
  const joints = await page.$$eval('#joints tbody tr', (trs) => trs.map((tr) => Number(tr.dataset.check)));
  check('only current checks by default; the joint shows the re-scan\'s check', () => {
    assert.deepEqual(shownByDefault, [fresh.id]);
    assert.deepEqual(joints, [fresh.id]);
  });
  await page.check('#show-superseded');
  await page.waitForSelector(`article.check[data-check="${summary.id}"] .superseded`, { timeout: 15000 });
  const all = await page.$$eval('article.check', (cards) => cards.length);
  check('superseded checks on request, marked so', () => assert.equal(all, 3));
  await page.uncheck('#show-superseded');

  // A failed scan (metres uploaded as mm) gets Retry and Delete.
  let ply = 'ply\nformat ascii 1.0\nelement vertex 400\nproperty float x\nproperty float y\nproperty float z\nend_header\n';
  for (let i = 0; i < 400; i += 1) ply += `${(12.6 * (i % 20)) / 19} ${(8.4 * Math.floor(i / 20)) / 19} 6\n`;
  const bad = await (await api(`/api/v1/scans?${query('S15', 15)}`, { method: 'PUT', body: ply })).json();
  await waitFor('the failed job', async () => (await (await api(`/api/v1/jobs/${bad.job_id}`)).json()).state === 'failed', 30000);
  const badRow = `#segments tbody tr[data-scan="${bad.scan_id}"]`;
  await page.waitForSelector(`${badRow} button.delete`, { timeout: 15000 });
  const badText = await page.textContent(badRow);
  check('a failed scan shows its reason and Retry and Delete buttons', () => {
    assert.match(badText, /units=m/);
    assert.match(badText, /Retry/);
  });
  page.once('dialog', (dialog) => dialog.accept());
  await page.click(`${badRow} button.delete`);
  await page.waitForSelector(badRow, { state: 'detached', timeout: 15000 });
  const gone = await api(`/api/v1/scans/${bad.scan_id}`);
  check('Delete removes the failed scan', () => assert.equal(gone.status, 404));

  // Wide and narrow windows: nothing pushes the page sideways.
  const shots = process.env.DASHBOARD_SCREENSHOT_DIR || work;
  for (const width of [1400, 800, 768]) {
    await page.setViewportSize({ width, height: 1000 });
    await page.waitForTimeout(200);
    const overflow = await page.evaluate(() => document.documentElement.scrollWidth - window.innerWidth);
    await page.screenshot({ path: join(shots, `dashboard-${width}.png`), fullPage: true });
    check(`no horizontal overflow at ${width} px`, () => assert.ok(overflow <= 0, `${overflow} px too wide`));
  }
  await page.setViewportSize({ width: 1400, height: 1000 });

  // A reload keeps the token (sessionStorage) and shows the current check's table again.
  await page.reload();
  const freshRows = `article.check[data-check="${fresh.id}"] table.corners tbody tr`;
  await page.waitForFunction((sel) => document.querySelectorAll(sel).length === 4, freshRows, {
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
  const openServer = await startServer(binary, join(work, 'open-var'));
  await page.goto(`${openServer.base}/`);
  await page.fill('#upload input[name=tower]', 'T2');
  await page.fill('#upload input[name=segment]', 'S1');
  await page.setInputFiles('#upload input[name=file]', join(work, 'pair', 'lower.ply'));
  await page.selectOption('#upload select[name=units]', 'mm'); // a PLY has no unit of its own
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

await run('dashboard', work, main, async () => {
  if (context) await context.close();
});
