// tus-js-client (from npm, pinned by package-lock.json) against the real `towerscan serve`:
//   node tus.test.mjs TOWERSCAN_BINARY NODE_MODULES_DIR
// (run by run.sh, ctest tus_client). The client talks through a TCP proxy in this script,
// which can cut the connection after N bytes and slow it down; the upload URL (the proxy's)
// stays the same across a server restart.
// 1. An upload is cut mid-body; a new client resumes from the stored URL and sends only the
//    rest; the stored file's SHA-256 is the scan's, and there is one scan and one job.
// 2. The server is stopped (SIGTERM) mid-body and started again on the same data folder; a
//    new client resumes; the second scan's SHA-256 is checked likewise.
import { execFileSync } from 'node:child_process';
import { createHash } from 'node:crypto';
import { readFileSync } from 'node:fs';
import net from 'node:net';
import { join } from 'node:path';
import assert from 'node:assert/strict';
import { check, fetchWithToken, run, startServer, stopServer, testSetup } from '../support/harness.mjs';

const { binary, lib: tus, work } = testSetup('tus', 'tus-js-client');
const TOKEN = 'tus-client-test-token';
const dataDir = join(work, 'var');

// Forwards to the server's current port. `cutAfter` bytes from the client end the connection
// (once); `bytesPerSecond` slows the client's bytes down; `clientBytes` counts them.
const proxy = { upstream: 0, cutAfter: Infinity, bytesPerSecond: Infinity, clientBytes: 0 };
const proxyServer = net.createServer((client) => {
  const upstream = net.connect(proxy.upstream, '127.0.0.1');
  let forwarded = 0;
  let cut = false;
  const end = () => {
    client.destroy();
    upstream.destroy();
  };
  client.on('data', (chunk) => {
    if (cut) return;
    if (forwarded + chunk.length > proxy.cutAfter) {
      // The bytes up to the cut reach the server; then both sides see the connection end.
      cut = true;
      proxy.clientBytes += proxy.cutAfter - forwarded;
      upstream.end(chunk.subarray(0, proxy.cutAfter - forwarded));
      client.destroy();
      proxy.cutAfter = Infinity;
      return;
    }
    forwarded += chunk.length;
    proxy.clientBytes += chunk.length;
    upstream.write(chunk);
    if (proxy.bytesPerSecond !== Infinity) {
      client.pause();
      setTimeout(() => client.resume(), (1000 * chunk.length) / proxy.bytesPerSecond);
    }
  });
  upstream.on('data', (chunk) => client.write(chunk));
  // The server's last answer reaches the client before its side closes.
  upstream.on('end', () => {
    client.end();
    setTimeout(() => client.destroy(), 200);
  });
  client.on('end', () => upstream.end());
  client.on('error', end);
  upstream.on('error', end);
});
await new Promise((r) => proxyServer.listen(0, '127.0.0.1', r));
const base = `http://127.0.0.1:${proxyServer.address().port}`;

const api = (path, init = {}) =>
  fetchWithToken(`http://127.0.0.1:${proxy.upstream}${path}`, TOKEN, {
    ...init,
    headers: { 'Tus-Resumable': '1.0.0', ...(init.headers || {}) },
  });

// One tus-js-client upload: `done` resolves with { ok, url, lastResponse } or { ok: false, url }.
function startUpload(bytes, options) {
  let upload;
  const done = new Promise((resolvePromise) => {
    upload = new tus.Upload(bytes, {
      endpoint: `${base}/api/v1/uploads`,
      headers: { Authorization: `Bearer ${TOKEN}` },
      retryDelays: null,
      storeFingerprintForResuming: false,
      onSuccess: ({ lastResponse }) => resolvePromise({ ok: true, url: upload.url, lastResponse }),
      onError: (error) => resolvePromise({ ok: false, url: upload.url, error }),
      ...options,
    });
    upload.start();
  });
  return { upload, done };
}

const runUpload = (bytes, options) => startUpload(bytes, options).done;

const sha256 = (bytes) => createHash('sha256').update(bytes).digest('hex');

