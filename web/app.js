// orbitlab dashboard: job list, submit panel, and a live job page. Talks only to the REST
// gateway of the server that serves it (same origin); no build step, no CDN.

import {
  tickLabels, logTickLabels, duration, progressText, niceStep, ticksUpTo, timeUnitForDays, quantile,
} from './plot_format.js';

const TERMINAL = new Set(['SUCCEEDED', 'FAILED', 'CANCELLED']);
const $ = (id) => document.getElementById(id);
const stateName = (s) => String(s || '').replace(/^JOB_STATE_/, '');

// The access token of a server started with --tokens, kept in this browser.
const TOKEN_KEY = 'orbitlab.token';
const accessToken = () => localStorage.getItem(TOKEN_KEY) || '';
// EventSource and download links cannot send headers: they carry the token in the query.
function withToken(url) {
  const token = accessToken();
  return token ? `${url}${url.includes('?') ? '&' : '?'}access_token=${encodeURIComponent(token)}` : url;
}

async function api(path, options = {}) {
  const token = accessToken();
  const response = await fetch(path, {
    ...options,
    headers: {
      'Content-Type': 'application/json',
      ...(token ? { Authorization: `Bearer ${token}` } : {}),
      ...(options.headers || {}),
    },
  });
  const text = await response.text();
  let body = null;
  try { body = text ? JSON.parse(text) : null; } catch { body = { raw: text }; }
  if (response.status === 401) showTokenNeeded(body?.error?.message);
  if (!response.ok) {
    const error = new Error(body?.error?.message || `HTTP ${response.status}`);
    error.status = response.status;
    error.body = body;
    throw error;
  }
  return body;
}

function formatTime(unixMs) {
  const ms = Number(unixMs);
  return ms ? new Date(ms).toLocaleString() : '';
}

function stateBadge(state) {
  const span = document.createElement('span');
  const name = stateName(state);
  span.className = `state ${name}`;
  span.textContent = name;
  return span;
}

// ---------- access ----------
function showTokenNeeded(message) {
  $('token-panel').open = true;
  $('token-error').textContent = message || 'this server needs an access token';
  $('token-error').hidden = false;
  $('token-who').textContent = 'no access';
}

async function refreshWhoami() {
  try {
    const me = await api('/v1/whoami');
    // An operator of a server with tokens sees every tenant's jobs: the list names their tenant.
    seesTenants = Boolean(me.tokens_required && me.admin);
    $('token-error').hidden = true;
    $('token-who').textContent = !me.tokens_required ? 'open server'
      : `${me.tenant || 'anonymous'}${me.admin ? ' (operator)' : ''}`;
    return true;
  } catch {
    return false;
  }
}

async function useToken(token) {
  if (token) localStorage.setItem(TOKEN_KEY, token); else localStorage.removeItem(TOKEN_KEY);
  $('token-input').value = '';
  if (await refreshWhoami()) {
    $('token-panel').open = false;
    loadPresets();
    route();
  }
}

// ---------- server status ----------
async function pollReady() {
  const badge = $('server-status');
  try {
    const r = await api('/readyz');
    badge.textContent = `ready · ${r.busy_workers}/${r.workers} workers busy · ${r.queue_depth} queued`;
    badge.className = 'server-status ok';
  } catch (e) {
    badge.textContent = `server not ready (${e.message})`;
    badge.className = 'server-status bad';
  }
}

// ---------- job list ----------
let nextPageToken = '';
let seesTenants = false;
let listRequests = 0;
// The jobs picked for a comparison (id -> kind), kept across list refreshes and pages.
const comparePicks = new Map();

// What the picks allow: 2 to 4 jobs of one kind.
function showComparePick() {
  const kinds = new Set(comparePicks.values());
  const n = comparePicks.size;
  const ok = n >= 2 && n <= 4 && kinds.size === 1;
  $('compare-button').disabled = !ok;
  $('compare-pick').textContent = n === 0 ? ''
    : kinds.size > 1 ? `${n} picked, of ${kinds.size} kinds: compare jobs of one kind`
      : n > 4 ? `${n} picked: at most 4` : n < 2 ? '1 picked: pick another' : `${n} ${[...kinds][0]} jobs picked`;
}

// How long a job ran (or has run so far): "" before it starts.
function wallTime(job) {
  const started = Number(job.started_unix_ms || 0);
  if (!started) return '';
  const finished = Number(job.finished_unix_ms || 0);
  const seconds = ((finished || Date.now()) - started) / 1000;
  return finished ? duration(seconds) : `${duration(seconds)}…`;
}
async function refreshJobs({ append = false } = {}) {
  const params = new URLSearchParams({ page_size: '50' });
  // Served by the store's indexed columns (state, kind, name prefix), page by page.
  for (const [id, name] of [['state-filter', 'state'], ['kind-filter', 'kind'], ['name-filter', 'name']]) {
    if ($(id).value) params.set(name, $(id).value);
  }
  if (append && nextPageToken) params.set('page_token', nextPageToken);
  let page;
  const asked = ++listRequests;
  try { page = await api(`/v1/jobs?${params}`); } catch { return; }
  if (asked !== listRequests) return;  // a newer list (another filter) was asked for meanwhile
  const tbody = $('job-table').querySelector('tbody');
  if (!append) tbody.replaceChildren();
  for (const job of page.jobs || []) {
    const row = document.createElement('tr');
    row.dataset.jobId = job.id;
    const cells = [job.spec?.name || job.id, job.id, job.kind, 'state', 'progress', formatTime(job.created_unix_ms),
      wallTime(job), String(job.attempt || ''), ...(seesTenants ? [job.tenant || '-'] : [])];
    cells.forEach((value, k) => {
      const td = document.createElement('td');
      if (k === 3) td.append(stateBadge(job.state));
      else if (k === 4) {
        const bar = document.createElement('progress');
        bar.max = 1; bar.value = Number(job.progress || 0);
        td.append(bar);
      } else td.textContent = value ?? '';
      if (k === 1) td.className = 'job-id';
      row.append(td);
    });
    const pick = document.createElement('td');
    const box = document.createElement('input');
    box.type = 'checkbox';
    box.dataset.testid = 'compare-box';
    box.checked = comparePicks.has(job.id);
    box.disabled = stateName(job.state) !== 'SUCCEEDED';
    box.title = box.disabled ? 'only finished jobs are compared' : 'compare this job';
    box.addEventListener('click', (e) => e.stopPropagation());
    box.addEventListener('change', () => {
      if (box.checked) comparePicks.set(job.id, job.kind); else comparePicks.delete(job.id);
      showComparePick();
    });
    pick.append(box);
    row.append(pick);
    row.addEventListener('click', () => { location.hash = `#/jobs/${job.id}`; });
    tbody.append(row);
  }
  nextPageToken = page.next_page_token || '';
  $('more-button').hidden = !nextPageToken;
  document.querySelector('#job-table .tenant-col').hidden = !seesTenants;
}

// ---------- submit panel ----------
let presets = [];
async function loadPresets() {
  const select = $('preset-select');
  try { presets = (await api('/v1/presets')).presets || []; } catch { presets = []; }
  select.replaceChildren(...presets.map((p) => new Option(p.name, p.name)));
  select.append(new Option('(empty)', ''));
  showPreset(select.value);
}

function showPreset(name) {
  const preset = presets.find((p) => p.name === name);
  $('preset-description').textContent = preset?.description || '';
  const spec = preset ? { ...preset.spec } : { duration_s: 3600, sample_interval_s: 60, orbit: {} };
  $('spec-editor').value = JSON.stringify(spec, null, 2);
}

// A refused spec: its field errors once, as a list whose items select the field in the editor;
// the message alone when no field is named.
function showSubmitError(message, fields = []) {
  const box = $('submit-error');
  if (!fields.length) {
    box.replaceChildren(document.createTextNode(message));
    box.hidden = false;
    return;
  }
  const list = document.createElement('ul');
  for (const f of fields) {
    const item = document.createElement('li');
    const path = document.createElement('a');
    path.href = '#';
    path.className = 'field-path';
    path.textContent = f.path;
    path.addEventListener('click', (e) => { e.preventDefault(); selectField(f.path); });
    item.append(path, document.createTextNode(`: ${f.message}`));
    list.append(item);
  }
  box.replaceChildren(document.createTextNode(`The spec has ${fields.length} error${fields.length > 1 ? 's' : ''}:`), list);
  box.hidden = false;
}

// Selects the key of a field path ("orbit.drag.ap_history[2]") in the spec editor.
function selectField(path) {
  const editor = $('spec-editor');
  const text = editor.value;
  let at = 0;
  let found = -1;
  let key = '';
  for (const segment of path.split('.')) {
    key = `"${segment.replace(/\[\d+\]$/, '')}"`;
    const next = text.indexOf(key, at);
    if (next < 0) break;
    found = next;
    at = next + key.length;
  }
  editor.focus();
  if (found >= 0) editor.setSelectionRange(found, found + key.length);
}

function openSpecFile(file) {
  file.text().then((text) => {
    $('submit-error').hidden = true;
    try { JSON.parse(text); } catch (e) {
      showSubmitError(`${file.name} is not valid JSON: ${e.message}`);
      return;
    }
    $('spec-editor').value = text;
    $('preset-select').value = '';
    $('preset-description').textContent = `from ${file.name}`;
  });
}

// A new job from a finished (or any) job's spec: the editor gets it, the user changes and submits.
function editAndResubmit(job) {
  location.hash = '#/';
  $('spec-editor').value = JSON.stringify(job.spec, null, 2);
  $('preset-select').value = '';
  $('preset-description').textContent = `edited from job ${job.id} (${job.spec?.name || 'no name'})`;
  $('submit-error').hidden = true;
  $('spec-editor').focus();
}

async function deleteJob(id) {
  try {
    await api(`/v1/jobs/${id}`, { method: 'DELETE' });
    closeStream();
    view.id = null;  // the list keeps the note below
    location.hash = '#/';
    $('list-note').textContent = `Deleted job ${id} and its result.`;
    $('list-note').hidden = false;
  } catch (e) {
    $('delete-confirm').hidden = true;
    $('job-error').textContent = e.message;
    $('job-error').hidden = false;
  }
}

async function submitJob() {
  $('submit-error').hidden = true;
  let spec;
  try { spec = JSON.parse($('spec-editor').value); } catch (e) {
    showSubmitError(`The spec is not valid JSON: ${e.message}`);
    return;
  }
  try {
    const job = await api('/v1/jobs', { method: 'POST', body: JSON.stringify(spec) });
    location.hash = `#/jobs/${job.id}`;
  } catch (e) {
    const retry = e.status === 429 ? ' The queue is full; try again in a moment.' : '';
    showSubmitError(e.message + retry, e.body?.error?.fields || []);
  }
}

