// The frame the node tests share (tests/tus, tests/dashboard): their arguments, named checks,
// `towerscan serve` on a data folder of theirs, and the run that reports and exits. Node's own
// modules only, so each test's package and lock stay its own.
import { spawn } from 'node:child_process';
import { mkdtempSync, rmSync } from 'node:fs';
import { createRequire } from 'node:module';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';

const failures = [];
const servers = new Set();

// `node NAME.test.mjs TOWERSCAN_BINARY NODE_MODULES_DIR` (run.sh installs the packages there
// from the lock): the binary, `pkg` loaded from that folder, and a new temporary folder.
export function testSetup(name, pkg) {
  const [binary, nodeModules] = process.argv.slice(2);
  if (!binary || !nodeModules) {
    console.error(`usage: node ${name}.test.mjs TOWERSCAN_BINARY NODE_MODULES_DIR`);
    process.exit(2);
  }
  const lib = createRequire(join(resolve(nodeModules), 'x.js'))(pkg);
  return { binary, lib, work: mkdtempSync(join(tmpdir(), `towerscan-${name}-`)) };
}

// One named check: a failed assertion is reported and counted, and the test goes on.
export function check(name, fn) {
  try {
    fn();
    console.log(`ok: ${name}`);
  } catch (e) {
    failures.push(name);
    console.log(`FAIL: ${name}\n  ${e.message.split('\n').join('\n  ')}`);
  }
}

// `towerscan serve` on a free port, with `token` or (none given) without one; resolves once it
// listens, with its port, base URL and stderr so far.
export function startServer(binary, dataDir, token) {
  return new Promise((resolvePromise, reject) => {
    const args = ['serve', '--port', '0', '--data-dir', dataDir];
    if (token) args.push('--token', token);
    const child = spawn(binary, args, { stdio: ['ignore', 'pipe', 'pipe'] });
    let out = '';
    let err = '';
    const timer = setTimeout(() => reject(new Error(`no "listening on" line in 20 s: ${err}`)), 20000);
    child.stdout.on('data', (d) => {
      out += d;
      const m = /listening on (http:\/\/[^\s/]+:(\d+))/.exec(out);
      if (m) {
        clearTimeout(timer);
        const server = { child, port: Number(m[2]), base: m[1], log: () => err };
        servers.add(server);
        resolvePromise(server);
      }
    });
    child.stderr.on('data', (d) => {
      err += d;
    });
    child.on('exit', (code) => reject(new Error(`towerscan serve exited with ${code}: ${err}`)));
  });
}

// SIGTERM; resolves with the exit code.
export function stopServer(server) {
  servers.delete(server);
  const { child } = server;
  if (child.exitCode !== null || child.signalCode !== null) return Promise.resolve(child.exitCode);
  return new Promise((resolvePromise) => {
    child.removeAllListeners('exit');
    child.on('exit', (code) => resolvePromise(code));
    child.kill('SIGTERM');
  });
}

// fetch with the server's bearer token.
export function fetchWithToken(url, token, init = {}) {
  return fetch(url, { ...init, headers: { Authorization: `Bearer ${token}`, ...(init.headers || {}) } });
}

// Runs `main`; an exception fails the run and prints each running server's log. Then `cleanup`,
// every server still running is stopped and `work` removed; exits 1 when a check failed.
export async function run(name, work, main, cleanup = async () => {}) {
  try {
    await main();
  } catch (e) {
    failures.push(e.message);
    console.log(`FAIL: ${e.stack}`);
    for (const server of servers) console.log(`server log:\n${server.log()}`);
  } finally {
    await cleanup();
    for (const server of [...servers]) await stopServer(server);
    rmSync(work, { recursive: true, force: true });
  }
  console.log(failures.length ? `${failures.length} check(s) failed` : `${name}: all checks passed`);
  process.exit(failures.length ? 1 : 0);
}