// Checks the scan a finished upload's last answer links to: its SHA-256 as the server
// reports it and as the stored file has it.
async function checkStoredScan(name, result, bytes) {
  const link = result.lastResponse.getHeader('Link') || '';
  const m = /<\/api\/v1\/scans\/(\d+)>; rel="scan"/.exec(link);
  check(`${name}: the last answer links the scan`, () => assert.ok(m, `Link: ${link}`));
  if (!m) return;
  const scan = await (await api(`/api/v1/scans/${m[1]}`)).json();
  const stored = readFileSync(join(dataDir, 'scans', `${m[1]}.ply`));
  check(`${name}: the scan's SHA-256 is the file's`, () => assert.equal(scan.sha256, sha256(bytes)));
  check(`${name}: the stored file's SHA-256 is the file's`, () => assert.equal(sha256(stored), sha256(bytes)));
}

async function counts() {
  const scans = (await (await api('/api/v1/scans')).json()).scans.length;
  const jobs = (await (await api('/api/v1/jobs')).json()).jobs.length;
  return { scans, jobs };
}

async function offsetOf(url) {
  const res = await api(new URL(url).pathname, { method: 'HEAD' });
  return Number(res.headers.get('upload-offset'));
}

async function main() {
  execFileSync(binary, ['synth', '--points', '200000', '--seed', '7', join(work, 'synth')], { stdio: 'ignore' });
  const upper = readFileSync(join(work, 'synth', 'upper.ply'));
  const lower = readFileSync(join(work, 'synth', 'lower.ply'));
  let server = await startServer(binary, dataDir, TOKEN);
  proxy.upstream = server.port;

  // 1. Cut mid-body, resumed by a new client from the stored URL.
  const metadata = { tower: 'TUS1', segment: 'S1', units: 'mm', order: '1', filename: 'upper.ply' };
  proxy.cutAfter = Math.floor(upper.length / 2);
  const cut = await runUpload(upper, { metadata });
  check('the cut upload fails and has a URL', () => {
    assert.equal(cut.ok, false);
    assert.match(cut.url || '', /\/api\/v1\/uploads\/[0-9a-f]{32}$/);
  });
  const kept = await offsetOf(cut.url);
  check('bytes received before the cut are kept', () => assert.ok(kept > upper.length / 4, `offset ${kept}`));
  proxy.clientBytes = 0;
  const resumed = await runUpload(upper, { uploadUrl: cut.url, metadata });
  check('a new client resumes and finishes', () => assert.equal(resumed.ok, true, String(resumed.error)));
  check('the resume sends only the rest', () =>
    assert.ok(proxy.clientBytes < upper.length - kept + 16384, `${proxy.clientBytes} bytes sent`));
  if (resumed.ok) await checkStoredScan('cut', resumed, upper);
  let n = await counts();
  check('one scan and one job', () => assert.deepEqual(n, { scans: 1, jobs: 1 }));

  // 2. The server stops mid-body and starts again; the proxy's URL stays.
  proxy.bytesPerSecond = 200 * 1024;
  proxy.clientBytes = 0;
  const slow = startUpload(lower, { metadata: { ...metadata, segment: 'S2', order: '2', filename: 'lower.ply' } });
  const deadline = Date.now() + 30000;
  while (Date.now() < deadline && proxy.clientBytes < lower.length / 4) {
    await new Promise((r) => setTimeout(r, 100));
  }
  const stopStarted = Date.now();
  const stoppedWith = await stopServer(server);
  check('the server stops promptly mid-upload', () => {
    assert.equal(stoppedWith, 0);
    assert.ok(Date.now() - stopStarted < 5000, `${Date.now() - stopStarted} ms`);
  });
  // The server answered 503 mid-body and closed; tus-js-client 4.3.1 does not report an answer
  // that arrives before its body is sent, so the test ends that client itself.
  await slow.upload.abort();
  const url = slow.upload.url;
  proxy.bytesPerSecond = Infinity;
  server = await startServer(binary, dataDir, TOKEN);
  proxy.upstream = server.port;
  const before = await offsetOf(url);
  check('the restarted server keeps the bytes', () =>
    assert.ok(before > 0 && before < lower.length, `offset ${before} of ${lower.length}`));
  const after = await runUpload(lower, { uploadUrl: url });
  check('a new client resumes after the restart', () => assert.equal(after.ok, true, String(after.error)));
  if (after.ok) await checkStoredScan('restart', after, lower);
  n = await counts();
  check('two scans and two jobs', () => assert.deepEqual(n, { scans: 2, jobs: 2 }));
}

await run('tus', work, main, () => proxyServer.close());