// ---------- job page ----------
const DEFAULT_PLOTS = ['altitude', 'mean_semi_major_axis', 'eccentricity', 'raan', 'inclination', 'energy_drift'];
// Attitude jobs: the figures panel shows the angles, rates and wheel momentum; the generic plots
// start with what the figures do not.
const ATTITUDE_PLOTS = ['h_norm', 'm1', 'm2', 'm3'];
// Seed 000's figures: a row per phase variable, as the paper draws them; for laws (17) and (19)
// the left column is the transient (4 h in figs 9-11, 7 h in figs 12-14) and the right the whole
// run, while figs 1-8 show the whole run only. The passive mode has no wheels: no momentum figure.
const FIGURES = [
  { title: 'attitude angles', names: ['gamma', 'delta', 'beta'], symbols: ['γ', 'δ', 'β'], unit: 'deg' },
  { title: 'angular velocity', names: ['omega1', 'omega2', 'omega3'], symbols: ['ω1', 'ω2', 'ω3'], unit: 'deg/s' },
  { title: 'gyrostatic momentum', names: ['h1', 'h2', 'h3'], symbols: ['h1', 'h2', 'h3'], unit: 'N m s' },
];
const PAPER_FIGURES = {  // law -> first figure number, transient window [h]
  LAW_PASSIVE: { first: 1, transientH: 0 },
  LAW_11: { first: 3, transientH: 0 },
  LAW_15: { first: 6, transientH: 0 },
  LAW_17: { first: 9, transientH: 4 },
  LAW_19: { first: 12, transientH: 7 },
};
const view = {
  id: null, source: null, columns: [], t: [], series: [], charts: new Map(), selected: new Set(), redraw: 0,
  figures: [], attitude: null, followLive: true, spec: null, transientH: 0,
  abscissa: null,  // what t holds when not time (a scan's theta0, a table's x0)
  region: null,    // inspection jobs: the allowed region (1.6) once the summary is known
  units: { total: 0, done: new Set() },  // a campaign's units: how many, which are in
  logScale: new Set(),  // columns the user plots on a log scale
};

// The x axis of a job's plots: time in hours, or the result's abscissa.
const xLabel = () => (view.abscissa ? `${view.abscissa.name} [${view.abscissa.unit}]` : 't [h]');

function resetSeries() {
  view.t = [];
  view.series = view.columns.map(() => []);
}

function closeStream() {
  if (view.source) view.source.close();
  view.source = null;
}

function renderJobHeader(job) {
  const state = stateName(job.state);
  view.job = job;
  view.spec = job.spec || view.spec;
  $('job-title').textContent = job.spec?.name || job.id;
  $('job-title').title = job.id;
  const badge = $('job-state');
  badge.textContent = state;
  badge.hidden = false;
  badge.className = `state ${state}`;
  badge.dataset.job = job.id;
  $('job-progress').value = Number(job.progress || 0);
  $('job-eta').textContent = progressText(job, Date.now());
  renderUnits(job);
  $('cancel-button').hidden = TERMINAL.has(state);
  $('delete-button').hidden = !TERMINAL.has(state) || !$('delete-confirm').hidden;
  const specText = JSON.stringify(job.spec, null, 2);
  $('download-spec').href = `data:application/json;charset=utf-8,${encodeURIComponent(specText)}`;
  $('download-spec').download = `${job.id}-spec.json`;
  const err = $('job-error');
  err.textContent = job.error || '';
  err.hidden = !job.error;
  $('job-spec').textContent = specText;
  // A failed or cancelled run's partial result is served like a finished one (Result.partial).
  const done = state === 'SUCCEEDED' || view.partialOf === job.id;
  // The server says which formats the result offers (Job.result_formats); nothing is guessed here.
  const offered = new Set(job.result_formats || []);
  for (const [id, format] of [['download-csv', 'csv'], ['download-json', 'json'], ['download-oem', 'oem'], ['download-aem', 'aem'],
                             ['download-czml', 'czml'], ['download-summary-csv', 'summary_csv']]) {
    const link = $(id);
    link.hidden = !done || !offered.has(format);
    link.href = withToken(`/v1/jobs/${job.id}/result?format=${format}`);
    link.download = format === 'summary_csv' ? `${job.id}-summary.csv` : `${job.id}.${format}`;
  }
  $('globe-panel').hidden = !done || !offered.has('czml');
}

// The globe (CesiumJS, ~6 MB: loaded only on request) from the job's CZML export.
async function showGlobe() {
  const id = view.id;
  const note = $('globe-note');
  const holder = $('globe');
  $('globe-button').disabled = true;
  note.textContent = 'loading CesiumJS and the CZML…';
  try {
    const [{ GlobeView }, czml] = await Promise.all([import('./globe_view.js'), api(`/v1/jobs/${id}/result?format=czml`)]);
    if (view.id !== id) return;
    holder.hidden = false;
    view.globe = view.globe || new GlobeView(holder);
    await view.globe.show(czml);
    note.textContent = 'drag to turn, scroll to zoom; the time slider moves the craft';
  } catch (e) {
    note.textContent = `globe unavailable: ${e.message}`;
    $('globe-button').disabled = false;
  }
}

function buildPlotControls() {
  const box = $('plot-controls');
  box.replaceChildren();
  view.columns.forEach((c, k) => {
    const label = document.createElement('label');
    const check = document.createElement('input');
    check.type = 'checkbox';
    check.checked = view.selected.has(k);
    check.addEventListener('change', () => {
      if (check.checked) view.selected.add(k); else view.selected.delete(k);
      buildCharts();
    });
    label.append(check, `${c.name} [${c.unit}]`);
    box.append(label);
  });
}

// While a time-based job runs, its plots span the whole duration, so the x-axis does not rescale
// with every batch; afterwards (and for results by abscissa) the data's own range.
function xRange(u, min, max) {
  const running = view.job && !TERMINAL.has(stateName(view.job.state));
  const hours = Number(view.spec?.duration_s) / 3600;
  return running && !view.abscissa && hours > 0 ? [0, hours] : [min, max];
}

// The scales and axes every plot shares: readable ticks at any magnitude, a label with its unit
// on both axes; a log y scale when asked (or for a perturbation sweep, whose values span decades).
function plotAxes(yLabel, log, { xSize = 50, ySize = 80, range = xRange } = {}) {
  return {
    scales: { x: { time: false, range }, ...(log ? { y: { distr: 3 } } : {}) },
    axes: [{ label: xLabel(), stroke: '#8a99a8', grid: { stroke: '#2a3440' }, size: xSize, values: (u, splits) => tickLabels(splits) },
           { label: yLabel, stroke: '#8a99a8', grid: { stroke: '#2a3440' }, size: ySize,
             values: (u, splits) => (log ? logTickLabels(splits) : tickLabels(splits)) }],
  };
}

// A plot's picture with its title, as PNG.
function exportPng(holder, chart, name) {
  const plot = chart.ctx.canvas;
  const title = chart.root.querySelector('.u-title')?.textContent || name;
  const out = document.createElement('canvas');
  out.width = plot.width;
  out.height = plot.height + 28;
  const ctx = out.getContext('2d');
  ctx.fillStyle = '#0c1116';
  ctx.fillRect(0, 0, out.width, out.height);
  ctx.fillStyle = '#e6edf3';
  ctx.font = '16px sans-serif';
  ctx.fillText(title, 8, 20);
  ctx.drawImage(plot, 0, 28);
  out.toBlob((blob) => {
    const link = document.createElement('a');
    link.href = URL.createObjectURL(blob);
    link.download = `${view.id}-${name}.png`;
    link.click();
    setTimeout(() => URL.revokeObjectURL(link.href), 10000);
  }, 'image/png');
}

// An SVG element with attributes (and text).
const SVG_NS = 'http://www.w3.org/2000/svg';
function svg(name, attrs = {}, text = '') {
  const el = document.createElementNS(SVG_NS, name);
  for (const [k, v] of Object.entries(attrs)) el.setAttribute(k, String(v));
  if (text) el.textContent = text;
  return el;
}

// A plot as SVG, drawn again from its data and scales (uPlot draws on a canvas): the visible
// series as paths, round ticks with the dashboard's labels, the axis labels and the title.
function chartSvg(chart, title, xName, yName) {
  const ratio = window.devicePixelRatio || 1;
  const head = 26;
  const area = { left: chart.bbox.left / ratio, top: chart.bbox.top / ratio + head,
    width: chart.bbox.width / ratio, height: chart.bbox.height / ratio };
  const w = Math.round(area.left + area.width + 20), h = Math.round(area.top + area.height + 46);
  const root = svg('svg', { xmlns: SVG_NS, width: w, height: h, viewBox: `0 0 ${w} ${h}` });
  root.append(svg('rect', { x: 0, y: 0, width: w, height: h, fill: '#0c1116' }));
  root.append(svg('text', { x: w / 2, y: 18, 'text-anchor': 'middle', fill: '#e6edf3', 'font-size': 15,
    'font-family': 'sans-serif' }, title));
  const grid = svg('g', { stroke: '#2a3440', 'stroke-width': 1 });
  const labels = svg('g', { fill: '#8a99a8', 'font-size': 11, 'font-family': 'sans-serif' });
  const ticksOf = (key) => {
    const { min, max, distr } = chart.scales[key];
    if (!(max > min)) return [];
    if (distr === 3) {
      const out = [];
      for (let e = Math.ceil(Math.log10(min)); e <= Math.floor(Math.log10(max)); e++) out.push(10 ** e);
      return out;
    }
    const step = niceStep(max - min, key === 'x' ? 8 : 5);
    const out = [];
    for (let v = Math.ceil(min / step) * step; v <= max + step * 1e-9; v += step) out.push(Number(v.toPrecision(12)));
    return out;
  };
  const xs = ticksOf('x');
  tickLabels(xs).forEach((text, k) => {
    const x = area.left + chart.valToPos(xs[k], 'x');
    grid.append(svg('line', { x1: x, x2: x, y1: area.top, y2: area.top + area.height }));
    labels.append(svg('text', { x, y: area.top + area.height + 14, 'text-anchor': 'middle' }, text));
  });
  const ys = ticksOf('y');
  (chart.scales.y.distr === 3 ? logTickLabels(ys) : tickLabels(ys)).forEach((text, k) => {
    const y = area.top + chart.valToPos(ys[k], 'y');
    grid.append(svg('line', { x1: area.left, x2: area.left + area.width, y1: y, y2: y }));
    labels.append(svg('text', { x: area.left - 6, y: y + 4, 'text-anchor': 'end' }, text));
  });
  labels.append(svg('text', { x: area.left + area.width / 2, y: h - 10, 'text-anchor': 'middle' }, xName));
  labels.append(svg('text', { x: 14, y: area.top + area.height / 2, 'text-anchor': 'middle',
    transform: `rotate(-90 14 ${area.top + area.height / 2})` }, yName));
  root.append(grid, labels);
  const clip = svg('clipPath', { id: 'plot-area' });
  clip.append(svg('rect', { x: area.left, y: area.top, width: area.width, height: area.height }));
  root.append(clip);
  const [xData, ...series] = chart.data;
  series.forEach((ys, j) => {
    const s = chart.series[j + 1];
    if (!s.show) return;
    let d = '';
    let pen = 'M';
    for (let i = 0; i < xData.length; i++) {
      const v = ys[i];
      if (v == null || !Number.isFinite(v)) { if (!s.spanGaps) pen = 'M'; continue; }
      d += `${pen}${(area.left + chart.valToPos(xData[i], 'x')).toFixed(2)} ${(area.top + chart.valToPos(v, 'y')).toFixed(2)} `;
      pen = 'L';
    }
    const stroke = typeof s.stroke === 'function' ? s.stroke(chart, j + 1) : s.stroke;
    root.append(svg('path', { d: d.trim(), fill: 'none', stroke, 'stroke-width': s.width || 1.5, 'clip-path': 'url(#plot-area)',
      ...(s.dash?.length ? { 'stroke-dasharray': s.dash.join(' ') } : {}) }));
  });
  return root;
}

