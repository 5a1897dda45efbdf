// The five views: studies, one study, one run, a comparison of studies, the server's status.
// Each fills `root` and marks what scripts (and the browser tests) may wait for with
// data- attributes: data-state="ready" on <main> once drawn, data-live on a view that updates
// itself.

import { api, bar, caseName, duration, el, ended, errorBox, fmt, maxOf, meanStd, stateCell, stateName, time } from './util.js';
import { figure } from './plot.js';

const POLL_MS = 2000;

function link(href, text) { return el('a', { href }, text); }

function table(head, rows, attrs = {}) {
  return el('table', attrs,
    el('thead', {}, el('tr', {}, head.map((h) => (typeof h === 'string' ? el('th', {}, h) : h)))),
    el('tbody', {}, rows));
}

function num(value, digits) { return el('td', { class: 'num' }, fmt(value, digits)); }

function countsText(c = {}) {
  return `${c.succeeded || 0} succeeded, ${c.running || 0} running, ${c.queued || 0} queued` +
    ((c.failed || 0) ? `, ${c.failed} failed` : '') + ((c.cancelled || 0) ? `, ${c.cancelled} cancelled` : '');
}

function doneFraction(c = {}) {
  const total = (c.queued || 0) + (c.running || 0) + (c.succeeded || 0) + (c.failed || 0) + (c.cancelled || 0);
  return total ? ((c.succeeded || 0) + (c.failed || 0) + (c.cancelled || 0)) / total : 0;
}

// ---- studies -------------------------------------------------------------------------------

export async function studiesPage(root, params) {
  const filter = params.get('filter') || '';
  const token = params.get('page_token') || '';
  const size = params.get('page_size') || '50';
  const form = el('form', { class: 'toolbar', method: 'get', action: '/' },
    el('label', {}, 'Filter ', el('input', { name: 'filter', value: filter, size: 28,
      placeholder: 'state=RUNNING or name=paper-A' })),
    el('label', {}, 'Per page ', el('input', { name: 'page_size', value: size, size: 4 })),
    el('button', { type: 'submit' }, 'Show'));
  const body = el('tbody');
  const compare = el('button', { type: 'button', id: 'compare', onclick: () => {
    const ids = [...body.querySelectorAll('input[type=checkbox]:checked')].map((c) => c.value);
    if (ids.length) location.href = `/compare?studies=${ids.map(encodeURIComponent).join(',')}`;
  } }, 'Compare selected');
  const pager = el('div', { class: 'toolbar' });
  const note = el('p', { class: 'muted', id: 'updated' });
  root.replaceChildren(el('h1', {}, 'Studies'), form,
    el('table', { id: 'studies' }, el('thead', {}, el('tr', {},
      ['', 'Study', 'Name', 'Case', 'State', 'Progress', 'Runs', 'Created'].map((h) => el('th', {}, h)))), body),
    el('div', { class: 'toolbar' }, compare), pager, note);

  const query = new URLSearchParams({ filter, page_size: size, page_token: token });
  const draw = (reply) => {
    const checked = new Set([...body.querySelectorAll('input:checked')].map((c) => c.value));
    body.replaceChildren(...reply.studies.map((st) => {
      const s = st.study || {};
      return el('tr', { 'data-study': st.id, 'data-state': stateName(st.state) },
        el('td', {}, el('input', { type: 'checkbox', value: st.id, checked: checked.has(st.id) })),
        el('td', {}, link(`/studies/${encodeURIComponent(st.id)}`, st.id)),
        el('td', { class: 'wrap' }, s.name || ''),
        el('td', {}, caseName(s.case)),
        stateCell(st.state),
        el('td', {}, bar(doneFraction(st.counts), countsText(st.counts)), ' ',
           el('span', { class: 'pct' }, `${Math.round(doneFraction(st.counts) * 100)} %`)),
        el('td', { class: 'wrap' }, countsText(st.counts)),
        el('td', {}, time(st.create_time_ms)));
    }));
    if (!reply.studies.length) body.append(el('tr', {}, el('td', { colspan: 8, class: 'muted' }, 'No studies.')));
    pager.replaceChildren(
      token ? link(`/?${new URLSearchParams({ filter, page_size: size })}`, 'First page') : '',
      reply.next_page_token ? link(`/?${new URLSearchParams({ filter, page_size: size, page_token: reply.next_page_token })}`, 'Next page') : '');
    note.textContent = `Updated ${new Date().toLocaleTimeString()}` +
      (reply.studies.some((st) => !ended(st)) ? '; updating every 2 s while runs are queued or running.' : '.');
    return reply.studies.some((st) => !ended(st));
  };
  let live = draw(await api(`/api/studies?${query}`));
  root.dataset.live = live ? 'yes' : 'no';
  const poll = async () => {
    try { live = draw(await api(`/api/studies?${query}`)); } catch (e) { note.textContent = `Update failed: ${e.message}`; }
    root.dataset.live = live ? 'yes' : 'no';
    if (live) setTimeout(poll, POLL_MS);
  };
  if (live) setTimeout(poll, POLL_MS);
}

