// The snowpile dashboard: jobs, one job, one sweep. Reads /api/* of snowpile-web,
// whose JSON uses the proto's field names (proto/snowpile/v1/*.proto).
import { chart, sideView } from './plot.js';

const view = document.getElementById('view');
let closers = [];  // event streams of the page on screen

// Thesis table 4.2 (EDEM, 30 mm fall, 25 mm platform): work of adhesion against angle.
const THESIS_TABLE_4_2 = [
  { x: 0.218, y: 37.2 }, { x: 0.327, y: 40.0 }, { x: 0.436, y: 49.21 }, { x: 0.654, y: 62.9 }, { x: 0.872, y: 90.0 },
];

// Units from the proto's name suffixes (DESIGN.md: names carry units).
const UNITS = [
  ['_kg_m3', 'kg/m³'], ['_j_m2', 'J/m²'], ['_rad_s', 'rad/s'], ['_m_s2', 'm/s²'], ['_m_s', 'm/s'], ['_n_s', 'N·s'],
  ['_per_s', '1/s'], ['_deg', '°'], ['_kg', 'kg'], ['_pa', 'Pa'], ['_m', 'm'], ['_s', 's'], ['_n', 'N'], ['_j', 'J'],
];
const unitOf = (name) => (UNITS.find(([suffix]) => name.endsWith(suffix)) || [null, ''])[1];

const h = (tag, attrs = {}, ...children) => {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'class') node.className = v; else node.setAttribute(k, v);
  }
  for (const c of children.flat()) node.append(c instanceof Node ? c : String(c));
  return node;
};
const fmt = (v, digits = 4) => (typeof v === 'number' ? (Number.isInteger(v) ? String(v) : v.toPrecision(digits)) : String(v));
const shortName = (path) => path.replace(/^(repose|impact|pulloff)\./, '').replace('interactions[0].', 'pp.');

async function api(path) {
  const res = await fetch(path);
  const body = await res.json();
  if (!res.ok) throw new Error(body.error || res.statusText);
  return body;
}

function stream(path, onData) {
  const source = new EventSource(path);
  source.onmessage = (e) => onData(JSON.parse(e.data));
  closers.push(() => source.close());
  return source;
}

function progressBar(fraction) {
  const f = Math.max(0, Math.min(1, fraction || 0));
  const fill = h('div', { class: 'fill' });
  fill.style.width = `${(f * 100).toFixed(1)}%`;
  return h('div', { class: 'bar', role: 'progressbar', 'aria-valuemin': '0', 'aria-valuemax': '1', 'aria-valuenow': f.toFixed(4) }, fill);
}
// How far a job has got, in words: simulated time, steps, particles (how many frozen), the pile's
// mass and height (the height says how near the hopper a column stands).
function progressText(p) {
  if (!p || !p.simulated_time_s) return '';
  const parts = [`t = ${fmt(p.simulated_time_s, 3)} s`];
  if (Number(p.steps || 0) > 0) parts.push(`${Number(p.steps).toLocaleString('en')} steps`);
  let particles = `${Number(p.particles || 0).toLocaleString('en')} particles`;
  if (Number(p.frozen_particles || 0) > 0) particles += ` (${Number(p.frozen_particles).toLocaleString('en')} frozen)`;
  parts.push(particles);
  if (p.pile_mass_kg) parts.push(`pile ${fmt(p.pile_mass_kg * 1e3, 3)} g` + (p.pile_height_m ? `, ${fmt(p.pile_height_m * 1e3, 3)} mm high` : ''));
  return ` ${parts.join(' · ')}`;
}
// The job page's live part: the bar and the words beside it.
const liveProgress = (fraction, progress) =>
  [progressBar(fraction), h('span', { class: 'muted', id: 'job-progress-text' }, progressText(progress))];
const stateBadge = (state) => h('span', { class: `state state-${state}` }, state);

