// towerscan dashboard: towers -> segments -> scans, each tower's assembly checks and erection.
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
  pictures: new Map(), // check id, or "scan/face", -> {url}, {missing: face} or {error}
  reportUrls: new Map(), // check id -> blob: URL of its report, for the download link
};

function reportUrl(id, report) {
  if (!view.reportUrls.has(id)) {
    const blob = new Blob([JSON.stringify(report, null, 2)], { type: 'application/json' });
    view.reportUrls.set(id, URL.createObjectURL(blob));
  }
  return view.reportUrls.get(id);
}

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

// A paged listing whole: the first page's document with every page's `key` rows, following
// links.next (docs/API.md, "Listings").
async function getAll(path, key) {
  const first = await getJson(`${path}?limit=500`);
  const rows = [...first[key]];
  for (let page = first; page.links.next !== null; ) {
    page = await getJson(page.links.next);
    rows.push(...page[key]);
  }
  return { ...first, [key]: rows };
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

// Every time the page shows, in the browser's time zone, one format: 2026-12-18 03:04:05.
function localTime(value) {
  const date = value instanceof Date ? value : new Date(value);
  if (Number.isNaN(date.getTime())) return value ? String(value) : '–';
  const two = (n) => String(n).padStart(2, '0');
  return (
    `${date.getFullYear()}-${two(date.getMonth() + 1)}-${two(date.getDate())} ` +
    `${two(date.getHours())}:${two(date.getMinutes())}:${two(date.getSeconds())}`
  );
}

async function send(method, path, body) {
  const headers = { ...authHeaders() };
  if (body !== undefined) headers['Content-Type'] = 'application/json';
  const res = await fetch(path, {
    method,
    headers,
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  if (!res.ok) throw await httpError(res);
  return res.json();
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
          el('td', { class: 'actions' }, ...(scan ? scanActions(scan) : [])),
        ),
      );
    }
  }
  document.querySelector('#segments tbody').replaceChildren(...rows);
}

// A failed or cancelled scan can be analysed again, or deleted with its checks.
function scanActions(scan) {
  if (scan.state !== 'failed' && scan.state !== 'cancelled') return [];
  const act = (what, fn) => async () => {
    try {
      await fn();
      setStatus(`${what} scan ${scan.id}.`);
    } catch (e) {
      setStatus(e.message, true);
    }
    refresh();
  };
  return [
    scan.job
      ? el('button', { type: 'button', class: 'retry', onclick: act('Queued again', () => send('POST', `/api/v1/jobs/${scan.job.id}/retry`)) }, 'Retry')
      : null,
    el(
      'button',
      {
        type: 'button',
        class: 'delete',
        onclick: act('Deleted', async () => {
          if (!window.confirm(`Delete scan ${scan.id} (${scan.segment}) with its jobs, checks and file?`)) {
            throw new Error('Nothing deleted.');
          }
          if (view.scan === scan.id) view.scan = null;
          return send('DELETE', `/api/v1/scans/${scan.id}`);
        }),
      },
      'Delete',
    ),
  ];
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
    ['uploaded', localTime(scan.created_at)],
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
        el('figcaption', {}, `${face} end face, plan view in the face's own frame (x along the longer side, y across), mm`),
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
    // A scan of one end of a segment has no face at the other: a fact, not a failure.
    const face = /^\d+\/(upper|lower)$/.exec(key);
    if (face && e.status === 404) view.pictures.set(key, { missing: face[1] });
    else view.pictures.set(key, { error: e.message });
  }
}

// Shown at its own size (1100 px wide) in a box that scrolls on a narrow screen.
function pictureOf(key, alt, name) {
  const picture = view.pictures.get(key);
  if (!picture) return el('p', { class: 'note' }, 'Loading the picture…');
  if (picture.missing) {
    return el(
      'p',
      { class: 'notice face-missing' },
      `This scan has no ${picture.missing} end face: expected when only the other end was scanned.`,
    );
  }
  if (picture.url) {
    return el(
      'div',
      { class: 'picture' },
      el('div', { class: 'scroll' }, el('img', { src: picture.url, alt })),
      el('a', { href: picture.url, download: `${name || key.replace('/', '-')}.svg`, class: 'svg-link' }, 'Download the SVG'),
    );
  }
  return el('p', { class: 'note picture-unavailable' }, `Picture unavailable (${picture.error}).`);
}