function downloadSvg(root, fileName) {
  const blob = new Blob([`<?xml version="1.0" encoding="UTF-8"?>\n${new XMLSerializer().serializeToString(root)}`],
    { type: 'image/svg+xml' });
  const link = document.createElement('a');
  link.href = URL.createObjectURL(blob);
  link.download = fileName;
  link.click();
  setTimeout(() => URL.revokeObjectURL(link.href), 10000);
}

// Above each plot: a log toggle (only where every value is positive) and the PNG export.
function plotTools(holder, k, name, chartOf) {
  const tools = document.createElement('div');
  tools.className = 'plot-tools';
  const log = document.createElement('label');
  const box = document.createElement('input');
  box.type = 'checkbox';
  box.dataset.testid = 'plot-log';
  box.checked = view.logScale.has(k);
  box.addEventListener('change', () => {
    const values = view.series[k] || [];
    if (box.checked && !(values.length && values.every((v) => v > 0))) {
      box.checked = false;
      log.title = 'a log scale needs every value positive';
      return;
    }
    if (box.checked) view.logScale.add(k); else view.logScale.delete(k);
    buildCharts();
  });
  log.append(box, ' log');
  const png = document.createElement('button');
  png.type = 'button';
  png.textContent = 'PNG';
  png.dataset.testid = 'plot-png';
  png.addEventListener('click', () => exportPng(holder, chartOf(), name));
  const asSvg = document.createElement('button');
  asSvg.type = 'button';
  asSvg.textContent = 'SVG';
  asSvg.dataset.testid = 'plot-svg';
  asSvg.addEventListener('click', () => {
    const chart = chartOf();
    const column = view.columns[k];
    downloadSvg(chartSvg(chart, chart.root.querySelector('.u-title')?.textContent || name, xLabel(),
      `${column.name} [${column.unit}]`), `${view.id}-${name}.svg`);
  });
  tools.append(log, png, asSvg);
  holder.append(tools);
}

function buildCharts() {
  const plots = $('plots');
  plots.replaceChildren();
  view.charts.clear();
  const width = Math.max(420, Math.floor((plots.clientWidth || 960) / 2) - 24);
  for (const k of [...view.selected].sort((a, b) => a - b)) {
    const column = view.columns[k];
    const holder = document.createElement('div');
    holder.className = 'plot';
    holder.dataset.column = column.name;
    plots.append(holder);
    const extras = chartExtras(column.name);
    const title = familyOf(column.name)?.title
      ?? (view.abscissa?.name === 'theta0' && column.name.startsWith('rho_max_') ? 'rho*max (solid), rho*min (dashed)' : column.name);
    // Accelerations and t* of a perturbation sweep span decades: log scale from the start.
    const log = view.abscissa?.name === 'altitude' || view.logScale.has(k);
    holder.dataset.log = String(log);
    plotTools(holder, k, column.name, () => view.charts.get(k)?.chart);
    const options = {
      title: `${title} [${column.unit}]`,
      width, height: 240,
      ...plotAxes(`${column.name} [${column.unit}]`, log),
      series: [{ label: xLabel() }, { label: column.name, stroke: '#4ea1ff', width: 1.5 },
               ...extras.map((e) => ({ label: e.label, stroke: e.stroke, width: 1.2, dash: e.dash }))],
      legend: { show: true },
      hooks: { setScale: [(u, key) => { if (key === 'x') holder.dataset.xMax = String(u.scales.x.max); }] },
    };
    view.charts.set(k, { chart: new uPlot(options, chartData(k, extras), holder), extras });
  }
}

// Series drawn with a column: the threshold of (1.5) with a deformation, the with-Moon t* with
// the t* of a scan.
const PALETTE = ['#4ea1ff', '#f0b429', '#3fb950', '#f85149', '#d2a8ff', '#56d4dd', '#ff9bce', '#a5d6ff', '#e3b341', '#7ee787'];

// The cases of a continuous-control (chapter 4) or impulse-maintenance (chapter 3) job: the
// result says them (Column.group / quantity). Results stored before it did fall back to the
// spec's case labels, their columns and metrics ending in _<label>.
const campaignOf = () => view.spec?.inspection?.continuous_control || view.spec?.inspection?.impulse_maintenance;
const caseKinds = () => !!campaignOf();
const controlLabels = () => {
  if (!caseKinds()) return [];
  const grouped = [...new Set(view.columns.map((c) => c.group).filter(Boolean))];
  if (grouped.length) return grouped;
  return (campaignOf()?.cases || []).map((c) => c.label).filter(Boolean);
};
// A column's or metric's case and quantity: as the result says, else decoded from its name.
const caseOf = (item, labels) => {
  if (item.group) return labels.includes(item.group) ? { label: item.group, base: item.quantity } : null;
  const label = labels.find((l) => item.name.endsWith(`_${l}`));
  return label ? { label, base: item.name.slice(0, -(label.length + 1)) } : null;
};

// Columns drawn together on one chart, carried by the family's first column: a perturbation
// sweep's accelerations and t* (figs 2.12, 2.13), or one quantity of every control case (LQR
// against SDRE side by side). null: the column has its own chart.
function familyOf(name) {
  const names = view.columns.map((c) => c.name);
  const sweep = view.abscissa?.name === 'altitude' && (name.match(/^(accel|t_star)_/) || [])[1];
  if (sweep) {
    return { title: sweep === 'accel' ? 'mean differential acceleration' : 't* of each disturbance alone',
      members: names.filter((n) => n.startsWith(`${sweep}_`)) };
  }
  const labels = controlLabels();
  const own = labels.length > 1 && caseOf(view.columns.find((c) => c.name === name) || { name }, labels);
  if (own) {
    const members = view.columns.filter((c) => caseOf(c, labels)?.base === own.base).map((c) => c.name);
    return { title: `${own.base}: ${labels.join(' / ')}`, members };
  }
  return null;
}

function chartExtras(name) {
  const names = view.columns.map((c) => c.name);
  const palette = PALETTE;
  const family = familyOf(name);
  if (family) {
    return family.members.filter((n) => n !== name)
      .map((n, j) => ({ label: n, stroke: palette[(j + 1) % palette.length], values: () => view.series[names.indexOf(n)] }));
  }
  // A size scan (figs 2.8-2.11): rho*max solid and rho*min dashed, one colour per start.
  if (view.abscissa?.name === 'theta0' && name.startsWith('rho_max_')) {
    const starts = names.filter((n) => n.startsWith('rho_max_')).map((n) => n.slice('rho_max'.length));
    return starts.flatMap((l, j) => [
      ...(j === 0 ? [] : [{ label: `rho_max${l}`, stroke: palette[j % palette.length], values: () => view.series[names.indexOf(`rho_max${l}`)] }]),
      { label: `rho_min${l}`, stroke: palette[j % palette.length], dash: [6, 4], values: () => view.series[names.indexOf(`rho_min${l}`)] },
    ]);
  }
  if (name === 'deformation') {
    const threshold = Number(view.spec?.inspection?.flight?.threshold ?? 0.05) || 0.05;
    return [{ label: `threshold ${threshold}`, stroke: '#f85149', dash: [6, 4], values: () => view.t.map(() => threshold) }];
  }
  if (name === 't_star' && names.includes('t_star_moon')) {
    const k = names.indexOf('t_star_moon');
    return [{ label: 't_star with the Moon', stroke: '#f0b429', values: () => view.series[k] }];
  }
  return [];
}

function chartData(k, extras) {
  return [view.t, view.series[k], ...extras.map((e) => e.values())];
}

// Natural Earth's land outlines (world-atlas, TopoJSON), fetched once: rings of [lon, lat] deg.
let coastlines = null;
function loadCoastlines() {
  if (!coastlines) {
    coastlines = fetch('vendor/land-110m.json')
      .then((r) => (r.ok ? r.json() : Promise.reject(new Error(`HTTP ${r.status}`))))
      .then((topology) => topojson.feature(topology, topology.objects.land).features
        .flatMap((f) => (f.geometry.type === 'Polygon' ? [f.geometry.coordinates] : f.geometry.coordinates))
        .flat())
      .catch(() => []);
  }
  return coastlines;
}

// A polyline of [lon, lat] that breaks where it wraps around the date line.
function strokeLonLat(ctx, points, x, y) {
  ctx.beginPath();
  points.forEach(([lon, lat], k) => {
    const jump = k > 0 && Math.abs(lon - points[k - 1][0]) > 180;
    if (k === 0 || jump) ctx.moveTo(x(lon), y(lat)); else ctx.lineTo(x(lon), y(lat));
  });
  ctx.stroke();
}

// Equirectangular map: longitude -180..180 to x, latitude 90..-90 to y, coastlines, a 30 deg
// grid, the track and a start and an end marker.
function drawGroundTrack() {
  const names = view.columns.map((c) => c.name);
  const lat = view.series[names.indexOf('latitude')];
  const lon = view.series[names.indexOf('longitude')];
  const panel = $('ground-panel');
  if (!lat || !lon) { panel.hidden = true; return; }
  panel.hidden = false;
  const canvas = $('ground-track');
  // The map fills the panel's width at the screen's resolution (2:1, as the projection is).
  const scale = window.devicePixelRatio || 1;
  const cssWidth = Math.max(300, Math.round(canvas.clientWidth || 900));
  if (canvas.width !== Math.round(cssWidth * scale)) {
    canvas.width = Math.round(cssWidth * scale);
    canvas.height = Math.round((cssWidth / 2) * scale);
  }
  const ctx = canvas.getContext('2d');
  ctx.setTransform(scale, 0, 0, scale, 0, 0);
  const w = cssWidth, h = cssWidth / 2;
  const x = (deg) => ((deg + 180) / 360) * w;
  const y = (deg) => ((90 - deg) / 180) * h;
  ctx.clearRect(0, 0, w, h);
  ctx.strokeStyle = '#2a3440';
  ctx.lineWidth = 1;
  ctx.fillStyle = '#8a99a8';
  ctx.font = '11px sans-serif';
  for (let g = -180; g <= 180; g += 30) {
    ctx.beginPath(); ctx.moveTo(x(g), 0); ctx.lineTo(x(g), h); ctx.stroke();
    if (g > -180 && g < 180) ctx.fillText(`${g}°`, x(g) + 2, h - 4);
  }
  for (let g = -90; g <= 90; g += 30) {
    ctx.beginPath(); ctx.moveTo(0, y(g)); ctx.lineTo(w, y(g)); ctx.stroke();
    if (g > -90 && g < 90) ctx.fillText(`${g}°`, 2, y(g) - 2);
  }
  if (Array.isArray(view.coastlines)) {
    ctx.strokeStyle = '#5d6b5a';
    ctx.lineWidth = 1;
    for (const ring of view.coastlines) strokeLonLat(ctx, ring, x, y);
    canvas.dataset.coastlines = String(view.coastlines.length);
  } else {
    loadCoastlines().then((rings) => { view.coastlines = rings; drawGroundTrack(); });
  }
  ctx.strokeStyle = '#4ea1ff';
  ctx.lineWidth = 1.5;
  strokeLonLat(ctx, Array.from(lat, (v, k) => [lon[k], v]), x, y);
  const marker = (k, colour, text) => {
    ctx.fillStyle = colour;
    ctx.beginPath(); ctx.arc(x(lon[k]), y(lat[k]), 4, 0, 2 * Math.PI); ctx.fill();
    ctx.font = '11px sans-serif';
    ctx.fillText(text, x(lon[k]) + 6, y(lat[k]) - 6);
  };
  if (lat.length) {
    marker(0, '#3ddc84', 'start');
    marker(lat.length - 1, '#f0b429', TERMINAL.has(stateName(view.job?.state)) ? 'end' : 'now');
  }
  canvas.dataset.points = String(lat.length);
}