// ---- one study -----------------------------------------------------------------------------

// Steady values by (case, S): the mean over the seeds, with the standard deviation over the
// seeds as the error bar when there are several, else the run's own deviation over its window.
// With studyCase given, every result counts as that case: a case-B study's S = 0 runs are case
// A's runs (one sample at S = 0, docs/protocol.md), and belong on the study's own curve.
export function bySizeSpan(results, key, studyCase) {
  const groups = new Map();
  for (const r of results) {
    const c = studyCase !== undefined ? caseName(studyCase) : caseName(r.shape_case);
    const k = `${c}|${r.size_span}`;
    if (!groups.has(k)) groups.set(k, { case: c, x: r.size_span, runs: [] });
    groups.get(k).runs.push(r[key]);
  }
  const out = new Map();
  for (const g of groups.values()) {
    const means = g.runs.map((m) => m.mean);
    const mean = means.reduce((a, b) => a + b, 0) / means.length;
    const err = means.length > 1
      ? Math.sqrt(means.reduce((a, b) => a + (b - mean) ** 2, 0) / (means.length - 1))
      : g.runs[0].std;
    if (!out.has(g.case)) out.set(g.case, []);
    out.get(g.case).push({ x: g.x, y: mean, err, n: means.length });
  }
  for (const pts of out.values()) pts.sort((a, b) => a.x - b.x);
  return out;
}

export const STEADY = [
  ['solid_fraction', 'Solid fraction ν', 'nu'],
  ['q_over_p', 'Shear strength q/p', 'q_over_p'],
  ['coordination', 'Coordination Z', 'Z'],
  ['floating_fraction', 'Floating fraction c0', 'c0'],
];

export function steadyFigures(seriesOf, prefix) {
  return el('div', { class: 'figures' }, STEADY.map(([key, title, short]) => figure({
    name: `${prefix}-${short}`, title, kind: 'cartesian', style: 'points', xLabel: 'size span S',
    yLabel: short, xName: 'S', yName: short, series: seriesOf(key),
  })));
}

function resultsTable(results) {
  return table(['Run', 'S', 'seed', 'ν', 'q/p', 'p', 'Z', 'c0', 'rows', 'from strain', 'warnings'].map((h, i) =>
    el('th', { class: i > 0 && i < 10 ? 'num' : '' }, h)),
  results.map((r) => el('tr', { 'data-run': r.run_id },
    el('td', {}, link(`/runs/${encodeURIComponent(r.run_id)}`, r.name)),
    num(r.size_span, 3), el('td', { class: 'num' }, String(r.seed)),
    el('td', { class: 'num' }, meanStd(r.solid_fraction)), el('td', { class: 'num' }, meanStd(r.q_over_p)),
    el('td', { class: 'num' }, meanStd(r.p)), el('td', { class: 'num' }, meanStd(r.coordination)),
    el('td', { class: 'num' }, meanStd(r.floating_fraction)), el('td', { class: 'num' }, String(r.rows)),
    num(r.from_strain, 3), el('td', { class: 'wrap' }, (r.warnings || []).length ? r.warnings.join('; ') : ''))),
  { id: 'results' });
}