function segmentLabel(ref, scanId) {
  return ref ? `${ref.segment} (scan ${scanId})` : `scan ${scanId} (deleted)`;
}

function dot(a, b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

// How N+1 was set on N (report.placement) and the contact it makes (report.joint).
function placementOf(placement, joint) {
  const seated = placement.mode === 'seated';
  const o = placement.orientation || {};
  const field = (cls, text) => el('span', { class: cls }, text);
  const parts = [
    'Placement: ',
    field('mode', placement.mode),
    seated ? ', rule ' : '',
    seated ? field('rule', placement.rule) : '',
    ', lean ',
    field('lean', `${placement.lean_mrad.toFixed(3)} mrad`),
    ' (',
    field('lean-top', `${mm(placement.lean_mm_at_top)} mm`),
    ' at N+1\'s top), twist ',
    field('twist', `${placement.twist_deg.toFixed(4)}°`),
    ', N+1 turned ',
    field('orientation', `${Number(o.chosen_deg).toFixed(0)}°`),
    ' ',
    field(
      `ambiguous${o.ambiguous ? ' yes' : ''}`,
      o.ambiguous
        ? `ambiguous within the noise${o.hint_used ? ': the orientation hint chose' : ''}`
        : seated
          ? 'unambiguous'
          : 'as the files lie',
    ),
  ];
  if (joint) {
    const g = `${mm(joint.contact_gap_mm)} mm`;
    parts.push(
      '. Contact at gap ≤ ',
      g,
      ': ',
      field(
        'contact-ratio',
        joint.contact_ratio === null || joint.contact_ratio === undefined
          ? 'no cell has a verdict'
          : `${(100 * joint.contact_ratio).toFixed(1)} %`,
      ),
      ` of ${joint.cells_with_verdict} cells with a verdict (${joint.cells_without_verdict} without).`,
    );
  }
  return el('p', { class: 'placement' }, ...parts.filter((p) => p !== ''));
}

function renderCheck(summary) {
  const report = view.reports.get(summary.id);
  const segments = summary.segments || (report && report.segments) || {};
  const title = el(
    'h4',
    {},
    `Check ${summary.id}: ${segmentLabel(segments.upper, summary.upper_scan)} / ${segmentLabel(
      segments.lower,
      summary.lower_scan,
    )} `,
    stateBadge(summary.state),
    ' ',
    el('span', { class: 'kind' }, summary.kind || (summary.automatic ? 'automatic' : 'manual')),
    summary.current === false ? el('span', { class: 'superseded' }, ' superseded by a re-scan') : null,
  );
  const card = el(
    'article',
    { class: `check${summary.current === false ? ' old' : ''}`, id: `check-${summary.id}`, dataset: { check: summary.id } },
    title,
  );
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
      ', checked ',
      el('time', { datetime: report.finished_at || report.created_at || '' }, localTime(report.finished_at || report.created_at)),
    ),
  );
  const placement = report.placement;
  if (placement) card.append(placementOf(placement, report.joint));
  // The step along the sides of N's upper face, as the picture draws it; dx, dy, dz are the
  // same step along the axes of N's scan file.
  const frame = report.upper && report.upper.frame;
  const rows = report.pairs.map((p) => {
    const beyond = p.error_mm > report.tolerance_mm;
    const d = [p.dx_mm, p.dy_mm, p.dz_mm];
    const along = (axis) => (frame && frame[axis] ? mm(dot(d, frame[axis])) : '–');
    return el(
      'tr',
      { class: beyond ? 'beyond' : null, dataset: { corner: p.corner } },
      el('td', {}, p.corner),
      el('td', { class: 'num error' }, mm(p.error_mm)),
      el('td', { class: 'num' }, mm(p.dx_mm)),
      el('td', { class: 'num' }, mm(p.dy_mm)),
      el('td', { class: 'num' }, mm(p.dz_mm)),
      el('td', {}, beyond ? 'beyond tolerance' : 'ok'),
      el('td', { class: 'num section' }, along('x_axis')),
      el('td', { class: 'num section' }, along('y_axis')),
      el('td', { class: 'num section' }, along('z_axis')),
      el('td', { class: 'num in-plane' }, p.in_plane_mm === undefined ? '–' : mm(p.in_plane_mm)),
      el('td', { class: 'num gap' }, p.gap_mm === undefined ? '–' : mm(p.gap_mm)),
    );
  });
  const table = el(
    'table',
    { class: 'corners' },
    el(
      'caption',
      {},
      'Each corner of N+1 minus the same corner of N, mm. dx, dy, dz: along the x, y, z axes of segment N\'s scan file. ' +
        'Along x side, along y side, normal: the same step along the sides of N\'s upper face (x the longer side), as the picture draws it. ' +
        'In-plane: the step in N\'s face plane; gap: N+1\'s corner above N\'s along the face normal' +
        (placement && placement.mode === 'seated' ? ', after seating N+1 on N.' : ', as the two scans lie.'),
    ),
    el(
      'thead',
      {},
      el(
        'tr',
        {},
        ...['corner', 'error_mm', 'dx_mm', 'dy_mm', 'dz_mm', '', 'along x side', 'along y side', 'normal', 'in_plane_mm', 'gap_mm'].map((h) =>
          el('th', {}, h),
        ),
      ),
    ),
    el('tbody', {}, ...rows),
  );
  const figure = el(
    'figure',
    { class: 'check-picture' },
    pictureOf(summary.id, `Plan of check ${summary.id}: outlines, corners and error vectors`, `check-${summary.id}`),
    el('figcaption', {}, 'Plan view from above in the frame of segment N\'s upper face: x along its longer side, y across, mm.'),
  );
  const download = el(
    'a',
    {
      class: 'report-link',
      href: reportUrl(summary.id, report),
      download: `check-${summary.id}.json`,
    },
    'Download the report (JSON)',
  );
  card.append(el('div', { class: 'scroll' }, table), download, figure, toleranceForm(summary, report));
  if (report.warnings && report.warnings.length) {
    card.append(
      el('details', {}, el('summary', {}, `${report.warnings.length} warnings`), el('ul', {}, ...report.warnings.map((w) => el('li', {}, w)))),
    );
  }
  return card;
}