// Index one past the last sample within the transient window (t is in hours, increasing).
function transientEnd() {
  let lo = 0, hi = view.t.length;
  while (lo < hi) {
    const mid = (lo + hi) >> 1;
    if (view.t[mid] <= view.transientH) lo = mid + 1; else hi = mid;
  }
  return lo;
}

function buildFigures() {
  const names = view.columns.map((c) => c.name);
  const box = $('figures');
  box.replaceChildren();
  view.figures = [];
  const law = view.spec?.attitude?.law || 'LAW_PASSIVE';
  const paper = PAPER_FIGURES[law] || PAPER_FIGURES.LAW_PASSIVE;
  view.transientH = paper.transientH;
  const present = FIGURES.filter((f) => f.names.every((n) => names.includes(n)) &&
    !(law === 'LAW_PASSIVE' && f.names[0] === 'h1'));
  $('figures-panel').hidden = present.length === 0;
  if (!present.length) return;
  const windows = view.transientH > 0 ? [true, false] : [false];
  box.style.gridTemplateColumns = `repeat(${windows.length}, minmax(320px, 1fr))`;
  const width = Math.max(320, Math.floor((box.clientWidth || 900) / windows.length) - 16);
  present.forEach((figure, f) => {
    const heading = document.createElement('h4');
    heading.className = 'figure-heading';
    heading.textContent = `Fig. ${paper.first + f} of the paper: ${figure.title} [${figure.unit}]` +
      (view.transientH > 0 ? ` — left the first ${view.transientH} h, right the whole run` : '');
    box.append(heading);
    figure.names.forEach((name, j) => {
      const k = names.indexOf(name);
      for (const transient of windows) {
        const holder = document.createElement('div');
        holder.className = 'plot';
        holder.dataset.figure = name;
        holder.dataset.window = transient ? 'transient' : 'whole';
        box.append(holder);
        const chart = new uPlot({
          width, height: 170,
          ...plotAxes(`${figure.symbols[j]} [${figure.unit}]`, false,
            { xSize: 40, ySize: 80, range: transient ? () => [0, view.transientH] : xRange }),
          series: [{ label: 't [h]' }, { label: `${figure.symbols[j]} [${figure.unit}]`, stroke: '#4ea1ff', width: 1.2 }],
          legend: { show: true },
        }, [[], []], holder);
        view.figures.push({ chart, k, transient, holder });
      }
    });
  });
  startAttitudeView();
}

function redrawFigures() {
  const end = transientEnd();
  for (const f of view.figures) {
    const n = f.transient ? end : view.t.length;
    if (f.transient && f.drawn === n) continue;  // the window is full: nothing changes
    f.drawn = n;
    f.chart.setData([view.t.slice(0, n), view.series[f.k].slice(0, n)]);
    f.holder.dataset.points = String(n);
  }
}

// The 3D body-axes view (three.js, loaded only for attitude jobs).
async function startAttitudeView() {
  const canvas = $('attitude-canvas');
  if (view.attitude) { showAttitudeSample(); return; }
  try {
    const { AttitudeView } = await import('./attitude_view.js');
    view.attitude = view.attitude || new AttitudeView(canvas);
    canvas.dataset.ready = 'true';
  } catch (e) {
    $('attitude-readout').textContent = `3D view unavailable: ${e.message}`;
    return;
  }
  showAttitudeSample();
}

function showAttitudeSample() {
  const slider = $('attitude-time');
  const n = view.t.length;
  slider.max = String(Math.max(0, n - 1));
  if (view.followLive) slider.value = slider.max;
  if (!view.attitude || n === 0) return;
  const names = view.columns.map((c) => c.name);
  const k = Math.min(Number(slider.value), n - 1);
  const deg = ['gamma', 'delta', 'beta'].map((name) => view.series[names.indexOf(name)][k]);
  const scale = Number($('attitude-scale').value);
  const rad = deg.map((d) => (d ?? 0) * scale * Math.PI / 180);
  view.attitude.setAngles(rad[0], rad[1], rad[2]);
  const canvas = $('attitude-canvas');
  const text = deg.map((d) => (Math.abs(d) < 5e-5 ? 0 : d).toFixed(4));  // no "-0.0000"
  canvas.dataset.sample = String(k);
  canvas.dataset.angles = text.join(',');
  $('attitude-readout').textContent =
    `t = ${view.t[k].toFixed(3)} h · γ = ${text[0]}°, δ = ${text[1]}°, β = ${text[2]}°` +
    (scale !== 1 ? ` (drawn ×${scale})` : '') + (view.followLive ? ' · live' : '');
}

// Seed 001: the inspector's trajectory in the target's orbital frame, y (along-track) to the
// right, x (radial) up, equal scales; the target at the origin, the start and the current
// position marked, and the allowed region (1.6) once the summary gives the nominal sizes.
function drawOsk() {
  const names = view.columns.map((c) => c.name);
  const panel = $('osk-panel');
  // One trajectory (x, y) or a design family (x_<member>, y_<member> for each member).
  const members = names.includes('x') ? [''] : names.filter((n) => n.startsWith('x_') && names.includes(`y${n.slice(1)}`))
    .map((n) => n.slice(1)).filter((m) => !/^_(dot|nominal)(_|$)/.test(m));
  const xs = view.series[names.indexOf(`x${members[0] ?? ''}`)], ys = view.series[names.indexOf(`y${members[0] ?? ''}`)];
  if (!view.spec?.inspection || view.abscissa || !xs || !ys) { panel.hidden = true; return; }
  panel.hidden = false;
  const canvas = $('osk-view');
  const ctx = canvas.getContext('2d');
  const w = canvas.width, h = canvas.height;
  let extent = 1;
  for (const m of members) {
    const mx = view.series[names.indexOf(`x${m}`)], my = view.series[names.indexOf(`y${m}`)];
    for (let k = 0; k < mx.length; k++) extent = Math.max(extent, Math.abs(mx[k] ?? 0), Math.abs(my[k] ?? 0));
  }
  // While the job runs, the region (1.6) follows the nominal trajectory streamed beside the
  // flight (its extremes are rho*min, rho*max after one revolution); the summary confirms it.
  const xn0 = view.series[names.indexOf('x_nominal')], yn0 = view.series[names.indexOf('y_nominal')];
  const zn0 = view.series[names.indexOf('z_nominal')];
  if (!view.regionFromSummary && xn0?.length) {
    let lo = Infinity, hi = 0;
    for (let k = 0; k < xn0.length; k++) {
      const d = Math.hypot(xn0[k] ?? 0, yn0[k] ?? 0, zn0?.[k] ?? 0);
      lo = Math.min(lo, d);
      hi = Math.max(hi, d);
    }
    view.region = { min: 0.8 * lo, max: 1.2 * hi };
  }
  if (view.region) extent = Math.max(extent, view.region.max);
  const scale = (0.45 * Math.min(w, h)) / extent;  // pixels per metre
  const px = (y) => w / 2 + y * scale, py = (x) => h / 2 - x * scale;
  ctx.clearRect(0, 0, w, h);
  ctx.strokeStyle = '#2a3440';
  ctx.lineWidth = 1;
  ctx.beginPath(); ctx.moveTo(0, h / 2); ctx.lineTo(w, h / 2); ctx.moveTo(w / 2, 0); ctx.lineTo(w / 2, h); ctx.stroke();
  ctx.fillStyle = '#8a99a8';
  ctx.font = '12px sans-serif';
  ctx.fillText('y, along-track →', w - 120, h / 2 - 6);
  ctx.fillText('↑ x, radial', w / 2 + 6, 14);
  ctx.fillText(`${(extent / 1000).toFixed(1)} km`, px(extent) - 40, h / 2 + 16);
  if (view.region) {
    ctx.setLineDash([6, 4]);
    ctx.strokeStyle = '#d29922';
    for (const radius of [view.region.min, view.region.max]) {
      ctx.beginPath(); ctx.arc(w / 2, h / 2, radius * scale, 0, 2 * Math.PI); ctx.stroke();
    }
    ctx.setLineDash([]);
  }
  const path = (a, b, colour, width) => {
    ctx.strokeStyle = colour;
    ctx.lineWidth = width;
    ctx.beginPath();
    for (let k = 0; k < a.length; k++) {
      if (k === 0) ctx.moveTo(px(b[k]), py(a[k])); else ctx.lineTo(px(b[k]), py(a[k]));
    }
    ctx.stroke();
  };
  const xn = view.series[names.indexOf('x_nominal')], yn = view.series[names.indexOf('y_nominal')];
  if (xn && yn) path(xn, yn, '#8a99a8', 1);  // the nominal (1.1) beside the perturbed flight
  const palette = ['#4ea1ff', '#f0b429', '#3fb950', '#f85149', '#d2a8ff', '#56d4dd', '#ff9bce', '#a5d6ff', '#e3b341', '#7ee787'];
  const legend = [];
  // Chapter 3: a ring where the ΔV used grows (the first sample after an impulse), with its ΔV.
  let impulses = 0;
  const markImpulses = (m, colour) => {
    const used = view.series[names.indexOf(`delta_v_used${m}`)];
    const mx = view.series[names.indexOf(`x${m}`)], my = view.series[names.indexOf(`y${m}`)];
    if (!used) return 0;
    let count = 0;
    for (let k = 1; k < used.length; k++) {
      if (used[k] == null || used[k - 1] == null || !(used[k] > used[k - 1] + 1e-9)) continue;
      ctx.strokeStyle = '#f85149';
      ctx.lineWidth = 1.5;
      ctx.beginPath(); ctx.arc(px(my[k]), py(mx[k]), 5, 0, 2 * Math.PI); ctx.stroke();
      ctx.fillStyle = colour;
      ctx.fillText(`${(used[k] - used[k - 1]).toFixed(2)} m/s`, px(my[k]) + 7, py(mx[k]) - 7);
      count++;
    }
    return count;
  };
  members.forEach((m, j) => {
    const colour = palette[j % palette.length];
    const xm = view.series[names.indexOf(`x_nominal${m}`)], ym = view.series[names.indexOf(`y_nominal${m}`)];
    if (m && xm && ym) path(xm, ym, '#8a99a8', 1);  // each control case's own nominal
    path(view.series[names.indexOf(`x${m}`)], view.series[names.indexOf(`y${m}`)], colour, 1.2);
    if (m) legend.push([m.slice(1), colour]);
    impulses += markImpulses(m, colour);
  });
  legend.forEach(([label, colour], j) => {
    ctx.fillStyle = colour;
    ctx.fillText(label, 8, 32 + 14 * j);
  });
  const dot = (x, y, colour) => { ctx.fillStyle = colour; ctx.beginPath(); ctx.arc(px(y), py(x), 4, 0, 2 * Math.PI); ctx.fill(); };
  ctx.strokeStyle = '#dce3ea';
  ctx.beginPath(); ctx.moveTo(w / 2 - 6, h / 2); ctx.lineTo(w / 2 + 6, h / 2); ctx.moveTo(w / 2, h / 2 - 6); ctx.lineTo(w / 2, h / 2 + 6); ctx.stroke();
  if (xs.length) {
    dot(xs[0], ys[0], '#3fb950');
    dot(xs[xs.length - 1], ys[ys.length - 1], '#f0b429');
  }
  canvas.dataset.points = String(xs.length);
  canvas.dataset.members = String(members.length);
  canvas.dataset.impulses = String(impulses);
  canvas.dataset.region = view.region ? `${view.region.min.toFixed(0)},${view.region.max.toFixed(0)}` : '';
}