// Jobs: a table that the daemon's job list keeps up to date.
function jobsPage(params) {
  const state = params.get('state') || '', sweep = params.get('sweep') || '';
  const stateSelect = h('select', { id: 'state-filter' }, h('option', { value: '' }, 'any state'),
    ...['QUEUED', 'RUNNING', 'SUCCEEDED', 'FAILED', 'CANCELLED'].map((s) => h('option', { value: s }, s)));
  stateSelect.value = state;
  const sweepInput = h('input', { id: 'sweep-filter', type: 'number', min: '1', placeholder: 'sweep id', value: sweep });
  const apply = () => {
    const q = new URLSearchParams();
    if (stateSelect.value) q.set('state', stateSelect.value);
    if (sweepInput.value) q.set('sweep', sweepInput.value);
    location.hash = `#/?${q}`;
  };
  stateSelect.onchange = apply;
  sweepInput.onchange = apply;
  const tbody = h('tbody');
  const table = h('table', { id: 'jobs-table' },
    h('thead', {}, h('tr', {}, ...['job', 'kind', 'state', 'sweep', 'key parameters', 'progress', 'angle of repose'].map((c) => h('th', {}, c)))),
    tbody);
  const status = h('p', { class: 'muted', id: 'jobs-status' }, 'Waiting for the daemon…');
  view.replaceChildren(h('h1', {}, 'Jobs'), h('div', { class: 'filters' }, 'Filter:', stateSelect, sweepInput), table, status);
  const q = new URLSearchParams();
  if (state) q.set('state', state);
  if (sweep) q.set('sweep', sweep);
  stream(`/api/events?${q}`, (data) => {
    if (data.error) { status.textContent = data.error; status.className = 'error'; return; }
    const jobs = data.jobs || [];
    status.textContent = `${jobs.length} job(s), live`;
    status.className = 'muted';
    tbody.replaceChildren(...jobs.slice().reverse().map((job) => {
      const params = Object.entries(job.key_parameters || {}).map(([k, v]) => `${shortName(k)} = ${v}`).join(', ');
      const angle = job.state === 'SUCCEEDED' && job.kind === 'repose' ? `${job.angle_of_repose_deg.toFixed(1)}°` : '';
      return h('tr', { 'data-job-id': job.id, 'data-state': job.state },
        h('td', {}, h('a', { href: `#/job/${job.id}` }, job.id)),
        h('td', {}, job.kind),
        h('td', {}, stateBadge(job.state)),
        h('td', {}, job.sweep_id !== '0' ? h('a', { href: `#/sweep/${job.sweep_id}` }, job.sweep_id) : ''),
        h('td', { class: 'params' }, params),
        h('td', {}, progressBar(job.state === 'SUCCEEDED' ? 1 : job.progress?.fraction)),
        h('td', { class: 'num angle-cell' }, angle));
    }));
  });
}

function flatten(prefix, value, out) {
  if (Array.isArray(value)) value.forEach((v, i) => flatten(`${prefix}[${i}]`, v, out));
  else if (value && typeof value === 'object') for (const [k, v] of Object.entries(value)) flatten(prefix ? `${prefix}.${k}` : k, v, out);
  else out.push([prefix, value]);
  return out;
}

function keyValueTable(rows, id) {
  return h('table', { id }, h('tbody', {}, ...rows.map(([k, v]) => {
    const unit = unitOf(k.split('.').pop());
    return h('tr', {}, h('td', {}, k), h('td', { class: 'num' }, fmt(v)), h('td', { class: 'muted' }, unit));
  })));
}

// Where the run's wall time went (RunStats.time_breakdown), as LAMMPS ends a run:
// each section's seconds and its share of the process's wall time, as a bar.
// `sections` are result.proto's time_section options (the gateway's /api/info),
// the names the CLI prints; a part of a section (the contact loop, of force) is
// shown under it, and left out where the result has none.
function timeTable(breakdown, sections) {
  const wall = breakdown.wall_s;
  const shown = sections.filter((s) => !s.part_of || breakdown[s.field] > 0);
  return h('table', { id: 'time-table' }, h('tbody', {}, ...shown.map(({ field, name, holds: what, part_of: partOf }) => {
    const seconds = breakdown[field] || 0;  // proto3 JSON leaves zeros out
    const share = (100 * seconds) / wall;
    const fill = h('div', { class: 'fill' });
    fill.style.width = `${share.toFixed(1)}%`;  // through the CSSOM: the CSP refuses style attributes
    return h('tr', { 'data-section': name, ...(partOf ? { class: 'part' } : {}) }, h('td', {}, name), h('td', { class: 'muted' }, what),
      h('td', { class: 'num' }, `${fmt(seconds, 3)} s`), h('td', {}, h('div', { class: 'bar' }, fill)),
      h('td', { class: 'num share' }, `${share.toFixed(1)}%`));
  })));
}