// The same two scans again at another tolerance: a new, manual check.
function toleranceForm(summary, report) {
  const input = el('input', {
    type: 'number',
    name: 'tolerance_mm',
    min: '0.01',
    step: 'any',
    required: true,
    value: String(report.tolerance_mm),
    'aria-label': 'tolerance in mm',
  });
  const form = el(
    'form',
    {
      class: 'tolerance-form',
      onsubmit: async (event) => {
        event.preventDefault();
        try {
          const made = await send('POST', '/api/v1/assembly-checks', {
            upper_scan: summary.upper_scan,
            lower_scan: summary.lower_scan,
            tolerance_mm: Number(input.value),
          });
          setStatus(`Check ${made.id} made at ${mm(Number(input.value))} mm.`);
        } catch (e) {
          setStatus(e.message, true);
        }
        refresh();
      },
    },
    el('label', {}, 'Check again with a tolerance of ', input, ' mm '),
    el('button', { type: 'submit' }, 'Check'),
  );
  return form;
}

// One row per joint (pair of segments) with its newest current check.
function renderJoints(checks) {
  const joints = new Map();
  for (const c of checks) {
    if (c.current === false || !c.segments || !c.segments.upper || !c.segments.lower) continue;
    const key = `${c.segments.upper.segment}\u0000${c.segments.lower.segment}`;
    const known = joints.get(key);
    if (!known || known.id < c.id) joints.set(key, c);
  }
  const order = (c) => c.segments.upper.order ?? Number.MAX_SAFE_INTEGER;
  const rows = [...joints.values()]
    .sort((a, b) => order(a) - order(b) || a.id - b.id)
    .map((c) => {
      const verdict =
        c.state === 'succeeded'
          ? el('span', { class: `verdict ${c.within_tolerance ? 'pass' : 'fail'}` }, c.within_tolerance ? 'PASS' : 'FAIL')
          : stateBadge(c.state);
      return el(
        'tr',
        { dataset: { check: c.id } },
        el('td', {}, `${c.segments.upper.segment} / ${c.segments.lower.segment}`),
        el('td', { class: 'joint-verdict' }, verdict),
        el('td', { class: 'num' }, c.state === 'succeeded' ? `${mm(c.max_error_mm)} mm` : '–'),
        el('td', { class: 'num' }, `${mm(c.tolerance_mm)} mm`),
        el('td', {}, el('a', { href: `#check-${c.id}`, onclick: (e) => jumpTo(e, c.id) }, `check ${c.id}`)),
      );
    });
  document.querySelector('#joints tbody').replaceChildren(...rows);
  document.getElementById('no-joints').hidden = rows.length > 0;
}