// A plot frame as SVG: axes from 0 to xMax and yMax with round ticks, labels with units.
function svgFrame(xMax, yMax, xStep, yStep, xLabel, yLabel, yTicks = null) {
  const w = 640, h = 320, left = 62, right = 14, top = 14, bottom = 46;
  const root = svg('svg', { xmlns: SVG_NS, width: w, height: h, viewBox: `0 0 ${w} ${h}`, class: 'mc-svg' });
  root.append(svg('rect', { x: 0, y: 0, width: w, height: h, fill: '#0c1116' }));
  const x = (v) => left + (v / xMax) * (w - left - right);
  const y = (v) => h - bottom - (v / yMax) * (h - top - bottom);
  const grid = svg('g', { stroke: '#2a3440', 'stroke-width': 1 });
  const labels = svg('g', { fill: '#8a99a8', 'font-size': 11, 'font-family': 'sans-serif' });
  const xs = ticksUpTo(xMax, xStep);
  tickLabels(xs).forEach((text, k) => {
    grid.append(svg('line', { x1: x(xs[k]), x2: x(xs[k]), y1: top, y2: h - bottom }));
    labels.append(svg('text', { x: x(xs[k]), y: h - bottom + 14, 'text-anchor': 'middle' }, text));
  });
  const ys = yTicks || ticksUpTo(yMax, yStep);
  tickLabels(ys).forEach((text, k) => {
    grid.append(svg('line', { x1: left, x2: w - right, y1: y(ys[k]), y2: y(ys[k]) }));
    labels.append(svg('text', { x: left - 6, y: y(ys[k]) + 4, 'text-anchor': 'end' }, text));
  });
  labels.append(svg('text', { x: (left + w - right) / 2, y: h - 8, 'text-anchor': 'middle' }, xLabel));
  labels.append(svg('text', { x: 14, y: (top + h - bottom) / 2, 'text-anchor': 'middle',
    transform: `rotate(-90 14 ${(top + h - bottom) / 2})` }, yLabel));
  root.append(grid, labels);
  return { root, x, y, top, bottom: h - bottom };
}

// Monte Carlo jobs: per cycle, the histogram of t* and its empirical distribution F(t*) (figs
// 2.20-2.27), redrawn as trials arrive; as SVG, in the unit the values read best in (t* comes in
// days: 0.004 d is 5.8 min). As the thesis does, the axis ends at the 97.5 % quantile (the tail
// is long); the trials beyond it are counted in the legend. Bins are round steps of that unit.
const MC_QUANTILES = [0.5, 0.9, 0.975];
function drawMonteCarlo() {
  const panel = $('mc-panel');
  if (view.abscissa?.name !== 'run') { panel.hidden = true; return; }
  const cycles = view.columns.map((c, k) => [c.name, k]).filter(([n]) => /^t_star_(?!reached)/.test(n));
  if (!cycles.length) { panel.hidden = true; return; }
  panel.hidden = false;
  const colours = ['#4ea1ff', '#f0b429', '#3fb950', '#ff6b6b'];
  const sortedDays = cycles.map(([, k]) => view.series[k].filter((v) => v !== null).slice().sort((a, b) => a - b));
  const topDays = Math.max(1e-9, ...sortedDays.map((v) => (v.length ? quantile(v, 0.975) : 0)));
  const unit = timeUnitForDays(topDays);
  const sorted = sortedDays.map((v) => v.map((t) => t * unit.perDay));
  const width = niceStep(topDays * unit.perDay, 25);
  const bins = Math.max(1, Math.ceil((topDays * unit.perDay) / width - 1e-9));
  const xMax = bins * width;
  const counts = sorted.map((v) => {
    const c = new Array(bins).fill(0);
    let beyond = 0;
    for (const t of v) {
      const b = Math.floor(t / width);
      if (b < bins) c[b] += 1; else beyond += 1;
    }
    return { c, beyond };
  });
  const most = Math.max(1, ...counts.flatMap(({ c }) => c));
  const yStep = Math.max(1, niceStep(most, 5));
  const xStep = niceStep(xMax, 6);
  const xName = `t* [${unit.name}]`;
  const quantiles = sorted.map((v) => MC_QUANTILES.map((p) => quantile(v, p)));
  const markQuantiles = (frame) => {
    const g = svg('g', { 'stroke-dasharray': '4 3', 'stroke-width': 1 });
    quantiles.forEach((qs, j) => qs.forEach((q, i) => {
      if (!(q <= xMax)) return;
      g.append(svg('line', { x1: frame.x(q), x2: frame.x(q), y1: frame.top, y2: frame.bottom, stroke: colours[j % colours.length] }));
      g.append(svg('text', { x: frame.x(q) + 2, y: frame.top + 10 + 11 * j, fill: colours[j % colours.length], 'font-size': 10,
        'font-family': 'sans-serif' }, `${(100 * MC_QUANTILES[i]).toFixed(MC_QUANTILES[i] === 0.975 ? 1 : 0)} %`));
    }));
    frame.root.append(g);
  };

  const hist = svgFrame(xMax, Math.ceil(most / yStep) * yStep, xStep, yStep, xName, `trials per ${tickLabels([width])[0]} ${unit.name}`);
  const barWidth = (hist.x(width) - hist.x(0)) / cycles.length;
  counts.forEach(({ c }, j) => {
    const g = svg('g', { fill: colours[j % colours.length], 'fill-opacity': 0.75 });
    c.forEach((n, b) => {
      if (!n) return;
      const yTop = hist.y(n);
      g.append(svg('rect', { x: hist.x(b * width) + j * barWidth, y: yTop, width: Math.max(0.5, barWidth - 0.5), height: hist.bottom - yTop }));
    });
    hist.root.append(g);
  });
  markQuantiles(hist);

  const cdf = svgFrame(xMax, 1, xStep, 0.2, xName, 'F(t*)');
  sorted.forEach((v, j) => {
    let d = `M ${cdf.x(0)} ${cdf.y(0)}`;
    for (let i = 0; i < v.length && v[i] <= xMax; i++) d += ` H ${cdf.x(v[i])} V ${cdf.y((i + 1) / v.length)}`;
    const last = v.filter((t) => t <= xMax).length;
    d += ` H ${cdf.x(xMax)}`;
    cdf.root.append(svg('path', { d, fill: 'none', stroke: colours[j % colours.length], 'stroke-width': 1.5,
      'data-last': last }));
  });
  markQuantiles(cdf);

  $('mc-histogram').replaceChildren(hist.root);
  $('mc-cdf').replaceChildren(cdf.root);
  const fmt = (t) => `${Number(t).toPrecision(3)} ${unit.name}`;
  $('mc-legend').replaceChildren(...cycles.map(([name], j) => {
    const item = document.createElement('span');
    item.style.color = colours[j % colours.length];
    const [q50, q90, q975] = quantiles[j];
    item.textContent = `■ ${name.replace(/^t_star_/, '')} (${sorted[j].length} trials): median ${fmt(q50)}, 90 % ${fmt(q90)}, `
      + `97.5 % ${fmt(q975)}${counts[j].beyond ? `; ${counts[j].beyond} beyond ${fmt(xMax)}` : ''}`;
    return item;
  }));
  Object.assign($('mc-histogram').dataset, {
    trials: String(sorted[0].length), unit: unit.name, bins: String(bins), binWidth: String(width),
    medianDays: String(quantile(sortedDays[0], 0.5)),
  });
}

// A Monte Carlo plot as an SVG file.
function exportSvg(id) {
  const root = $(id).querySelector('svg');
  if (root) downloadSvg(root, `${view.id}-${id}.svg`);
}

function scheduleRedraw() {
  if (view.redraw) return;
  view.redraw = requestAnimationFrame(() => {
    view.redraw = 0;
    for (const [k, { chart, extras }] of view.charts) chart.setData(chartData(k, extras));
    drawOsk();
    drawMonteCarlo();
    if (view.figures.length) {
      redrawFigures();
      showAttitudeSample();
    }
    drawGroundTrack();
    $('job-points').textContent = `${view.t.length} points`;
    $('job-points').dataset.count = String(view.t.length);
  });
}

function onSamples(batch) {
  // The connection fell behind the live run and the server skipped ahead (say so, keep going).
  if (Number(batch.dropped) > 0) {
    view.dropped = (view.dropped || 0) + Number(batch.dropped);
    $('stream-note').textContent = `live · ${view.dropped} samples skipped (slow connection); the stored result has them all`;
  }
  if (batch.columns?.length && view.columns.length === 0) {
    view.columns = batch.columns;
    view.abscissa = batch.abscissa?.name ? batch.abscissa : null;
    resetSeries();
    const names = view.columns.map((c) => c.name);
    const passive = (view.spec?.attitude?.law || 'LAW_PASSIVE') === 'LAW_PASSIVE';
    const defaults = names.includes('gamma') ? (passive ? ['altitude'] : ATTITUDE_PLOTS)
      : names.includes('u_x') ? ['dx', 'dy', 'u_x', 'u_y']
      : names.includes('delta_v_used') ? ['deformation', 'delta_v_used', 'distance']
      : controlLabels().length > 1 && names.includes(`u_x_${controlLabels()[0]}`) ? ['dx', 'dy', 'u_x', 'u_y'].map((n) => `${n}_${controlLabels()[0]}`)
      : controlLabels().length > 1 ? ['deformation', 'delta_v_used', 'distance'].map((n) => `${n}_${controlLabels()[0]}`)
      : names.includes('deformation') ? ['deformation', 'distance']
      : names.includes('t_star') ? ['t_star']
      : names.some((n) => n.startsWith('delta_y_dot0')) ? names.filter((n) => n.startsWith('delta_y_dot0'))
      : view.abscissa?.name === 'theta0' && names.some((n) => n.startsWith('rho_max_')) ? [names.find((n) => n.startsWith('rho_max_'))]
      : view.abscissa?.name === 'altitude' ? [names.find((n) => n.startsWith('accel_')), names.find((n) => n.startsWith('t_star_'))]
      : view.abscissa?.name === 'run' ? []  // the Monte Carlo panel shows t*; by run index it says little
      : view.spec?.inspection ? ['distance', 'x', 'y']
      : DEFAULT_PLOTS;
    const wanted = defaults.map((n) => names.indexOf(n)).filter((k) => k >= 0);
    view.selected = new Set(wanted.length ? wanted.slice(0, 4)
      : view.abscissa?.name === 'run' ? [] : [0, 1, 2, 3].filter((k) => k < names.length));
    buildPlotControls();
    buildCharts();
    buildFigures();
  }
  for (const s of batch.samples || []) {
    view.t.push(view.abscissa ? Number(s.t_s) : Number(s.t_s) / 3600);
    // Undefined values (NaN, e.g. a moving mean before its first window) are gaps.
    (s.values || []).forEach((v, k) => {
      const n = Number(v);
      view.series[k]?.push(Number.isFinite(n) ? n : null);
    });
  }
  scheduleRedraw();
}