function scalars(message) {
  return Object.entries(message || {}).filter(([, v]) => typeof v !== 'object');
}

// Surface height against radius, the fitted flank, and the angle (fig. 3.11).
function profileChart(svg, repose) {
  const points = (repose.profile || []).map((p) => ({ x: p.radius_m * 1e3, y: p.height_m * 1e3 }));
  const flank = [repose.fit_inner_radius_m, repose.fit_outer_radius_m].map((r) => ({ x: r * 1e3, y: (repose.fit_intercept_m - repose.fit_slope * r) * 1e3 }));
  chart(svg, [
    { name: 'surface (all sectors)', cls: 'profile-points', points, color: '#3b528b', radius: 2.5 },
    { name: `flank fit: ${repose.angle_of_repose_deg.toFixed(1)}°`, cls: 'flank-fit', points: flank, line: true, marker: false, color: '#cf222e' },
  ], { xLabel: 'radius (mm)', yLabel: 'surface height (mm)' });
}

function historyChart(svg, history) {
  const points = history.map((p) => ({ x: p.simulated_time_s, y: p.pile_mass_kg * 1e3 }));
  chart(svg, [{ name: 'pile mass', cls: 'history', points, line: true, radius: 2 }],
    { xLabel: 'simulated time (s)', yLabel: 'pile mass (g)' });
}

// The pile's height against time under the hopper's outlet: a pour that reaches it has
// become a column and ends there (repose.stop.stop_at_hopper).
function heightChart(svg, history, fallHeightM) {
  const points = history.map((p) => ({ x: p.simulated_time_s, y: (p.pile_height_m || 0) * 1e3 }));
  const times = points.map((p) => p.x);
  const outlet = [Math.min(...times), Math.max(...times)].map((x) => ({ x, y: fallHeightM * 1e3 }));
  chart(svg, [
    { name: 'pile height', cls: 'pile-height', points, line: true, radius: 2 },
    { name: 'hopper outlet', cls: 'hopper-outlet', points: outlet, line: true, marker: false, dash: '6 4', color: '#cf222e' },
  ], { xLabel: 'simulated time (s)', yLabel: 'height above the platform (mm)', yRange: [0, 1.3 * fallHeightM * 1e3] });  // room above the outlet for the legend
}

