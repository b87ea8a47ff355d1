// towerscan dashboard: towers -> segments -> scans, and each tower's assembly checks.
// Plain DOM, no framework. Server text is only ever set through textContent (el()).
'use strict';

const TOKEN_KEY = 'towerscan.token';
const FAST_POLL_MS = 1500; // while a job or check is queued or running
const SLOW_POLL_MS = 10000;
const ACTIVE = new Set(['queued', 'running', 'pending']);

const view = {
  tower: null, // the tower shown, from location.hash
  scan: null, // the scan whose details are shown
  timer: 0,
  generation: 0, // bumps on token change and navigation: stale answers are dropped
  reports: new Map(), // check id -> finished report (a succeeded check does not change)
  pictures: new Map(), // check id, or "scan/face", -> {url} or {error}
};

class HttpError extends Error {
  constructor(status, detail) {
    super(`HTTP ${status}: ${detail}`);
    this.status = status;
  }
}

function token() {
  return sessionStorage.getItem(TOKEN_KEY) || '';
}

function authHeaders() {
  const t = token();
  return t ? { Authorization: `Bearer ${t}` } : {};
}

async function httpError(res) {
  let detail = res.statusText;
  try {
    const problem = await res.json();
    detail = problem.detail || problem.title || detail;
  } catch {
    // not a problem document: keep the status text
  }
  return new HttpError(res.status, detail);
}

async function fetchOk(path) {
  const res = await fetch(path, { headers: authHeaders(), cache: 'no-store' });
  if (!res.ok) throw await httpError(res);
  return res;
}

async function getJson(path) {
  return (await fetchOk(path)).json();
}

// el('td', {class: 'num'}, 'text', childNode, …): strings become text nodes.
function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attrs)) {
    if (value === undefined || value === null || value === false) continue;
    if (key === 'class') node.className = value;
    else if (key === 'dataset') Object.assign(node.dataset, value);
    else if (key.startsWith('on')) node.addEventListener(key.slice(2), value);
    else node.setAttribute(key, value === true ? '' : String(value));
  }
  for (const child of children) {
    if (child === undefined || child === null) continue;
    node.append(child instanceof Node ? child : document.createTextNode(String(child)));
  }
  return node;
}

function mm(value) {
  return typeof value === 'number' ? value.toFixed(2) : '–';
}

function stateBadge(state) {
  return el('span', { class: `state ${state}` }, state);
}

function setStatus(text, isError = false) {
  const status = document.getElementById('status');
  status.textContent = text;
  status.classList.toggle('error', isError);
}

function towerHash(name) {
  return `#tower=${encodeURIComponent(name)}`;
}

function towerFromHash() {
  const match = /^#tower=(.*)$/.exec(location.hash);
  if (!match) return null;
  try {
    return decodeURIComponent(match[1]);
  } catch {
    return null;
  }
}

// --- Towers --------------------------------------------------------------------------

function renderTowers(towers) {
  const list = document.getElementById('towers');
  list.replaceChildren(
    ...towers.map((t) =>
      el(
        'li',
        {},
        el(
          'a',
          { href: towerHash(t.name), 'aria-current': t.name === view.tower ? 'page' : null },
          t.name,
          ` (${t.segments})`,
        ),
      ),
    ),
  );
  document.getElementById('no-towers').hidden = towers.length > 0;
}

// --- Segments and scans -----------------------------------------------------------------