function progressRows(runs) {
  return runs.map((p) => {
    const target = Number(p.target_strain) || 0;
    const f = target > 0 ? Number(p.strain) / target : 0;
    return el('tr', { 'data-run': p.run_id, 'data-state': stateName(p.state) },
      el('td', {}, link(`/runs/${encodeURIComponent(p.run_id)}`, p.name)), stateCell(p.state),
      el('td', {}, p.phase || ''),
      el('td', {}, bar(f), ' ', el('span', { class: 'strain' }, `${fmt(p.strain, 3)} / ${fmt(target, 3)}`)),
      num(p.q_over_p), num(p.solid_fraction), num(p.steps_per_second, 3), el('td', {}, duration(p.seconds_left)),
      el('td', {}, p.worker || ''), el('td', { class: 'wrap' }, p.last_error || ''));
  });
}

export async function studyPage(root, id) {
  const [record, results] = await Promise.all([api(`/api/studies/${encodeURIComponent(id)}`),
                                               api(`/api/studies/${encodeURIComponent(id)}/results`)]);
  const st = record.study, s = st.study || {};
  const head = el('div');
  const progress = el('tbody');
  const resultBox = el('div', { id: 'steady' });
  const drawHead = (study) => head.replaceChildren(
    el('h1', {}, s.name || study.id),
    el('dl', { class: 'facts' },
      el('dt', {}, 'Study'), el('dd', {}, study.id),
      el('dt', {}, 'State'), el('dd', { class: `state state-${stateName(study.state)}`, id: 'study-state' }, stateName(study.state)),
      el('dt', {}, 'Runs'), el('dd', { id: 'counts' }, countsText(study.counts)),
      el('dt', {}, 'Case'), el('dd', {}, caseName(s.case)),
      el('dt', {}, 'Grains'), el('dd', {}, String(s.particles ?? '')),
      el('dt', {}, 'λ'), el('dd', {}, `${fmt(s.lambda_min)} to ${fmt(s.lambda_max)}`),
      el('dt', {}, 'I, P, target strain'), el('dd', {}, `${fmt(s.inertial_number)}, ${fmt(s.pressure)}, ${fmt(s.target_strain)}`),
      el('dt', {}, 'Created'), el('dd', {}, time(study.create_time_ms)),
      s.description ? el('dt', {}, 'Description') : '', s.description ? el('dd', { class: 'wrap' }, s.description) : ''),
    el('p', {}, link(`/compare?studies=${encodeURIComponent(study.id)}`, 'Compare with other studies')));
  const drawResults = (res) => {
    const warned = res.results.filter((r) => (r.warnings || []).length);
    resultBox.replaceChildren(
      el('h2', {}, 'Steady state'),
      res.results.length ? resultsTable(res.results) : el('p', { class: 'muted' }, 'No run has finished yet.'),
      res.results.length ? steadyFigures((key) => [...bySizeSpan(res.results, key, s.case)].map(([c, pts]) =>
        ({ name: `case ${c}`, points: pts, join: true })), `study-${st.id}`) : '',
      el('p', { class: 'muted' }, 'Each point: the mean over the seeds at that S (the error bar their standard deviation), or for one seed the run\'s mean over its steady window (the error bar its standard deviation there).'),
      warned.length ? el('h2', {}, 'Run health warnings') : '',
      warned.length ? el('ul', { class: 'warnings' }, warned.flatMap((r) => r.warnings.map((w) => el('li', {}, `${r.name}: ${w}`)))) : '',
      res.pending.length ? el('p', { class: 'muted' }, `${res.pending.length} run(s) without a result yet.`) : '');
  };
  drawHead(st);
  progress.replaceChildren(...progressRows(record.runs.map((r) => ({ run_id: r.id, name: r.name, state: r.state,
    strain: r.progress_strain, target_strain: r.target_strain, worker: r.lease_owner, last_error: r.last_error }))));
  drawResults(results);
  root.replaceChildren(head, el('h2', {}, 'Runs'),
    el('table', { id: 'progress' }, el('thead', {}, el('tr', {},
      ['Run', 'State', 'Phase', 'Strain', 'q/p', 'ν', 'steps/s', 'left', 'worker', 'error'].map((h) => el('th', {}, h)))), progress),
    resultBox);
  if (ended(st)) { root.dataset.live = 'no'; return; }

  // Live: the study's WatchStudy stream, relayed as server-sent events. When the stream fails
  // (the server restarted, the dashboard serves too many streams) the page reads the study
  // every few seconds and tries the stream again.
  root.dataset.live = 'yes';
  root.dataset.events = '0';
  let succeeded = st.counts.succeeded || 0;
  let drawn = 0;  // the latest results read wins, whatever order the answers come in
  const note = el('p', { class: 'muted', id: 'live-note' });
  head.after(note);
  const refreshResults = async () => {
    const ticket = ++drawn;
    try {
      const res = await api(`/api/studies/${encodeURIComponent(id)}/results`);
      if (ticket === drawn) drawResults(res);
    } catch (err) { /* the next change tries again */ }
  };
  const show = async (study, runs, final) => {
    drawHead(study);
    progress.replaceChildren(...progressRows(runs));
    if ((study.counts.succeeded || 0) !== succeeded || final) {
      succeeded = study.counts.succeeded || 0;
      await refreshResults();
    }
    if (final) root.dataset.live = 'no';
  };
  const subscribe = () => {
    const events = new EventSource(`/api/studies/${encodeURIComponent(id)}/events`);
    events.addEventListener('progress', (e) => {
      const ev = JSON.parse(e.data);
      root.dataset.events = String(Number(root.dataset.events) + 1);
      note.textContent = '';
      show(ev.study, ev.runs, ev.final);
      if (ev.final) events.close();
    });
    const lost = (why) => {
      events.close();
      if (root.dataset.live === 'no') return;
      note.textContent = `Live updates interrupted (${why}); reading the study again every 3 s.`;
      setTimeout(poll, 3000);
    };
    events.addEventListener('end', (e) => {
      const body = JSON.parse(e.data || '{}');
      if (body.error) lost(body.error);
      else events.close();
    });
    events.addEventListener('error', () => { if (events.readyState === EventSource.CLOSED) lost('the stream closed'); });
  };
  const poll = async () => {
    try {
      const rec = await api(`/api/studies/${encodeURIComponent(id)}`);
      const done = ended(rec.study);
      await show(rec.study, rec.runs.map((r) => ({ run_id: r.id, name: r.name, state: r.state, strain: r.progress_strain,
        target_strain: r.target_strain, worker: r.lease_owner, last_error: r.last_error, phase: stateName(r.state).toLowerCase() })), done);
      if (done) { note.textContent = ''; return; }
      subscribe();
    } catch (err) {
      // A refusal (the study is gone, the dashboard does not take this address) will not pass.
      if (err.status >= 400 && err.status < 500) {
        note.textContent = `Cannot read the study: ${err.message}`;
        root.dataset.live = 'no';
        return;
      }
      note.textContent = `Cannot read the study (${err.message}); trying again in 3 s.`;
      setTimeout(poll, 3000);
    }
  };
  subscribe();
}