async function jobPage(id) {
  const header = h('div', { id: 'job-header' });
  const body = h('div', { class: 'grid' });
  view.replaceChildren(h('h1', {}, `Job ${id}`), header, body);
  const render = async () => {
    let job;
    try { job = await api(`/api/jobs/${id}`); } catch (e) { header.replaceChildren(h('p', { class: 'error' }, e.message)); return; }
    const live = h('span', { id: 'job-progress' }, ...liveProgress(job.state === 'SUCCEEDED' ? 1 : job.progress?.fraction, job.progress));
    header.replaceChildren(h('p', {}, `${job.kind} · `, stateBadge(job.state), ' ', live,
      job.sweep_id !== '0' ? h('span', {}, ' · sweep ', h('a', { href: `#/sweep/${job.sweep_id}` }, job.sweep_id)) : '',
      job.error ? h('span', { class: 'error' }, ` ${job.error}`) : ''));
    const cards = [];
    const repose = job.result?.repose;
    if (repose) {
      const angle = h('p', { class: 'angle', id: 'angle' }, `${repose.angle_of_repose_deg.toFixed(1)} ± ${repose.angle_of_repose_std_deg.toFixed(1)}°`);
      const svg = document.createElementNS('http://www.w3.org/2000/svg', 'svg');
      svg.id = 'profile-chart';
      profileChart(svg, repose);
      cards.push(h('div', { class: 'card' }, h('h2', {}, 'Angle of repose and pile profile'), angle,
        h('p', { class: 'muted' }, `${repose.flank_method}, ${repose.pile_particle_count} grains in the pile`), svg));
      const side = document.createElementNS('http://www.w3.org/2000/svg', 'svg');
      side.id = 'side-view';
      const sideCard = h('div', { class: 'card' }, h('h2', {}, 'Final particles, side view'), side);
      cards.push(sideCard);
      api(`/api/jobs/${id}/particles?max=20000`).then((p) => {
        sideView(side, p);
        sideCard.append(h('p', { class: 'muted' }, `${p.x_m.length} of ${p.total} particles`));
      }).catch((e) => sideCard.append(h('p', { class: 'muted' }, e.message)));
    }
    if ((job.progress_history || []).length) {
      const svg = document.createElementNS('http://www.w3.org/2000/svg', 'svg');
      svg.id = 'history-chart';
      historyChart(svg, job.progress_history);
      cards.push(h('div', { class: 'card' }, h('h2', {}, 'Pile mass against simulated time'), svg));
      const fallHeightM = job.spec?.repose?.fall_height_m;
      if (fallHeightM > 0 && job.progress_history.some((p) => p.pile_height_m > 0)) {
        const heights = document.createElementNS('http://www.w3.org/2000/svg', 'svg');
        heights.id = 'height-chart';
        heightChart(heights, job.progress_history, fallHeightM);
        cards.push(h('div', { class: 'card' }, h('h2', {}, 'Pile height against simulated time'), heights));
      }
    }
    if (job.result) {
      const kind = repose || job.result.impact || job.result.pulloff || {};
      const times = job.result.stats?.time_breakdown;
      const sections = await serverInfo.then((info) => info.time_sections || [], () => []);
      cards.push(h('div', { class: 'card' }, h('h2', {}, 'Metrics'), keyValueTable(scalars(kind), 'metrics-table'),
        h('h2', {}, 'Run'), keyValueTable(scalars(job.result.stats), 'stats-table'),
        ...(times?.wall_s > 0 && sections.length
          ? [h('h2', {}, `Where this process's ${fmt(times.wall_s, 3)} s of wall time went`), timeTable(times, sections)]
          : [])));
    }
    cards.push(h('div', { class: 'card' }, h('h2', {}, 'Parameters (canonical spec)'),
      h('div', { class: 'scroll' }, keyValueTable(flatten('', job.spec, []), 'spec-table'))));
    body.replaceChildren(...cards);
    return job;
  };
  const job = await render();
  if (job && (job.state === 'QUEUED' || job.state === 'RUNNING')) {
    const source = stream(`/api/jobs/${id}/events`, (event) => {
      const bar = document.querySelector('#job-progress');
      if (bar && event.progress) bar.replaceChildren(...liveProgress(event.progress.fraction, event.progress));
      if (event.final) { source.close(); render(); }
    });
  }
}