// A summary value: 8 significant digits, or scientific where that would hide it.
function metricText(raw) {
  const value = Number(raw);
  return Math.abs(value) !== 0 && (Math.abs(value) < 1e-3 || Math.abs(value) >= 1e7)
    ? value.toExponential(4) : value.toPrecision(8);
}

// How a metric's value reads (Metric.value_kind): a flag as yes/no, a value the run's cap cut
// short as "> v" (a flight still inside its region at the end), an enumeration by its name.
function metricValueText(m) {
  const text = metricText(m.value);
  if (m.value_kind === 'METRIC_VALUE_KIND_FLAG') return Number(m.value) ? 'yes' : 'no';
  if (m.value_kind === 'METRIC_VALUE_KIND_LOWER_BOUND') return `> ${shortNumber(m.value)}`;
  return m.value_name ? `${m.value_name} (${text})` : text;
}
const shortNumber = (v) => metricText(v).replace(/\.?0+$/, '').replace(/\.?0+e/, 'e');
const unitText = (unit) => (unit === '1' ? '' : unit || '');

// Rows of cells as a data: URL of CSV, each cell quoted where it needs it.
function csvHref(rows) {
  const field = (v) => { const t = String(v ?? ''); return /[",\n]/.test(t) ? `"${t.replace(/"/g, '""')}"` : t; };
  return `data:text/csv;charset=utf-8,${encodeURIComponent(rows.map((r) => r.map(field).join(',')).join('\n') + '\n')}`;
}

// A link that downloads these rows as CSV.
function csvLink(filename, rows, title) {
  const a = document.createElement('a');
  a.className = 'button csv-link';
  a.textContent = 'CSV';
  a.title = title;
  a.download = filename;
  a.href = csvHref(rows);
  return a;
}
const SUMMARY_CSV_HEAD = ['name', 'value', 'unit', 'group', 'quantity', 'series', 'index', 'value_name', 'value_kind', 'at', 'at_unit'];
const VALUE_KINDS = { METRIC_VALUE_KIND_FLAG: 'flag', METRIC_VALUE_KIND_LOWER_BOUND: 'lower_bound' };
const summaryCsvRow = (m) => [m.name, m.value, m.unit, m.group, m.quantity, m.series, m.index ?? '', m.value_name,
  VALUE_KINDS[m.value_kind] || 'number', m.at ?? '', m.at_unit];

// Lists of like metrics (Metric.series) written element by element together, with the same
// indices — a mission's impulses (t, t*, ΔV, …), a subsystem's roots (re, im), a law's gains by
// axis — or one list that samples a function at stated points (F(t*) at 0.25 … 10 days,
// Metric.at): one table, a row per element, a column per list. Lists written one after the
// other (Q1's roots, then Q2's) stay apart.
function seriesBlocks(entries) {
  const key = (list) => list.items.map((m) => `${m.index ?? ''}@${m.at ?? ''}`).join(',');
  const interleaved = (a, b) => b.positions[0] < a.positions[a.positions.length - 1];
  const out = [];
  for (const entry of entries) {
    const last = out[out.length - 1];
    if (entry.series && last?.lists && key(last.lists[0]) === key(entry) && interleaved(last.lists[last.lists.length - 1], entry)) last.lists.push(entry);
    else if (entry.series) out.push({ lists: [entry] });
    else out.push(entry);
  }
  return out.flatMap((e) => (!e.lists || e.lists.length > 1 || e.lists[0].items.some((m) => m.at !== undefined) ? [e] : e.lists));
}

function seriesTable(block, group, id) {
  const items = (list) => list.items.slice().sort((a, b) => Number(a.index ?? 0) - Number(b.index ?? 0));
  const first = items(block.lists[0]);
  const at = first[0].at !== undefined;
  const head = [at ? `at [${first[0].at_unit}]` : '#', ...block.lists.map((l) => `${l.series}${unitText(l.unit) ? ` [${l.unit}]` : ''}`)];
  const body = first.map((m, k) => [at ? shortNumber(m.at) : String(m.index ?? k),
    ...block.lists.map((l) => { const e = items(l)[k]; return e ? metricValueText(e) : ''; })]);
  const table = document.createElement('table');
  table.className = 'series-table';
  table.dataset.series = block.lists.map((l) => l.series).join(' ');
  const line = (cells, tag) => {
    const row = document.createElement('tr');
    for (const c of cells) { const cell = document.createElement(tag); cell.textContent = c; row.append(cell); }
    return row;
  };
  table.append(line(head, 'th'), ...body.map((cells) => line(cells, 'td')));
  const caption = document.createElement('div');
  caption.className = 'series-caption';
  caption.textContent = commonPrefix(block.lists.map((l) => l.series)).replace(/_+$/, '') || block.lists.map((l) => l.series).join(', ');
  const csvHead = [at ? `at_${csvToken(first[0].at_unit)}` : 'index', ...block.lists.map((l) => l.series)];
  const csvRows = first.map((m, k) => [at ? m.at : m.index ?? k, ...block.lists.map((l) => items(l)[k]?.value ?? '')]);
  caption.append(' ', csvLink(`${id}-${group ? `${group}-` : ''}${block.lists[0].series}.csv`, [csvHead, ...csvRows],
    'this table as CSV'));
  const holder = document.createElement('td');
  holder.colSpan = 3;
  holder.append(caption, table);
  const row = document.createElement('tr');
  row.className = 'summary-block';
  row.dataset.group = group;
  row.append(holder);
  return row;
}
const commonPrefix = (names) => names.reduce((p, n) => { let k = 0; while (k < p.length && p[k] === n[k]) ++k; return p.slice(0, k); });
const csvToken = (unit) => String(unit || '').replace(/[^A-Za-z0-9]+/g, '_');

// The summary as its structure says: a section per case or cycle (Metric.group; the metrics of
// the whole run first) with its own CSV, within it the metrics by their name without the group,
// values as their kind reads, lists of like metrics as tables (seriesBlocks) or, a lone list
// such as a histogram's bins, as one row of its elements. onlyLists: the lists alone (the rest
// is in the cases' pivot table).
function renderSummaryTable(summary, { id = view.id, onlyLists = false } = {}) {
  const groups = [];
  summary.forEach((m, position) => {
    const name = m.group || '';
    let group = groups.find((g) => g.name === name);
    if (!group) groups.push(group = { name, entries: [], series: new Map(), metrics: [] });
    group.metrics.push(m);
    if (m.series) {
      let list = group.series.get(m.series);
      if (!list) {
        list = { series: m.series, unit: m.unit, items: [], positions: [] };
        group.series.set(m.series, list);
        group.entries.push(list);
      }
      list.items.push(m);
      list.positions.push(position);
    } else if (!onlyLists) group.entries.push(m);
  });
  const cellsRow = (cells, attrs = {}) => {
    const row = document.createElement('tr');
    Object.assign(row.dataset, attrs);
    for (const c of cells) {
      const td = document.createElement('td');
      td.textContent = c;
      row.append(td);
    }
    return row;
  };
  const rows = [];
  const sections = groups.length > 1 || groups.some((g) => g.name);
  for (const group of groups) {
    if (!group.entries.length) continue;
    if (sections) {
      const row = document.createElement('tr');
      row.className = 'summary-group';
      row.dataset.group = group.name;
      const th = document.createElement('th');
      th.colSpan = 3;
      th.textContent = `${group.name || 'whole run'} `;
      th.append(csvLink(`${id}-summary-${group.name || 'run'}.csv`, [SUMMARY_CSV_HEAD, ...group.metrics.map(summaryCsvRow)],
        'this section of the summary as CSV'));
      row.append(th);
      rows.push(row);
    }
    for (const entry of seriesBlocks(group.entries)) {
      if (entry.lists) {
        rows.push(seriesTable(entry, group.name, id));
        continue;
      }
      if (entry.series) {
        const items = entry.items.slice().sort((a, b) => Number(a.index ?? 0) - Number(b.index ?? 0));
        const row = cellsRow([entry.series, items.map((m) => shortNumber(m.value)).join(', '), unitText(entry.unit)],
          { series: entry.series, group: group.name, count: String(items.length) });
        row.title = items.map((m) => `${m.index ?? ''}: ${m.value}`).join('\n');
        row.className = 'summary-series';
        rows.push(row);
        continue;
      }
      const m = entry;
      const row = cellsRow([group.name ? (m.quantity || m.name) : m.name, metricValueText(m), unitText(m.unit)], { metric: m.name });
      if (m.value_kind && m.value_kind !== 'METRIC_VALUE_KIND_NUMBER') row.dataset.kind = VALUE_KINDS[m.value_kind];
      if (m.value_kind === 'METRIC_VALUE_KIND_LOWER_BOUND') row.title = `${m.value} ${unitText(m.unit)}: the run ended before it was reached`;
      rows.push(row);
    }
  }
  $('summary-table').querySelector('tbody').replaceChildren(...rows);
}

async function showSummary(id) {
  try {
    // The header only (summary and columns): a long result's samples are megabytes.
    const result = await api(`/v1/jobs/${id}/result/header`);
    if (view.id !== id) return;
    if (!(result.columns || []).length) {  // an analysis: its gains and roots are the summary
      $('plots-panel').hidden = true;
      $('stream-note').textContent = 'finished · the result is its summary';
    }
    if (result.partial) {
      view.partialOf = id;
      renderJobHeader(view.job);
      $('stream-note').textContent = `partial result · ${view.t.length} samples up to where the run stopped`;
      $('stream-note').dataset.partial = 'true';
      if (!(result.summary || []).length) return;
    }
    // With the cases' pivot table, the summary table keeps the lists (impulses) alone.
    renderSummaryTable(result.summary || [], { id, onlyLists: controlLabels().length > 1 });
    $('summary-panel').hidden = !(result.summary || []).length;  // no empty heading
    showCaseTable(id, result.summary || []);
    const metric = (name) => (result.summary || []).find((m) => m.name === name)?.value;
    if (view.spec?.inspection && metric('rho_max') !== undefined) {
      // (1.6) with the factors of passive_flight.h: 0.8 rho*min .. 1.2 rho*max.
      view.region = { min: 0.8 * Number(metric('rho_min')), max: 1.2 * Number(metric('rho_max')) };
      view.regionFromSummary = true;
      drawOsk();
    }
  } catch { /* no result: the state line says why */ }
}

// Chapters 3's and 4's tables: one row per quantity, one column per case, as the thesis prints
// them; the cases' lists (impulses) follow as tables of their own.
function showCaseTable(id, summary) {
  const table = $('case-table');
  const labels = controlLabels();
  table.hidden = labels.length < 2;
  $('case-csv').hidden = table.hidden;
  if (table.hidden) return;
  const rows = new Map();
  for (const m of summary) {
    const own = caseOf(m, labels);
    if (!own || m.series) continue;
    if (!rows.has(own.base)) rows.set(own.base, { unit: m.unit, values: {} });
    rows.get(own.base).values[own.label] = m;
  }
  const cell = (tag, text) => { const c = document.createElement(tag); c.textContent = text; return c; };
  const head = document.createElement('tr');
  head.append(cell('th', 'metric'), cell('th', 'unit'), ...labels.map((l) => cell('th', l)));
  const format = (m) => {
    if (!m) return '';
    if (m.value_name || (m.value_kind && m.value_kind !== 'METRIC_VALUE_KIND_NUMBER')) return m.value_name || metricValueText(m);
    const v = Number(m.value);
    return Math.abs(v) !== 0 && (Math.abs(v) < 1e-3 || Math.abs(v) >= 1e5) ? v.toExponential(3) : v.toPrecision(4);
  };
  table.replaceChildren(head, ...[...rows].map(([base, { unit, values }]) => {
    const row = document.createElement('tr');
    row.dataset.quantity = base;
    row.append(cell('td', base), cell('td', unit === '1' ? '' : unit), ...labels.map((l) => cell('td', format(values[l]))));
    return row;
  }));
  $('case-csv').download = `${id}-cases.csv`;
  $('case-csv').href = csvHref([['quantity', 'unit', ...labels],
    ...[...rows].map(([base, { unit, values }]) => [base, unit, ...labels.map((l) => values[l]?.value ?? '')])]);
}

// A campaign run as units (Job.units_total): one cell per unit, filled as the unit's rows
// arrive (unit_rows events, from whichever replica ran it), or all at once for a finished job.
function renderUnits(job) {
  const total = Number(job.units_total || 0);
  $('unit-strip').hidden = total === 0;
  if (total === 0) return;
  if (view.units.total !== total) view.units = { total, done: new Set() };
  view.units.committed = Number(job.units_done || 0);
  if (view.units.committed >= total) for (let k = 0; k < total; ++k) view.units.done.add(k);
  drawUnits();
}

// A unit's rows are the result's rows, sent as the unit commits (commit order): plotted at once,
// then replaced by the merged result when its samples arrive.
function onUnitRows(rows) {
  view.units.done.add(Number(rows.unit || 0));
  view.units.committed = Math.max(view.units.committed || 0, view.units.done.size);
  drawUnits();
  view.unitPreview = true;
  onSamples({ columns: rows.columns, abscissa: rows.abscissa, samples: rows.samples || [] });
}

function drawUnits() {
  const { total, done } = view.units;
  if (!total) return;
  const canvas = $('unit-cells');
  const columns = Math.min(total, 160);
  const rows = Math.ceil(total / columns);
  const cellH = Math.max(3, Math.min(12, Math.floor(48 / rows)));
  canvas.height = rows * cellH;
  const ctx = canvas.getContext('2d');
  const cellW = canvas.width / columns;
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  for (let k = 0; k < total; ++k) {
    ctx.fillStyle = done.has(k) ? '#2a7d4f' : '#d5d9de';
    ctx.fillRect((k % columns) * cellW, Math.floor(k / columns) * cellH, Math.max(1, cellW - (cellW > 3 ? 1 : 0)), cellH - 1);
  }
  $('unit-count').textContent = `${view.units.committed} of ${total} units in`;
}

function showJob(id) {
  closeStream();
  Object.assign(view, { id, columns: [], t: [], series: [], selected: new Set(), figures: [], followLive: true, spec: null,
    abscissa: null, region: null, regionFromSummary: false, units: { total: 0, done: new Set() }, unitPreview: false,
    partialOf: null, job: null, logScale: new Set() });
  delete $('stream-note').dataset.partial;
  $('delete-confirm').hidden = true;
  $('delete-button').hidden = true;
  $('jobs-view').hidden = true;
  $('job-view').hidden = false;
  $('summary-panel').hidden = true;
  $('table-panel').hidden = true;
  $('ground-panel').hidden = true;
  $('globe-panel').hidden = true;
  view.globe?.destroy();
  $('globe').hidden = true;
  $('globe-button').disabled = false;
  $('globe-note').textContent = '';
  $('osk-panel').hidden = true;
  $('mc-panel').hidden = true;
  $('figures-panel').hidden = true;
  $('figures').replaceChildren();
  $('plots').replaceChildren();
  $('plots-panel').hidden = false;
  $('plot-controls').replaceChildren();
  $('job-points').textContent = '';
  $('stream-note').textContent = 'connecting to the event stream…';
  // The spec first (the figures' layout depends on the control law), then the stream.
  api(`/v1/jobs/${id}`).then((job) => {
    if (view.id !== id) return;  // the user moved on meanwhile
    renderJobHeader(job);
    const state = stateName(job.state);
    if (state === 'SUCCEEDED') return loadFinished(id);
    // A failed or cancelled job may have kept its samples up to where it stopped.
    if (TERMINAL.has(state)) {
      return loadFinished(id).catch(() => { $('stream-note').textContent = `${state.toLowerCase()} · no samples were kept`; });
    }
    openStream(id);
  }).catch((e) => {
    $('job-title').textContent = id;
    $('job-state').hidden = true;  // no badge for a job that is not there
    $('job-error').textContent = e.status === 404 ? `There is no job ${id} here (or not for this token).` : e.message;
    $('job-error').hidden = false;
    $('stream-note').textContent = '';
  });
}

// A finished job's samples come from its stored result, thinned by the server to what a plot
// shows (?max_points=, both ends kept): replaying a long run's events would be megabytes.
const PLOT_POINTS = 5000;
async function loadFinished(id) {
  const result = await api(`/v1/jobs/${id}/result?max_points=${PLOT_POINTS}`);
  if (view.id !== id) return;
  view.columns = [];
  onSamples(result);  // a Result has a sample batch's shape: columns, abscissa, samples
  $('stream-note').textContent = `finished · ${view.t.length} samples plotted`;
  showResultTable(id, result);
  showSummary(id);
}

// A result over an abscissa with few samples (Tables 2.1/2.2, scans) is a table: a row per
// abscissa value, a column per result column, grouped under their case where the result names
// one (Column.group). Monte Carlo trials have their own panel.
const TABLE_ROWS = 100;
function showResultTable(id, result) {
  const panel = $('table-panel');
  const samples = result.samples || [];
  panel.hidden = !(view.abscissa && view.abscissa.name !== 'run' && samples.length && samples.length <= TABLE_ROWS);
  if (panel.hidden) return;
  const columns = result.columns || [];
  const table = $('result-table');
  const groups = [];
  columns.forEach((c, k) => {
    const last = groups[groups.length - 1];
    if (last && last.name === (c.group || '')) last.span += 1; else groups.push({ name: c.group || '', span: 1, first: k });
  });
  const rows = [];
  if (groups.some((g) => g.name)) {
    const row = document.createElement('tr');
    const corner = document.createElement('th');
    row.append(corner);
    for (const g of groups) {
      const th = document.createElement('th');
      th.colSpan = g.span;
      th.textContent = g.name;
      th.className = 'group';
      row.append(th);
    }
    rows.push(row);
  }
  const head = document.createElement('tr');
  for (const [name, unit] of [[view.abscissa.name, view.abscissa.unit], ...columns.map((c) => [c.group ? (c.quantity || c.name) : c.name, c.unit])]) {
    const th = document.createElement('th');
    th.append(document.createTextNode(name));
    if (unit && unit !== '1') {
      const u = document.createElement('span');
      u.className = 'unit';
      u.textContent = `[${unit}]`;
      th.append(document.createElement('br'), u);
    }
    head.append(th);
  }
  rows.push(head);
  for (const s of samples) {
    const row = document.createElement('tr');
    for (const v of [s.t_s, ...(s.values || [])]) {
      const td = document.createElement('td');
      const n = Number(v);
      td.textContent = Number.isInteger(n) ? String(n) : Number.isFinite(n) ? metricText(n) : '—';
      td.dataset.value = String(v);
      row.append(td);
    }
    rows.push(row);
  }
  table.replaceChildren(...rows);
  $('table-csv').href = withToken(`/v1/jobs/${id}/result?format=csv`);
  $('table-csv').download = `${id}.csv`;
}

function openStream(id) {
  const source = new EventSource(withToken(`/v1/jobs/${id}/events`));
  view.source = source;
  // Every (re)connection replays the stream from the start, so the series start afresh.
  source.addEventListener('open', () => {
    resetSeries();
    $('stream-note').textContent = 'live';
  });
  source.addEventListener('samples', (e) => {
    if (view.unitPreview) {  // the merged result follows the units' preview: it replaces it
      view.unitPreview = false;
      resetSeries();
    }
    onSamples(JSON.parse(e.data).samples);
  });
  source.addEventListener('unit_rows', (e) => onUnitRows(JSON.parse(e.data).unit_rows));
  source.addEventListener('status', (e) => {
    const job = JSON.parse(e.data).status;
    renderJobHeader(job);
    if (TERMINAL.has(stateName(job.state))) {
      closeStream();
      $('stream-note').textContent = `finished · ${view.t.length} samples`;
      // A short result over an abscissa is also a table: its stored rows, exactly.
      if (stateName(job.state) === 'SUCCEEDED' && view.abscissa && view.abscissa.name !== 'run' && view.t.length <= TABLE_ROWS) {
        api(`/v1/jobs/${id}/result`).then((result) => { if (view.id === id) showResultTable(id, result); }).catch(() => {});
      }
      showSummary(id);
    }
  });
  source.addEventListener('error', () => {
    if (view.source === source) $('stream-note').textContent = 'stream interrupted; reconnecting…';
  });
}

// ---------- comparison (#19 item 2) ----------
const COMPARE_COLOURS = ['#4ea1ff', '#f0883e', '#3fb950', '#d2a8ff'];
const compare = { ids: [], jobs: [], results: [], x: [], columns: [], selected: new Set(), charts: [] };

async function showCompare(ids) {
  closeStream();
  view.id = null;
  $('jobs-view').hidden = true;
  $('job-view').hidden = true;
  $('compare-plots').replaceChildren();
  $('compare-controls').replaceChildren();
  $('compare-summary').replaceChildren();
  $('compare-jobs').replaceChildren();
  $('compare-error').hidden = true;
  Object.assign(compare, { ids, jobs: [], results: [], x: [], columns: [], selected: new Set(), charts: [] });
  const fail = (message) => {
    $('compare-error').textContent = message;
    $('compare-error').hidden = false;
    $('compare-note').textContent = '';
  };
  if (ids.length < 2 || ids.length > 4) return fail(`A comparison takes 2 to 4 jobs; this link names ${ids.length}.`);
  $('compare-note').textContent = 'loading…';
  let jobs;
  try { jobs = await Promise.all(ids.map((id) => api(`/v1/jobs/${id}`))); } catch (e) {
    return fail(e.status === 404 ? `${e.message}: it was deleted, or is not this token's.` : e.message);
  }
  if (compare.ids !== ids) return;  // the user moved on
  const unfinished = jobs.find((j) => stateName(j.state) !== 'SUCCEEDED');
  if (unfinished) return fail(`Job ${unfinished.id} is ${stateName(unfinished.state)}: only finished jobs are compared.`);
  const kinds = new Set(jobs.map((j) => j.kind));
  if (kinds.size > 1) return fail(`These jobs are of ${kinds.size} kinds (${[...kinds].join(', ')}): compare jobs of one kind.`);
  // Long results come thinned by the server (both ends kept), as on a job's page.
  const results = await Promise.all(ids.map((id) => api(`/v1/jobs/${id}/result?max_points=${PLOT_POINTS}`)));
  if (compare.ids !== ids) return;
  compare.jobs = jobs;
  compare.results = results;
  const abscissae = new Set(results.map((r) => r.abscissa?.name || ''));
  if (abscissae.size > 1) return fail('These results are sampled over different quantities and cannot share an axis.');
  compare.abscissa = results[0].abscissa?.name ? results[0].abscissa : null;
  const xOf = (s) => (compare.abscissa ? Number(s.t_s) : Number(s.t_s) / 3600);
  // Shared columns: the same name and unit in every result, in the first one's order.
  const columnsOf = (r) => new Map((r.columns || []).map((c, k) => [`${c.name} [${c.unit}]`, k]));
  const maps = results.map(columnsOf);
  compare.columns = (results[0].columns || []).filter((c) => maps.every((m) => m.has(`${c.name} [${c.unit}]`)))
    .map((c) => ({ ...c, index: maps.map((m) => m.get(`${c.name} [${c.unit}]`)) }));
  // The union of the abscissae; a series has a value only where it was sampled.
  compare.x = [...new Set(results.flatMap((r) => (r.samples || []).map(xOf)))].sort((a, b) => a - b);
  compare.at = results.map((r) => new Map((r.samples || []).map((s, i) => [xOf(s), i])));
  renderCompareJobs();
  // Defaults: the job page's usual plots among the columns some run has a value in.
  const valued = (c) => results.some((r, j) => (r.samples || []).some((s) => Number.isFinite(Number(s.values?.[c.index[j]]))));
  const names = compare.columns.filter(valued).map((c) => c.name);
  const defaults = DEFAULT_PLOTS.filter((n) => names.includes(n));
  compare.selected = new Set((defaults.length ? defaults : names).slice(0, 4));
  buildCompareControls();
  buildCompareCharts();
  renderCompareSummary();
  $('compare-note').textContent = `${jobs.length} ${[...kinds][0]} jobs · ${compare.columns.length} shared columns · ${compare.x.length} abscissae in all`;
}

function renderCompareJobs() {
  const table = $('compare-jobs');
  const head = document.createElement('tr');
  for (const h of ['', 'Job', 'Id', 'Samples', 'Wall time', 'Created']) {
    const th = document.createElement('th');
    th.textContent = h;
    head.append(th);
  }
  table.append(head);
  compare.jobs.forEach((job, j) => {
    const row = document.createElement('tr');
    const swatch = document.createElement('span');
    swatch.className = 'swatch';
    swatch.style.background = COMPARE_COLOURS[j];
    const cells = [swatch, job.spec?.name || job.id, job.id, String((compare.results[j].samples || []).length),
      wallTime(job), formatTime(job.created_unix_ms)];
    for (const c of cells) {
      const td = document.createElement('td');
      if (c instanceof Node) td.append(c); else td.textContent = c;
      row.append(td);
    }
    row.querySelector('td:nth-child(3)').className = 'job-id';
    table.append(row);
  });
}

function buildCompareControls() {
  const box = $('compare-controls');
  for (const column of compare.columns) {
    const label = document.createElement('label');
    const input = document.createElement('input');
    input.type = 'checkbox';
    input.checked = compare.selected.has(column.name);
    input.addEventListener('change', () => {
      if (input.checked) compare.selected.add(column.name); else compare.selected.delete(column.name);
      buildCompareCharts();
    });
    label.append(input, ` ${column.name}`);
    box.append(label);
  }
}

function buildCompareCharts() {
  const plots = $('compare-plots');
  plots.replaceChildren();
  const width = Math.max(420, Math.floor((plots.clientWidth || 960) / 2) - 24);
  const xName = compare.abscissa ? `${compare.abscissa.name} [${compare.abscissa.unit}]` : 't [h]';
  for (const column of compare.columns.filter((c) => compare.selected.has(c.name))) {
    const holder = document.createElement('div');
    holder.className = 'plot';
    holder.dataset.column = column.name;
    plots.append(holder);
    const ys = compare.results.map((r, j) => compare.x.map((x) => {
      const i = compare.at[j].get(x);
      const v = i === undefined ? null : Number(r.samples[i].values?.[column.index[j]]);
      return v === null || !Number.isFinite(v) ? null : v;
    }));
    holder.dataset.points = String(compare.x.length);
    holder.dataset.values = ys.map((y) => y.filter((v) => v !== null).length).join(',');
    const axes = plotAxes(`${column.name} [${column.unit}]`, false, { range: (u, min, max) => [min, max] });
    axes.axes[0].label = xName;
    const chart = new uPlot({
      title: `${column.name} [${column.unit}]`,
      width, height: 240, ...axes,
      series: [{ label: xName }, ...compare.jobs.map((job, j) => ({
        label: job.spec?.name || job.id, stroke: COMPARE_COLOURS[j], width: 1.5, spanGaps: true,
        points: { show: compare.x.length < 60 },
      }))],
      legend: { show: true },
    }, [compare.x, ...ys], holder);
    const tools = document.createElement('div');
    tools.className = 'plot-tools';
    const png = document.createElement('button');
    png.type = 'button';
    png.textContent = 'PNG';
    png.dataset.testid = 'plot-png';
    png.addEventListener('click', () => exportPng(holder, chart, `compare-${column.name}`));
    const asSvg = document.createElement('button');
    asSvg.type = 'button';
    asSvg.textContent = 'SVG';
    asSvg.dataset.testid = 'plot-svg';
    asSvg.addEventListener('click', () => downloadSvg(chartSvg(chart, `${column.name} [${column.unit}]`, xName,
      `${column.name} [${column.unit}]`), `compare-${column.name}.svg`));
    tools.append(png, asSvg);
    holder.prepend(tools);
  }
}

// Every metric of any job, one row each: its value per job and how they differ (B - A and
// relative for two jobs; max - min for more). Rows that differ are marked.
function renderCompareSummary() {
  const table = $('compare-summary');
  const names = [];
  const byJob = compare.results.map((r) => new Map((r.summary || []).map((m) => [m.name, m])));
  for (const r of compare.results) for (const m of r.summary || []) if (!names.includes(m.name)) names.push(m.name);
  const head = document.createElement('tr');
  const two = compare.jobs.length === 2;
  for (const h of ['Metric', 'Unit', ...compare.jobs.map((j) => j.spec?.name || j.id), two ? 'B − A' : 'max − min', two ? '(B − A)/|A|' : '']) {
    const th = document.createElement('th');
    th.textContent = h;
    head.append(th);
  }
  table.append(head);
  for (const name of names) {
    const metrics = byJob.map((m) => m.get(name));
    const values = metrics.map((m) => (m ? Number(m.value) : NaN));
    const row = document.createElement('tr');
    row.dataset.metric = name;
    const unit = metrics.find(Boolean)?.unit;
    const cells = [name, unit === '1' ? '' : unit || '',
      ...metrics.map((m) => (m ? metricValueText(m) : '—'))];
    const known = values.filter(Number.isFinite);
    let difference = '';
    let relative = '';
    if (known.length === values.length) {
      const d = two ? values[1] - values[0] : Math.max(...values) - Math.min(...values);
      difference = metricText(d);
      if (two && values[0] !== 0) relative = `${(100 * d / Math.abs(values[0])).toPrecision(3)} %`;
      if (d !== 0) row.className = 'differs';
    } else row.className = 'differs';
    cells.push(difference, relative);
    for (const c of cells) {
      const td = document.createElement('td');
      td.textContent = c;
      row.append(td);
    }
    table.append(row);
  }
}

function showList() {
  closeStream();
  if (view.id) $('list-note').hidden = true;  // a note is about what was just done
  view.id = null;
  $('job-view').hidden = true;
  $('jobs-view').hidden = false;
  refreshJobs();
}

function route() {
  const compare = location.hash.match(/^#\/compare\/([^/]+)$/);
  if (compare) {
    $('compare-view').hidden = false;
    return showCompare(decodeURIComponent(compare[1]).split(',').filter(Boolean));
  }
  $('compare-view').hidden = true;
  const match = location.hash.match(/^#\/jobs\/([^/]+)$/);
  if (match) showJob(decodeURIComponent(match[1])); else showList();
}

// ---------- start ----------
$('token-use').addEventListener('click', () => useToken($('token-input').value.trim()));
$('token-input').addEventListener('keydown', (e) => { if (e.key === 'Enter') useToken($('token-input').value.trim()); });
$('token-forget').addEventListener('click', () => useToken(''));
$('preset-select').addEventListener('change', (e) => showPreset(e.target.value));
$('submit-button').addEventListener('click', submitJob);
$('globe-button').addEventListener('click', showGlobe);
window.addEventListener('resize', () => { if (!$('ground-panel').hidden) drawGroundTrack(); });
$('state-filter').addEventListener('change', () => refreshJobs());
$('kind-filter').addEventListener('change', () => refreshJobs());
let nameFilterTimer = 0;
$('name-filter').addEventListener('input', () => {
  clearTimeout(nameFilterTimer);
  nameFilterTimer = setTimeout(() => refreshJobs(), 250);
});
$('spec-file').addEventListener('change', (e) => { if (e.target.files[0]) openSpecFile(e.target.files[0]); e.target.value = ''; });
$('edit-button').addEventListener('click', () => { if (view.job) editAndResubmit(view.job); });
$('delete-button').addEventListener('click', () => { $('delete-button').hidden = true; $('delete-confirm').hidden = false; });
$('delete-no').addEventListener('click', () => { $('delete-confirm').hidden = true; $('delete-button').hidden = false; });
$('delete-yes').addEventListener('click', () => deleteJob(view.id));
$('more-button').addEventListener('click', () => refreshJobs({ append: true }));
$('cancel-button').addEventListener('click', async () => {
  try { renderJobHeader(await api(`/v1/jobs/${view.id}:cancel`, { method: 'POST', body: '{}' })); }
  catch (e) { $('job-error').textContent = e.message; $('job-error').hidden = false; }
});
$('attitude-time').addEventListener('input', (e) => {
  view.followLive = Number(e.target.value) >= Number(e.target.max);
  showAttitudeSample();
});
$('attitude-scale').addEventListener('change', showAttitudeSample);
window.addEventListener('resize', () => view.attitude?.resize());
window.addEventListener('hashchange', route);
for (const button of document.querySelectorAll('[data-testid=mc-svg]')) {
  button.addEventListener('click', () => exportSvg(button.dataset.plot));
}
$('compare-button').addEventListener('click', () => { location.hash = `#/compare/${[...comparePicks.keys()].join(',')}`; });
setInterval(() => { if (!view.id && $('compare-view').hidden) refreshJobs(); }, 2000);
setInterval(pollReady, 3000);
pollReady();
refreshWhoami();
loadPresets();
route();