// ---- one run -------------------------------------------------------------------------------

const SERIES = [
  ['q_over_p', 'q/p'], ['solid_fraction', 'ν'], ['p', 'p'], ['coordination', 'Z'],
  ['floating_fraction', 'c0'], ['nlgs_iterations', 'sweeps per step'],
];

// The fits of docs/analysis.md over theta in [0, pi).
function fitCurve(kind, fit, fnMean) {
  const pts = [];
  for (let k = 0; k <= 90; ++k) {
    const t = (k / 90) * Math.PI;
    let r;
    if (kind === 'branch') r = (1 / Math.PI) * (1 + fit.a * Math.cos(2 * (t - fit.theta)));
    else if (kind === 'orthoradial_force') r = -fnMean * fit.a * Math.sin(2 * (t - fit.theta));
    else r = fit.mean * (1 + fit.a * Math.cos(2 * (t - fit.theta)));
    pts.push({ theta: t, r, x: t, y: r });
  }
  return pts;
}

function frameFigures(runId, frame) {
  const a = frame.analysis || {};
  const d = a.distributions;
  const fabric = a.fabric || {};
  const fits = fabric[fabric.fit] || fabric.least_squares || {};
  if (!d) return el('p', { class: 'muted' }, 'No distributions in this frame.');
  const fnMean = fits.radial_force ? fits.radial_force.mean : NaN;
  // A fit the analysis could not determine comes as nulls: it is left out, not drawn as zero.
  const determined = (key) => {
    const f = fits[key];
    const mean = key === 'orthoradial_force' ? fnMean : key === 'branch' ? 1 : f && f.mean;
    return f && [f.a, f.theta, mean].every((v) => typeof v === 'number' && Number.isFinite(v));
  };
  const polarOf = (key, title, dataKey) => {
    const measured = d.theta.map((t, k) => ({ theta: t, r: d[dataKey][k], x: t, y: d[dataKey][k] }));
    const series = [{ name: 'measured', points: measured, style: 'points' }];
    if (determined(key)) series.push({ name: `fit (${fabric.fit || 'least squares'})`, points: fitCurve(key, fits[key], fnMean), style: 'line' });
    return figure({ name: `${runId}-frame${frame.frame_index}-${dataKey}`, title, kind: 'polar', series });
  };
  const ft = d.theta.map((t, k) => ({ x: t * 180 / Math.PI, y: d.orthoradial_force[k] }));
  const ftSeries = [{ name: 'measured', points: ft, style: 'points' }];
  if (determined('orthoradial_force'))
    ftSeries.push({ name: 'fit', points: fitCurve('orthoradial_force', fits.orthoradial_force, fnMean).map((p) => ({ x: p.theta * 180 / Math.PI, y: p.r })), style: 'line' });
  return el('div', { class: 'figures' },
    polarOf('branch', 'P_B(θ)', 'probability'),
    polarOf('radial_force', '⟨f′n⟩(θ)', 'radial_force'),
    figure({ name: `${runId}-frame${frame.frame_index}-orthoradial_force`, title: '⟨f′t⟩(θ)', kind: 'cartesian',
             xLabel: 'θ (degrees)', yLabel: 'f′t', xName: 'theta_deg', yName: 'orthoradial_force', series: ftSeries, width: 340, height: 300 }),
    polarOf('length', '⟨ℓ⟩(θ)', 'length'));
}