// Angle of repose against the swept parameter: one point per job with its
// sector spread, the mean over repeats, and table 4.2 for a Γ sweep.
async function sweepPage(id) {
  const sweep = await api(`/api/sweeps/${id}`).catch((e) => ({ error: e.message }));
  if (sweep.error) { view.replaceChildren(h('p', { class: 'error' }, sweep.error)); return; }
  const axis = (sweep.axes || [])[0];
  const done = sweep.rows.filter((r) => r.state === 'SUCCEEDED');
  const categorical = axis && done.some((r) => !Number.isFinite(parseFloat(r.axis_values[0])));
  const categories = axis ? axis.values : [];
  const xOf = (row) => (!axis ? 0 : categorical ? categories.indexOf(row.axis_values[0]) : parseFloat(row.axis_values[0]));
  const perJob = done.map((r) => ({ x: xOf(r), y: r.angle_of_repose_deg, err: r.angle_of_repose_std_deg, title: `job ${r.job_id}: ${r.angle_of_repose_deg.toFixed(1)}°` }));
  const groups = new Map();
  for (const p of perJob) groups.set(p.x, [...(groups.get(p.x) || []), p.y]);
  const means = [...groups.entries()].sort((a, b) => a[0] - b[0]).map(([x, ys]) => {
    const mean = ys.reduce((a, b) => a + b, 0) / ys.length;
    const sd = ys.length > 1 ? Math.sqrt(ys.reduce((a, y) => a + (y - mean) ** 2, 0) / (ys.length - 1)) : 0;
    return { x, y: mean, err: sd };
  });
  const series = [{ name: 'each job (± sector spread)', cls: 'jobs-series', pointClass: 'job-point', points: perJob, color: '#2f81f7' }];
  if ([...groups.values()].some((ys) => ys.length > 1)) {
    series.push({ name: 'mean ± seed spread', cls: 'mean-series', pointClass: 'mean-point', points: means, line: true, color: '#16324f', radius: 3 });
  }
  if (axis && axis.path.includes('work_of_adhesion')) {
    series.push({ name: 'thesis table 4.2 (EDEM)', cls: 'reference-series', pointClass: 'reference-point', points: THESIS_TABLE_4_2, line: true, dash: '5,4', color: '#9a6700' });
  }
  const svg = document.createElementNS('http://www.w3.org/2000/svg', 'svg');
  svg.id = 'sweep-chart';
  chart(svg, series, { xLabel: axis ? `${shortName(axis.path)} ${categorical ? '' : `(${unitOf(axis.path)})`}` : '', yLabel: 'angle of repose (°)' });
  const rows = sweep.rows.map((r) => h('tr', { 'data-job-id': r.job_id },
    h('td', {}, h('a', { href: `#/job/${r.job_id}` }, r.job_id)), ...r.axis_values.map((v) => h('td', { class: 'num' }, v)),
    h('td', { class: 'num' }, r.seed), h('td', {}, stateBadge(r.state)),
    h('td', { class: 'num' }, r.state === 'SUCCEEDED' ? r.angle_of_repose_deg.toFixed(2) : ''),
    h('td', { class: 'num' }, r.state === 'SUCCEEDED' ? r.angle_of_repose_std_deg.toFixed(2) : ''),
    h('td', { class: 'num' }, r.state === 'SUCCEEDED' ? (r.pile_mass_kg * 1e3).toFixed(4) : ''),
    h('td', { class: 'num' }, r.state === 'SUCCEEDED' ? r.bulk_density_kg_m3.toFixed(0) : '')));
  const table = h('table', { id: 'sweep-table' }, h('thead', {}, h('tr', {}, h('th', {}, 'job'),
    ...(sweep.axes || []).map((a) => h('th', {}, shortName(a.path))), h('th', {}, 'seed'), h('th', {}, 'state'),
    h('th', {}, 'angle (°)'), h('th', {}, 'spread (°)'), h('th', {}, 'pile mass (g)'), h('th', {}, 'bulk density (kg/m³)'))), h('tbody', {}, ...rows));
  view.replaceChildren(h('h1', {}, `Sweep ${id}`),
    h('p', {}, `${done.length} of ${sweep.rows.length} jobs done · `, h('a', { href: `/api/sweeps/${id}.csv`, id: 'sweep-csv', download: `sweep-${id}.csv` }, 'download CSV'),
      ' · ', h('a', { href: `#/?sweep=${id}` }, 'its jobs')),
    h('div', { class: 'card' }, h('h2', {}, 'Angle of repose against the swept parameter'), svg), h('h2', {}, 'Jobs'), table);
  if (done.length < sweep.rows.length) {
    const timer = setTimeout(() => { if (location.hash === `#/sweep/${id}`) route(); }, 2000);
    closers.push(() => clearTimeout(timer));
  }
}

function route() {
  for (const close of closers) close();
  closers = [];
  const [path, query] = (location.hash.slice(1) || '/').split('?');
  const params = new URLSearchParams(query || '');
  let m;
  if ((m = path.match(/^\/job\/(\d+)$/))) jobPage(m[1]);
  else if ((m = path.match(/^\/sweep\/(\d+)$/))) sweepPage(m[1]);
  else jobsPage(params);
}

window.addEventListener('hashchange', route);
// The gateway's facts, fetched once: its mode, the daemon's address and the
// time sections' names.
const serverInfo = api('/api/info');
serverInfo.then((info) => {
  document.getElementById('mode').textContent = info.read_only ? 'read-only' : 'token configured';
  document.getElementById('server').textContent = info.server;
}).catch(() => {});
route();