function jumpTo(event, id) {
  event.preventDefault(); // the hash names the tower
  const card = document.querySelector(`article.check[data-check="${id}"]`);
  if (card) card.scrollIntoView();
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
    getAll(`${path}/segments`, 'segments'),
    getAll(`${path}/assembly-checks`, 'assembly_checks'),
  ]);
  const erection = await loadErection(path, segments.segments, generation);
  await loadChecks(checks.assembly_checks, generation);
  if (generation !== view.generation) return false;
  document.getElementById('tower').hidden = false;
  document.getElementById('tower-title').textContent = `Tower ${segments.tower}`;
  renderSegments(segments.segments);
  renderJoints(checks.assembly_checks);
  renderErection(erection.doc, erection.problem, segments.tower);
  const all = document.getElementById('show-superseded').checked;
  const shown = checks.assembly_checks.filter((c) => all || c.current !== false);
  document.getElementById('no-checks').hidden = shown.length > 0;
  document.getElementById('checks').replaceChildren(...shown.map(renderCheck));
  const busyScan = segments.segments.some((s) => s.scans.some((scan) => ACTIVE.has(scan.state)));
  const busyCheck = checks.assembly_checks.some((c) => ACTIVE.has(c.state));
  return busyScan || busyCheck;
}

async function refresh() {
  clearTimeout(view.timer);
  const generation = view.generation;
  let busy = false;
  try {
    const { towers } = await getAll('/api/v1/towers', 'towers');
    if (generation !== view.generation) return;
    view.tower = towerFromHash();
    if (view.tower === null && towers.length === 1) view.tower = towers[0].name;
    renderTowers(towers);
    document.getElementById('tower').hidden = view.tower === null;
    if (view.tower !== null) busy = await refreshTower(view.tower, generation);
    if (view.scan !== null) await refreshScan(view.scan, generation);
    if (generation !== view.generation) return;
    setStatus(`Updated ${localTime(new Date())}${busy ? ' (jobs running)' : ''}`);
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
  for (const url of view.reportUrls.values()) URL.revokeObjectURL(url);
  view.reportUrls.clear();
  refresh();
}

// --- Upload ---------------------------------------------------------------------------------

// PTX and E57 coordinates are metres by their formats; the others carry no unit.
const METRE_FORMATS = { ptx: 'PTX', e57: 'E57' };

function unitsFromFile() {
  const form = document.getElementById('upload');
  const file = form.elements.file.files[0];
  const select = form.elements.units;
  const note = document.getElementById('units-note');
  const format = file ? METRE_FORMATS[file.name.split('.').pop().toLowerCase()] : undefined;
  if (format) {
    select.value = 'm';
    note.textContent = `m: ${format} coordinates are metres by the format.`;
  } else if (file) {
    if (select.dataset.detected) select.value = '';
    note.textContent = 'This format carries no unit: choose the one the scanner software wrote.';
  } else {
    note.textContent = '';
  }
  select.dataset.detected = format ? 'yes' : '';
}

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
  document.getElementById('show-superseded').addEventListener('change', () => refresh());
  document.getElementById('upload').elements.file.addEventListener('change', unitsFromFile);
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