function classTable(frame) {
  const classes = (frame.analysis || {}).classes || [];
  return table(['λ class', 'grains', 'floating', 'Z', 'c0', 'p_i', 'q_i', 'q_i/p_i', 'orientation (°)'].map((h) => el('th', { class: 'num' }, h)),
    classes.map((c) => el('tr', {},
      el('td', { class: 'num' }, `${fmt(c.lambda_low, 3)}–${fmt(c.lambda_high, 3)}`), num(c.grains), num(c.floating),
      num(c.coordination), num(c.floating_fraction), num(c.p), num(c.q), num(c.q_over_p),
      num(c.orientation === null ? null : c.orientation * 180 / Math.PI, 3))), { id: 'classes' });
}

export async function runPage(root, id, params) {
  const run = await api(`/api/runs/${encodeURIComponent(id)}`);
  const head = el('div');
  const seriesBox = el('div', { id: 'series' });
  const frameBox = el('div', { id: 'frame' });
  const drawHead = (r) => head.replaceChildren(
    el('h1', {}, r.name),
    el('dl', { class: 'facts' },
      el('dt', {}, 'Run'), el('dd', {}, r.id),
      el('dt', {}, 'Study'), el('dd', {}, link(`/studies/${encodeURIComponent(r.study_id)}`, r.study_id)),
      el('dt', {}, 'State'), el('dd', { class: `state state-${stateName(r.state)}`, id: 'run-state' }, stateName(r.state)),
      el('dt', {}, 'S, seed'), el('dd', {}, `${fmt(r.size_span, 3)}, ${r.seed}`),
      el('dt', {}, 'Strain'), el('dd', { id: 'run-strain' }, bar(r.target_strain > 0 ? r.progress_strain / r.target_strain : 0), ` ${fmt(r.progress_strain, 3)} of ${fmt(r.target_strain, 3)}`),
      el('dt', {}, 'Attempts'), el('dd', {}, `${r.attempts} of ${r.max_attempts}`),
      el('dt', {}, 'Started, finished'), el('dd', {}, `${time(r.start_time_ms)} ${time(r.finish_time_ms)}`),
      r.lease_owner ? el('dt', {}, 'Worker') : '', r.lease_owner ? el('dd', {}, r.lease_owner) : '',
      r.reused_from ? el('dt', {}, 'Reuses') : '', r.reused_from ? el('dd', {}, link(`/runs/${encodeURIComponent(r.reused_from)}`, r.reused_from)) : '',
      r.last_error ? el('dt', {}, 'Error') : '', r.last_error ? el('dd', { class: 'wrap' }, r.last_error) : ''));
  drawHead(run);
  root.replaceChildren(head, el('h2', {}, 'Time series'), seriesBox, el('h2', {}, 'Frames'), frameBox);

  let steady = null;
  const findSteady = async () => {
    try {
      const res = await api(`/api/studies/${encodeURIComponent(run.study_id)}/results`);
      steady = res.results.find((r) => r.run_id === id) || null;
    } catch (e) { steady = null; }
  };
  const drawSeries = async () => {
    const { rows } = await api(`/api/runs/${encodeURIComponent(id)}/series`);
    const band = steady ? [steady.from_strain, maxOf(rows.map((r) => r.strain))] : null;
    seriesBox.replaceChildren(
      rows.length ? el('div', { class: 'figures' }, SERIES.map(([key, label]) => figure({
        name: `${run.name}-${key}`, title: `${label} against strain`, kind: 'cartesian', style: 'line',
        xLabel: 'shear strain γ', yLabel: label, xName: 'strain', yName: key, band,
        series: [{ name: label, points: rows.map((r) => ({ x: r.strain, y: Number(r[key]) })) }],
      }))) : el('p', { class: 'muted' }, 'No rows yet.'),
      band ? el('p', { class: 'muted' }, `Shaded: the steady window, from strain ${fmt(steady.from_strain, 3)}.`) : '');
    seriesBox.dataset.rows = String(rows.length);
  };

  // The frames of the archive: a slider over them, the picture, the distributions and classes.
  const drawFrames = async () => {
    let last;
    try { last = await api(`/api/runs/${encodeURIComponent(id)}/frame`); } catch (e) {
      frameBox.replaceChildren(el('p', { class: 'muted' }, e.status === 404 ? 'No archive yet.' : e.message));
      return;
    }
    const count = last.frame_count;
    const wanted = Math.min(count - 1, Math.max(0, Number.parseInt(params.get('frame') ?? String(count - 1), 10) || 0));
    const slider = el('input', { type: 'range', id: 'frame-slider', min: 0, max: count - 1, step: 1, value: wanted });
    const colouring = el('select', { id: 'colouring' }, ['activity', 'lambda', 'none'].map((c) => el('option', { value: c }, c)));
    const strainLabel = el('span', { id: 'frame-strain' });
    const img = el('img', { id: 'picture', alt: 'the sample and its force network', width: 560 });
    const figures = el('div', { id: 'frame-figures' });
    const classes = el('div', { id: 'frame-classes' });
    let shown = -1;
    const show = async () => {
      const k = Number(slider.value);
      frameBox.dataset.loading = 'yes';
      img.src = `/api/runs/${encodeURIComponent(id)}/picture?index=${k}&colouring=${colouring.value}`;
      const frame = k === last.frame_index ? last : await api(`/api/runs/${encodeURIComponent(id)}/frame?index=${k}`);
      if (Number(slider.value) !== k) return;  // moved on meanwhile
      shown = k;
      strainLabel.textContent = `frame ${frame.frame_index + 1} of ${count}, strain ${fmt(frame.strain, 4)}, step ${frame.step}`;
      figures.replaceChildren(frameFigures(run.name, frame));
      classes.replaceChildren(el('h2', {}, 'Shape classes'), classTable(frame));
      frameBox.dataset.frame = String(frame.frame_index);
      frameBox.dataset.strain = String(frame.strain);
      frameBox.dataset.loading = 'no';
      const url = new URL(location.href);
      url.searchParams.set('frame', String(k));
      history.replaceState(null, '', url);
    };
    slider.addEventListener('input', () => { if (Number(slider.value) !== shown) show(); });
    colouring.addEventListener('change', show);
    frameBox.replaceChildren(el('div', { class: 'toolbar' }, el('label', {}, 'Frame ', slider), strainLabel,
      el('label', {}, 'Colour ', colouring),
      el('a', { href: '#', onclick: (e) => { e.preventDefault(); window.open(img.src); } }, 'Picture as SVG')),
    el('div', { class: 'frame' }, img, figures), classes);
    await show();
  };

  await findSteady();
  await drawSeries();
  await drawFrames();
  const live = () => ['RUN_STATE_QUEUED', 'RUN_STATE_RUNNING'].includes(run.state);
  root.dataset.live = live() ? 'yes' : 'no';
  const poll = async () => {
    try {
      const r = await api(`/api/runs/${encodeURIComponent(id)}`);
      const finished = !['RUN_STATE_QUEUED', 'RUN_STATE_RUNNING'].includes(r.state);
      Object.assign(run, r);
      drawHead(r);
      if (finished) await findSteady();
      await drawSeries();
      if (finished) await drawFrames();
    } catch (e) { /* try again */ }
    root.dataset.live = live() ? 'yes' : 'no';
    if (live()) setTimeout(poll, POLL_MS);
  };
  if (live()) setTimeout(poll, POLL_MS);
}

