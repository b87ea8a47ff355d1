// towerscan dashboard: a tower's erection (GET /api/v1/towers/{tower}/erection and its
// elevation), loaded before app.js, whose helpers (el, mm, getJson, loadPicture, pictureOf)
// it calls once the page runs.

function verdictOf(pass) {
  if (pass === null || pass === undefined) return el('span', { class: 'verdict unknown' }, 'unknown');
  return el('span', { class: `verdict ${pass ? 'pass' : 'fail'}` }, pass ? 'PASS' : 'FAIL');
}

function mrad(value) {
  return typeof value === 'number' ? `${value.toFixed(3)} mrad` : '–';
}

function cornerList(byCorner) {
  return Object.entries(byCorner)
    .map(([corner, value]) => `${corner} ${mm(value)}`)
    .join(', ');
}

// The chain joint by joint, the tower's verdict, the corrections and the elevation; `problem`
// when the tower cannot be erected yet (fewer than two ordered segments).
function renderErection(doc, problem, name) {
  const verdict = document.getElementById('erection-verdict');
  const table = document.querySelector('#erection tbody');
  const fixes = document.getElementById('erection-corrections');
  const warnings = document.getElementById('erection-warnings');
  const picture = document.getElementById('erection-picture');
  if (!doc) {
    verdict.replaceChildren(el('span', { class: 'note' }, problem));
    for (const node of [table, fixes, warnings, picture]) node.replaceChildren();
    return;
  }
  const t = doc.tolerances;
  const top = doc.top
    ? `top at ${(doc.top.height_mm / 1000).toFixed(2)} m: offset ${mm(doc.top.axis_offset_mm[0])}, ${mm(doc.top.axis_offset_mm[1])} mm (limit ${mm(doc.top.verticality_limit_mm)} mm), lean ${mrad(doc.top.lean_mrad)}`
    : 'top unknown (the chain is broken)';
  verdict.replaceChildren(
    'Tower ',
    verdictOf(doc.pass),
    el('span', { class: 'erection-top' }, ` ${top}; verticality ${t.verticality}, corner step ${mm(t.corner_step_mm)} mm, contact ≥ ${t.min_contact_ratio}`),
  );
  table.replaceChildren(
    ...doc.joints.map((j) =>
      el(
        'tr',
        { class: j.seated ? null : 'broken' },
        el('td', {}, `${j.lower_segment} / ${j.upper_segment}`),
        el('td', { class: 'num' }, typeof j.height_mm === 'number' ? `${(j.height_mm / 1000).toFixed(2)} m` : '–'),
        el('td', { class: 'num' }, j.axis_offset_mm ? `${mm(j.axis_offset_mm[0])}, ${mm(j.axis_offset_mm[1])} mm` : '–'),
        el('td', { class: 'num' }, typeof j.verticality_limit_mm === 'number' ? `${mm(j.verticality_limit_mm)} mm` : '–'),
        el('td', { class: 'num' }, mrad(j.lean_mrad)),
        el('td', { class: 'num' }, mrad(j.joint_lean_mrad)),
        el('td', { class: 'num' }, typeof j.max_corner_step_mm === 'number' ? `${mm(j.max_corner_step_mm)} mm` : '–'),
        el('td', { class: 'num' }, typeof j.contact_ratio === 'number' ? j.contact_ratio.toFixed(2) : '–'),
        el('td', {}, j.seated ? verdictOf(j.pass) : el('span', { class: 'verdict fail' }, `chain broken: ${j.broken}`)),
      ),
    ),
  );
  fixes.replaceChildren(
    ...doc.corrections.map((c) =>
      el(
        'li',
        { class: 'correction' },
        `${c.lower_segment} / ${c.upper_segment}: ${c.method === 'shims' ? `shims ${cornerList(c.shims_mm)} mm` : `re-machine ${cornerList(c.machining_mm)} mm`}; then lean ${mrad(c.lean_after_mrad)} (${c.reason})`,
      ),
    ),
  );
  if (doc.corrections.length > 0) {
    fixes.append(el('li', { class: 'after' }, 'With every correction: tower ', verdictOf(doc.after_corrections.pass)));
  }
  warnings.replaceChildren(...doc.warnings.map((w) => el('li', {}, w)));
  picture.replaceChildren(pictureOf(erectionKey(doc), `Erection of tower ${name}`, `erection-${name}`));
}

// The picture changes with the scans used and the tolerances.
function erectionKey(doc) {
  return `erection:${doc.tower}:${JSON.stringify(doc.segments.map((s) => [s.scan, s.analysed]))}:${JSON.stringify(doc.tolerances)}`;
}

// An erection needs two segments with an order; before that there is nothing to ask for.
async function loadErection(path, segments, generation) {
  const ordered = segments.filter((s) => s.order !== null).length;
  if (ordered < 2) {
    return { problem: `No erection yet: ${ordered} segment(s) with an order, at least two are needed.` };
  }
  try {
    const doc = await getJson(`${path}/erection`);
    const key = erectionKey(doc);
    if (!view.pictures.has(key)) await loadPicture(key, `${path}/erection.svg`, generation);
    return { doc };
  } catch (e) {
    if (e.status === 409) return { problem: e.message };
    throw e;
  }
}