function renderSegments(segments) {
  const rows = [];
  for (const segment of segments) {
    const scans = segment.scans.length ? segment.scans : [null];
    for (const scan of scans) {
      const job = scan && scan.job;
      rows.push(
        el(
          'tr',
          { dataset: scan ? { scan: scan.id } : {} },
          el('td', {}, segment.name),
          el('td', { class: 'num' }, segment.order ?? '–'),
          el(
            'td',
            { class: 'num' },
            scan
              ? el('button', { class: 'link', type: 'button', onclick: () => showScan(scan.id) }, scan.id)
              : '–',
          ),
          el('td', {}, scan ? scan.original_name || scan.format : ''),
          el('td', {}, scan ? stateBadge(scan.state) : ''),
          el('td', {}, job ? job.stage : ''),
          el(
            'td',
            {},
            job
              ? el('progress', { max: 1, value: job.progress, title: `${Math.round(job.progress * 100)} %` })
              : '',
            job && job.error ? el('span', { class: 'error-text' }, ` ${job.error}`) : null,
          ),
        ),
      );
    }
  }
  document.querySelector('#segments tbody').replaceChildren(...rows);
}

function renderScan(scan) {
  const section = document.getElementById('scan');
  section.hidden = false;
  document.getElementById('scan-title').textContent = `Scan ${scan.id}: ${scan.tower} / ${scan.segment}`;
  const job = scan.job;
  const fields = [
    ['state', stateBadge(scan.state)],
    ['job', job ? `${job.id}: ${job.state}, stage ${job.stage}, ${Math.round(job.progress * 100)} %` : '–'],
    ['job error', job && job.error ? job.error : null],
    ['analysed', scan.analysed ? 'yes' : 'no'],
    ['file', scan.original_name || '–'],
    ['format', scan.format],
    ['units', scan.units],
    ['size', `${scan.size_bytes.toLocaleString('en')} bytes`],
    ['sha256', scan.sha256],
    ['uploaded', scan.created_at],
  ];
  document
    .getElementById('scan-fields')
    .replaceChildren(
      ...fields.filter(([, v]) => v !== null).flatMap(([k, v]) => [el('dt', {}, k), el('dd', {}, v)]),
    );
  document.getElementById('scan-faces').replaceChildren(
    ...(scan.analysed ? FACES : []).map((face) =>
      el(
        'figure',
        { dataset: { face } },
        pictureOf(`${scan.id}/${face}`, `${face} end face of scan ${scan.id}: points, contours, corners`),
        el('figcaption', {}, `${face} end face`),
      ),
    ),
  );
}

const FACES = ['upper', 'lower'];

async function refreshScan(id, generation) {
  const scan = await getJson(`/api/v1/scans/${id}`);
  if (scan.analysed) {
    await Promise.all(
      FACES.filter((face) => !view.pictures.has(`${id}/${face}`)).map((face) =>
        loadPicture(`${id}/${face}`, `/api/v1/scans/${id}/faces/${face}/plot.svg`, generation),
      ),
    );
  }
  if (generation === view.generation && view.scan === id) renderScan(scan);
}

async function showScan(id) {
  view.scan = id;
  try {
    await refreshScan(id, view.generation);
  } catch (e) {
    setStatus(e.message, true);
  }
}

// --- Assembly checks ------------------------------------------------------------------------

// An <img src> cannot send the token: fetch the SVG and show it from a blob: URL.
async function loadPicture(key, path, generation) {
  try {
    const blob = await (await fetchOk(path)).blob();
    if (generation !== view.generation) return;
    view.pictures.set(key, { url: URL.createObjectURL(blob) });
  } catch (e) {
    if (generation !== view.generation) return;
    view.pictures.set(key, { error: e.message });
  }
}

function pictureOf(key, alt) {
  const picture = view.pictures.get(key);
  if (!picture) return el('p', { class: 'note' }, 'Loading the picture…');
  if (picture.url) return el('img', { src: picture.url, alt });
  return el('p', { class: 'note picture-unavailable' }, `Picture unavailable (${picture.error}).`);
}

function segmentLabel(ref, scanId) {
  return ref ? `${ref.segment} (scan ${scanId})` : `scan ${scanId}`;
}