// ---- compare -------------------------------------------------------------------------------

export async function comparePage(root, params) {
  const ids = (params.get('studies') || '').split(',').map((s) => s.trim()).filter(Boolean);
  const list = await api('/api/studies?page_size=200');
  const listed = new Set(list.studies.map((st) => st.id));
  const picker = el('form', { class: 'toolbar', method: 'get', action: '/compare', id: 'picker' },
    el('span', {}, 'Studies:'),
    list.studies.map((st) => el('label', {}, el('input', { type: 'checkbox', value: st.id, checked: ids.includes(st.id) }),
      ` ${(st.study && st.study.name) || st.id} (${caseName(st.study && st.study.case)})`)),
    // Studies asked for in the address but beyond the first page of the list stay chosen.
    ids.filter((sid) => !listed.has(sid)).map((sid) => el('label', {}, el('input', { type: 'checkbox', value: sid, checked: true }), ` ${sid}`)),
    el('input', { type: 'hidden', name: 'studies', value: ids.join(',') }),
    el('button', { type: 'submit' }, 'Compare'));
  picker.addEventListener('submit', () => {
    picker.querySelector('input[name=studies]').value =
      [...picker.querySelectorAll('input[type=checkbox]:checked')].map((c) => c.value).join(',');
  });
  root.replaceChildren(el('h1', {}, 'Compare studies'), picker);
  if (!ids.length) { root.append(el('p', { class: 'muted' }, 'Pick two or more studies.')); return; }
  const loaded = await Promise.all(ids.map(async (sid) => {
    const [rec, res] = await Promise.all([api(`/api/studies/${encodeURIComponent(sid)}`),
                                          api(`/api/studies/${encodeURIComponent(sid)}/results`)]);
    return { id: sid, name: (rec.study.study && rec.study.study.name) || sid,
             studyCase: rec.study.study && rec.study.study.case, results: res.results };
  }));
  const seriesOf = (key) => loaded.flatMap((s) => [...bySizeSpan(s.results, key, s.studyCase)].map(([c, pts]) =>
    ({ name: `${s.name} (${c})`, points: pts, join: true })));
  root.append(
    el('h2', {}, 'Steady values against S'),
    steadyFigures(seriesOf, 'compare'),
    el('p', { class: 'muted' }, 'One series per study and case; points and error bars as on a study page.'),
    table(['Study', 'runs with a result'], loaded.map((s) => el('tr', {}, el('td', {}, link(`/studies/${encodeURIComponent(s.id)}`, s.name)), num(s.results.length)))));
}

// ---- status --------------------------------------------------------------------------------

function familyTable(families, name) {
  const f = families.find((x) => x.name === name);
  if (!f) return null;
  return f;
}

export async function statusPage(root) {
  const status = await api('/api/status');
  root.replaceChildren(el('h1', {}, 'Status'), el('p', {}, `Reading granular-server at ${status.server}.`));
  if (status.metrics_error) { root.append(errorBox({ message: status.metrics_error })); return; }
  if (!status.metrics) {
    root.append(el('p', { class: 'muted' }, 'No metrics endpoint configured: start the dashboard with --metrics HOST:PORT (the server\'s --metrics-listen).'));
    return;
  }
  const fams = status.metrics.families;
  const value = (name, labels = {}) => {
    const f = familyTable(fams, name);
    if (!f) return null;
    const s = f.samples.find((x) => Object.entries(labels).every(([k, v]) => x.labels[k] === v));
    return s ? s.value : null;
  };
  const byLabel = (name, label) => {
    const f = familyTable(fams, name);
    return f ? f.samples.map((s) => el('tr', {}, el('td', {}, s.labels[label] || ''), num(s.value))) : [];
  };
  root.append(el('p', { class: 'muted' }, `Metrics from http://${status.metrics.address}/metrics, read in ${fmt(status.metrics.scrape_ms, 3)} ms.`));
  const overview = [
    ['Queue depth', 'granular_queue_depth'], ['Workers connected', 'granular_workers_connected'],
    ['Workers registered', 'granular_workers_registered'], ['Leases expiring soon', 'granular_leases_expiring'],
    ['Leases expired (total)', 'granular_leases_expired_total'], ['Store size (bytes)', 'granular_store_bytes'],
    ['Artifacts (bytes)', 'granular_artifact_bytes'],
  ].filter(([, n]) => familyTable(fams, n));
  root.append(el('h2', {}, 'Overview'), table(['', ''], overview.map(([t, n]) => el('tr', { 'data-metric': n }, el('td', {}, t), num(value(n), 6)))));
  root.append(el('div', { class: 'figures' },
    el('div', {}, el('h2', {}, 'Studies by state'), table(['state', 'studies'], byLabel('granular_studies', 'state'), { id: 'studies-by-state' })),
    el('div', {}, el('h2', {}, 'Runs by state'), table(['state', 'runs'], byLabel('granular_runs', 'state'), { id: 'runs-by-state' }))));
  const running = (familyTable(fams, 'granular_run_info') || { samples: [] }).samples;
  if (running.length) {
    const sps = familyTable(fams, 'granular_run_steps_per_second');
    const strain = familyTable(fams, 'granular_run_strain');
    const at = (f, run) => { const s = f && f.samples.find((x) => x.labels.run === run); return s ? s.value : null; };
    root.append(el('h2', {}, 'Running'), table(['run', 'name', 'phase', 'worker', 'strain', 'steps/s'], running.map((s) =>
      el('tr', {}, el('td', {}, link(`/runs/${encodeURIComponent(s.labels.run)}`, s.labels.run)), el('td', {}, s.labels.name || ''),
        el('td', {}, s.labels.phase || ''), el('td', {}, s.labels.worker || ''), num(at(strain, s.labels.run)), num(at(sps, s.labels.run))))));
  }
  const calls = familyTable(fams, 'granular_rpc_calls_total');
  const dur = familyTable(fams, 'granular_rpc_duration_seconds');
  if (calls) {
    const methods = new Map();
    for (const s of calls.samples) {
      const m = methods.get(s.labels.method) || { calls: 0, errors: 0 };
      m.calls += s.value;
      if (s.labels.code !== 'OK') m.errors += s.value;
      methods.set(s.labels.method, m);
    }
    if (dur) for (const s of dur.samples) {
      const m = methods.get(s.labels.method);
      if (!m) continue;
      if (s.name.endsWith('_sum')) m.sum = s.value;
      if (s.name.endsWith('_count')) m.count = s.value;
    }
    root.append(el('h2', {}, 'Calls by method'), table(['method', 'calls', 'errors', 'mean latency (ms)'].map((h, i) => el('th', { class: i ? 'num' : '' }, h)),
      [...methods].sort().map(([name, m]) => el('tr', {}, el('td', {}, name), num(m.calls, 8), num(m.errors, 8),
        num(m.count ? (m.sum / m.count) * 1000 : null, 3))), { id: 'rpc' }));
  }
  root.append(el('h2', {}, 'Every metric'), table(['metric', 'type', 'samples', 'help'], fams.map((f) =>
    el('tr', {}, el('td', {}, f.name), el('td', {}, f.type), num(f.samples.length), el('td', { class: 'wrap' }, f.help)))));
}