function renderCheck(summary) {
  const report = view.reports.get(summary.id);
  const segments = (report && report.segments) || {};
  const title = el(
    'h4',
    {},
    `Check ${summary.id}: ${segmentLabel(segments.upper, summary.upper_scan)} ↔ ${segmentLabel(
      segments.lower,
      summary.lower_scan,
    )} `,
    stateBadge(summary.state),
  );
  const card = el('article', { class: 'check', dataset: { check: summary.id } }, title);
  if (summary.state !== 'succeeded' || !report) {
    card.append(
      el(
        'p',
        { class: summary.error ? 'error-text' : 'note' },
        summary.error || 'Waiting for both scans to be analysed.',
      ),
    );
    return card;
  }
  const pass = report.within_tolerance;
  card.append(
    el(
      'p',
      {},
      el('span', { class: `verdict ${pass ? 'pass' : 'fail'}` }, pass ? 'PASS' : 'FAIL'),
      ' max error ',
      el('strong', { class: 'max-error' }, `${mm(report.max_error_mm)} mm`),
      ', tolerance ',
      el('span', { class: 'tolerance' }, `${mm(report.tolerance_mm)} mm`),
      `, ${report.created_at || ''}`,
    ),
  );
  const rows = report.pairs.map((p) => {
    const beyond = p.error_mm > report.tolerance_mm;
    return el(
      'tr',
      { class: beyond ? 'beyond' : null, dataset: { corner: p.corner } },
      el('td', {}, p.corner),
      el('td', { class: 'num error' }, mm(p.error_mm)),
      el('td', { class: 'num' }, mm(p.dx_mm)),
      el('td', { class: 'num' }, mm(p.dy_mm)),
      el('td', { class: 'num' }, mm(p.dz_mm)),
      el('td', {}, beyond ? 'beyond tolerance' : 'ok'),
    );
  });
  const table = el(
    'table',
    { class: 'corners' },
    el(
      'thead',
      {},
      el(
        'tr',
        {},
        ...['corner', 'error_mm', 'dx_mm', 'dy_mm', 'dz_mm', ''].map((h) => el('th', {}, h)),
      ),
    ),
    el('tbody', {}, ...rows),
  );
  const figure = pictureOf(summary.id, `Plan of check ${summary.id}: outlines, corners and error vectors`);
  card.append(el('div', { class: 'check-body' }, table, figure));
  if (report.warnings && report.warnings.length) {
    card.append(
      el('details', {}, el('summary', {}, `${report.warnings.length} warnings`), el('ul', {}, ...report.warnings.map((w) => el('li', {}, w)))),
    );
  }
  return card;
}

async function loadChecks(checks, generation) {
  const pending = [];
  for (const c of checks) {
    if (c.state === 'succeeded' && !view.reports.has(c.id)) {
      pending.push(
        getJson(`/api/v1/assembly-checks/${c.id}`).then((report) => {
          if (generation === view.generation) view.reports.set(c.id, report);
        }),
      );
    }
    if (c.state === 'succeeded' && !view.pictures.has(c.id)) {
      pending.push(loadPicture(c.id, `/api/v1/assembly-checks/${c.id}/plot.svg`, generation));
    }
  }
  await Promise.all(pending);
}

// --- Polling -------------------------------------------------------------------------------

async function refreshTower(name, generation) {
  const path = `/api/v1/towers/${encodeURIComponent(name)}`;
  const [segments, checks] = await Promise.all([
    getJson(`${path}/segments`),
    getJson(`${path}/assembly-checks`),
  ]);
  await loadChecks(checks.assembly_checks, generation);
  if (generation !== view.generation) return false;
  document.getElementById('tower').hidden = false;
  document.getElementById('tower-title').textContent = `Tower ${segments.tower}`;
  renderSegments(segments.segments);
  document.getElementById('no-checks').hidden = checks.assembly_checks.length > 0;
  document.getElementById('checks').replaceChildren(...checks.assembly_checks.map(renderCheck));
  const busyScan = segments.segments.some((s) => s.scans.some((scan) => ACTIVE.has(scan.state)));
  const busyCheck = checks.assembly_checks.some((c) => ACTIVE.has(c.state));
  return busyScan || busyCheck;
}

async function refresh() {
  clearTimeout(view.timer);
  const generation = view.generation;
  let busy = false;
  try {
    const { towers } = await getJson('/api/v1/towers');
    if (generation !== view.generation) return;
    view.tower = towerFromHash();
    if (view.tower === null && towers.length === 1) view.tower = towers[0].name;
    renderTowers(towers);
    document.getElementById('tower').hidden = view.tower === null;
    if (view.tower !== null) busy = await refreshTower(view.tower, generation);
    if (view.scan !== null) await refreshScan(view.scan, generation);
    if (generation !== view.generation) return;
    setStatus(`Updated ${new Date().toLocaleTimeString()}${busy ? ' (jobs running)' : ''}`);
  } catch (e) {
    if (generation !== view.generation) return;
    setStatus(e.status === 401 ? `${e.message}. Enter the token above.` : e.message, true);
  }
  // Refreshes can overlap (navigation, upload, tab shown): keep one timer only.
  clearTimeout(view.timer);
  view.timer = setTimeout(refresh, busy && !document.hidden ? FAST_POLL_MS : SLOW_POLL_MS);
}

function restart() {
  view.generation += 1;
  for (const picture of view.pictures.values()) if (picture.url) URL.revokeObjectURL(picture.url);
  view.pictures.clear();
  view.reports.clear();
  refresh();
}

// --- Upload ---------------------------------------------------------------------------------

function upload(event) {
  event.preventDefault();
  const form = event.target;
  const data = new FormData(form);
  const query = new URLSearchParams({ tower: data.get('tower'), segment: data.get('segment'), units: data.get('units') });
  if (data.get('order') !== '') query.set('order', data.get('order'));
  const body = new FormData();
  body.append('file', data.get('file'));
  const progress = document.getElementById('upload-progress');
  const result = document.getElementById('upload-result');
  // XMLHttpRequest rather than fetch: it reports upload progress for large scans.
  const xhr = new XMLHttpRequest();
  xhr.open('POST', `/api/v1/scans?${query}`);
  for (const [k, v] of Object.entries(authHeaders())) xhr.setRequestHeader(k, v);
  xhr.upload.onprogress = (e) => {
    if (e.lengthComputable) progress.value = e.loaded / e.total;
  };
  xhr.onloadend = () => {
    progress.hidden = true;
    form.querySelector('button').disabled = false;
    let doc = {};
    try {
      doc = JSON.parse(xhr.responseText);
    } catch {
      // no JSON body (connection lost)
    }
    if (xhr.status === 202) {
      result.textContent = `Scan ${doc.scan_id} stored; job ${doc.job_id} queued.`;
      result.className = '';
      location.hash = towerHash(data.get('tower'));
      refresh();
    } else {
      result.textContent = `Upload failed: HTTP ${xhr.status || 'error'}: ${doc.detail || xhr.statusText || 'no answer'}`;
      result.className = 'error-text';
    }
  };
  progress.value = 0;
  progress.hidden = false;
  form.querySelector('button').disabled = true;
  result.textContent = 'Uploading…';
  xhr.send(body);
}

// --- Start -----------------------------------------------------------------------------------

function start() {
  const input = document.getElementById('token');
  input.value = token();
  document.getElementById('token-form').addEventListener('submit', (e) => {
    e.preventDefault();
    sessionStorage.setItem(TOKEN_KEY, input.value.trim());
    restart();
  });
  document.getElementById('token-forget').addEventListener('click', () => {
    sessionStorage.removeItem(TOKEN_KEY);
    input.value = '';
    restart();
  });
  document.getElementById('upload').addEventListener('submit', upload);
  document.getElementById('scan-close').addEventListener('click', () => {
    view.scan = null;
    document.getElementById('scan').hidden = true;
  });
  window.addEventListener('hashchange', () => {
    view.scan = null;
    document.getElementById('scan').hidden = true;
    view.generation += 1;
    refresh();
  });
  document.addEventListener('visibilitychange', () => {
    if (!document.hidden) refresh();
  });
  refresh();
}

start();
