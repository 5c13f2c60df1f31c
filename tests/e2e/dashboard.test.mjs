// Dashboard end to end, in Debian's headless Chromium driven by playwright-core (a failing test
// keeps a screenshot of each page it had open in the artifacts): open the page,
// submit a preset, watch the plot receive points, see SUCCEEDED, see the summary and the CSV
// link; with --tokens, the page asks for a token, shows whose it is and only that tenant's jobs;
// an attitude job shows the paper-style figures and the live 3D body-axes view; then an
// invalid spec shows its field errors inline. A screenshot is kept as an artifact
// in tests/e2e/artifacts/ (or $ORBITLAB_ARTIFACTS).
import { test as nodeTest, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { copyFileSync, mkdirSync, mkdtempSync, readFileSync, writeFileSync } from 'node:fs';
import { execFileSync } from 'node:child_process';
import { createHash } from 'node:crypto';
import { tmpdir } from 'node:os';
import { join, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';
import { launchChromium } from './browser.mjs';
import { startServer } from '../support/server.mjs';

const here = dirname(fileURLToPath(import.meta.url));
const artifacts = process.env.ORBITLAB_ARTIFACTS || join(here, 'artifacts');
let server;
let browser;

before(async () => {
  server = await startServer();
  browser = await launchChromium();
});

after(async () => {
  await browser?.close();
  await server?.stop();
});

// The pages the running test opened: a failing test leaves a screenshot of each still open in
// the artifacts (failed-<test>-<k>.png), to see what the browser showed.
let pagesOfTest = [];
function test(title, body) {
  nodeTest(title, async (t) => {
    pagesOfTest = [];
    try {
      await body(t);
      // Nothing the dashboard shows may depend on the network beyond its own server.
      for (const page of pagesOfTest) assert.deepEqual(page.offsite, [], 'requests off the loopback server');
    } catch (error) {
      mkdirSync(artifacts, { recursive: true });
      const stem = `failed-${title.replace(/[^a-z0-9]+/gi, '-').slice(0, 60)}`;
      for (const [k, page] of pagesOfTest.entries()) {
        if (page.isClosed()) continue;
        await page.screenshot({ path: join(artifacts, `${stem}-${k}.png`), fullPage: true }).catch(() => {});
        await page.close().catch(() => {});
      }
      throw error;
    }
  });
}

// A page with generous timeouts (CI machines share two cores with the parallel C++ and Python
// suites) that records uncaught page errors and refuses requests off the loopback server.
async function newPage(viewport = { width: 1400, height: 1000 }, timeout = 90000) {
  const page = await browser.newPage({ viewport });
  pagesOfTest.push(page);
  page.setDefaultTimeout(timeout);
  page.errors = [];
  page.on('pageerror', (e) => page.errors.push(e.message));
  // A request to any address but the loopback server's is refused and recorded: the test fails.
  page.offsite = [];
  await page.route('**/*', (route) => {
    const url = new URL(route.request().url());
    if (url.protocol === 'data:' || url.protocol === 'blob:' || ['127.0.0.1', 'localhost', '[::1]'].includes(url.hostname)) {
      return route.continue();
    }
    page.offsite.push(url.href);
    return route.abort();
  });
  return page;
}

// Opens the dashboard with its presets loaded.
async function openDashboard(page) {
  await page.goto(server.url + '/');
  await page.waitForFunction(() => document.querySelector('[data-testid=preset-select]').options.length > 1);
}

// The job the page shows (its URL names it) has succeeded: not the previous job's badge, which
// stays until the new job's header is drawn. Generous: CI shares two cores with other suites.
async function waitForSucceeded(page, timeout = 240000) {
  const id = page.url().split('/').pop();
  await page.waitForSelector(`[data-testid=job-state][data-job="${id}"].SUCCEEDED`, { timeout });
}

// Opens the dashboard, picks a preset (optionally edits its spec) and submits it.
async function submitPreset(page, name, edit) {
  await openDashboard(page);
  await page.selectOption('[data-testid=preset-select]', name);
  if (edit) {
    const spec = JSON.parse(await page.inputValue('[data-testid=spec-editor]'));
    edit(spec);
    await page.fill('[data-testid=spec-editor]', JSON.stringify(spec));
  }
  await page.click('[data-testid=submit-button]');
  await page.waitForURL(/#\/jobs\/j[0-9a-f]+$/);
}

test('submit a preset, watch it live, see SUCCEEDED and the plots', async () => {
  const page = await newPage();
  await submitPreset(page, 'orbit-leo-j2-1day', (spec) => assert.equal(spec.orbit.inclination_deg, 63));
  await waitForSucceeded(page);
  // The suite's guard: a request off the loopback server is refused and recorded (TEST-NET-1).
  await page.evaluate(() => fetch('http://192.0.2.1/probe').catch(() => null));
  assert.deepEqual(page.offsite, ['http://192.0.2.1/probe']);
  page.offsite.length = 0;
  // The preset samples every 60 s over a day: 1441 points, all of which reach the plot.
  await page.waitForFunction(() => Number(document.querySelector('[data-testid=job-points]').dataset.count) === 1441);
  // The ground track is drawn from the latitude/longitude columns, every sample.
  await page.waitForFunction(() => document.querySelector('[data-testid=ground-track]').dataset.points === '1441');
  // Under it, the coastlines of Natural Earth's 1:110m land (vendored, not fetched from afar).
  await page.waitForFunction(() => Number(document.querySelector('[data-testid=ground-track]').dataset.coastlines) > 50);
  const plots = await page.locator('[data-testid=plots] .plot canvas').count();
  assert.ok(plots >= 3, `expected at least 3 plots, got ${plots}`);
  await page.waitForSelector('[data-testid=summary-table] tr');
  assert.match(await page.textContent('[data-testid=job-eta]'), /^ran \d+ s$/);
  const summary = await page.textContent('[data-testid=summary-table]');
  assert.match(summary, /raan_drift_rate/);
  // A plot exports as PNG, and goes on a log scale (every altitude is positive).
  const altitude = '[data-testid=plots] .plot[data-column=altitude]';
  const [download] = await Promise.all([page.waitForEvent('download'), page.click(`${altitude} [data-testid=plot-png]`)]);
  assert.match(download.suggestedFilename(), /^j[0-9a-f]+-altitude\.png$/);
  assert.deepEqual([...readFileSync(await download.path()).subarray(0, 4)], [0x89, 0x50, 0x4e, 0x47]);
  // And as SVG, drawn again from the data: a path per series, the axis labels.
  const [svgFile] = await Promise.all([page.waitForEvent('download'), page.click(`${altitude} [data-testid=plot-svg]`)]);
  assert.match(svgFile.suggestedFilename(), /^j[0-9a-f]+-altitude\.svg$/);
  const svgText = readFileSync(await svgFile.path(), 'utf8');
  assert.match(svgText, /<path d="M[^"]+L/);
  assert.match(svgText, /altitude \[km\]/);
  await page.click(`${altitude} [data-testid=plot-log]`);
  await page.waitForSelector(`${altitude}[data-log=true] canvas`);
  const csvHref = await page.getAttribute('[data-testid=download-csv]', 'href');
  const csv = await (await fetch(server.url + csvHref)).text();
  assert.equal(csv.trim().split('\n').length, 1442);
  const oemHref = await page.getAttribute('[data-testid=download-oem]', 'href');
  const oem = await (await fetch(server.url + oemHref)).text();
  assert.match(oem, /^CCSDS_OEM_VERS = 3\.0/);
  assert.match(oem, /REF_FRAME = EME2000/);
  const czml = await (await fetch(server.url + await page.getAttribute('[data-testid=download-czml]', 'href'))).json();
  assert.equal(czml[0].id, 'document');
  assert.equal(czml[1].position.referenceFrame, 'INERTIAL');
  assert.equal(czml[1].position.cartesian.length, 4 * 1441);

  mkdirSync(artifacts, { recursive: true });
  await page.screenshot({ path: join(artifacts, 'dashboard-job.png'), fullPage: true });

  const id = page.url().split('/').pop();
  await page.goto(server.url + '/#/');
  await page.waitForSelector('[data-testid=job-table] tbody tr .state.SUCCEEDED');
  // Its row names it by id, with how long it ran and its attempt.
  const cells = await page.locator(`[data-testid=job-table] tr[data-job-id="${id}"] td`).allTextContents();
  assert.equal(cells[1], id);
  assert.match(cells[6], /^\d+ s$/);
  assert.equal(cells[7], '1');

  // A job id the server does not know: said so, without an empty badge.
  await page.goto(`${server.url}/#/jobs/j00000000deadbeef`);
  await page.waitForFunction(() => /There is no job j00000000deadbeef/.test(document.querySelector('#job-error').textContent));
  assert.equal(await page.isVisible('[data-testid=job-state]'), false);
  assert.deepEqual(page.errors, []);
  await page.close();
});

test('the seed-000 full-model preset plots its altitude decay and ground track', async () => {
  const page = await newPage();
  await submitPreset(page, 'orbit-s0-full-8day');
  await waitForSucceeded(page);
  // 8 days every 60 s, all of them when watched live; if the run finished before the page
  // looked, the stored result thinned to 5000 points (the next test).
  await page.waitForFunction(() => {
    const n = Number(document.querySelector('[data-testid=job-points]').dataset.count);
    return n === 11521 || (n > 4000 && n <= 5000);
  });
  const plotted = await page.getAttribute('[data-testid=job-points]', 'data-count');
  await page.waitForFunction((n) => document.querySelector('[data-testid=ground-track]').dataset.points === n, plotted);
  assert.equal(await page.locator('[data-testid=plots] .plot[data-column=altitude] canvas').count(), 1);
  assert.equal(await page.locator('[data-testid=plots] .plot[data-column=mean_semi_major_axis] canvas').count(), 1);
  await page.waitForSelector('[data-testid=summary-table] tr');
  const rows = await page.locator('[data-testid=summary-table] tr').allTextContents();
  const decay = rows.find((r) => r.startsWith('mean_semi_major_axis_rate'));
  assert.ok(decay, 'the summary reports the decay rate');
  assert.match(decay, /-0\.0[1-4]\d*/);  // tens of metres per day lost to drag
  mkdirSync(artifacts, { recursive: true });
  await page.screenshot({ path: join(artifacts, 'dashboard-s0-full-8day.png'), fullPage: true });
  await page.close();
});

test('a finished long run is plotted from its stored result, thinned by the server', async () => {
  // 8641 samples (a day every 10 s); opened after it finished, the page asks for 5000 points.
  const spec = JSON.parse(readFileSync(join(here, '../../clients/examples/orbit-leo-j2-1day.json'), 'utf8'));
  Object.assign(spec, { name: 'thinned', sample_interval_s: 10 });
  const job = await (await fetch(server.url + '/v1/jobs', { method: 'POST', body: JSON.stringify(spec) })).json();
  for (let state = ''; state !== 'JOB_STATE_SUCCEEDED';) {
    state = (await (await fetch(`${server.url}/v1/jobs/${job.id}`)).json()).state;
    assert.ok(!['JOB_STATE_FAILED', 'JOB_STATE_CANCELLED'].includes(state), state);
    await new Promise((resolve) => setTimeout(resolve, 50));
  }
  const page = await newPage();
  await page.goto(`${server.url}/#/jobs/${job.id}`);
  await waitForSucceeded(page);
  await page.waitForFunction(() => Number(document.querySelector('[data-testid=job-points]').dataset.count) > 0);
  const count = Number(await page.getAttribute('[data-testid=job-points]', 'data-count'));
  assert.ok(count > 4000 && count <= 5000, `plotted ${count} of 8641`);
  assert.match(await page.textContent('#stream-note'), /finished · \d+ samples plotted/);
  await page.waitForSelector('[data-testid=summary-table] tr');
  assert.deepEqual(page.errors, []);
  await page.close();
});

test('while a job runs, its plots span its whole duration', async () => {
  const spec = JSON.parse(readFileSync(join(here, '../../clients/examples/orbit-leo-j2-1day.json'), 'utf8'));
  // About ten seconds of engine work at 1 s steps (as tests/support's long_orbit_spec).
  Object.assign(spec, { name: 'running-plots', duration_s: 200 * 86400, sample_interval_s: 86400 });
  spec.orbit.step_s = 1;
  const submitted = await fetch(server.url + '/v1/jobs', { method: 'POST', body: JSON.stringify(spec) });
  assert.equal(submitted.status, 201);
  const job = await submitted.json();
  const page = await newPage();
  await page.goto(`${server.url}/#/jobs/${job.id}`);
  await page.waitForSelector(`[data-testid=job-state][data-job="${job.id}"].RUNNING`);
  await page.waitForFunction(() => Number(document.querySelector('[data-testid=job-points]').dataset.count) > 1);
  await page.waitForSelector('[data-testid=plots] .plot[data-column=altitude][data-x-max="4800"]');
  // Its progress in per cent (with the time left once 1 % is in: plot_format.test.mjs).
  assert.match(await page.textContent('[data-testid=job-eta]'), /^\d+\.\d %/);
  // Cancelled (or done), so that it leaves the worker to the next tests.
  await page.close();
  await fetch(`${server.url}/v1/jobs/${job.id}:cancel`, { method: 'POST' });
  for (const deadline = Date.now() + 60000; ;) {
    const state = (await (await fetch(`${server.url}/v1/jobs/${job.id}`)).json()).state;
    if (['JOB_STATE_CANCELLED', 'JOB_STATE_SUCCEEDED'].includes(state)) break;
    assert.ok(Date.now() < deadline, `still ${state}`);
    await new Promise((resolve) => setTimeout(resolve, 50));
  }
  assert.deepEqual(page.errors, []);
});

test('a run cancelled while it ran shows its partial samples and offers them for download', async () => {
  const spec = JSON.parse(readFileSync(join(here, '../../clients/examples/orbit-leo-j2-1day.json'), 'utf8'));
  Object.assign(spec, { name: 'cancelled-midway', duration_s: 100 * 86400, sample_interval_s: 120 });
  const submitted = await fetch(server.url + '/v1/jobs', { method: 'POST', body: JSON.stringify(spec) });
  assert.equal(submitted.status, 201);
  const job = await submitted.json();
  const jobNow = async () => (await fetch(`${server.url}/v1/jobs/${job.id}`)).json();
  const deadline = Date.now() + 120000;
  while (Number((await jobNow()).progress || 0) < 0.002) {
    assert.ok(Date.now() < deadline, 'the run made no progress');
    await new Promise((resolve) => setTimeout(resolve, 50));
  }
  await fetch(`${server.url}/v1/jobs/${job.id}:cancel`, { method: 'POST' });
  while ((await jobNow()).state !== 'JOB_STATE_CANCELLED') {
    assert.ok(Date.now() < deadline, 'not cancelled');
    await new Promise((resolve) => setTimeout(resolve, 50));
  }
  const page = await newPage();
  await page.goto(`${server.url}/#/jobs/${job.id}`);
  await page.waitForSelector('#stream-note[data-partial=true]');
  assert.match(await page.textContent('#stream-note'), /partial result · \d+ samples up to where the run stopped/);
  assert.ok(Number(await page.getAttribute('[data-testid=job-points]', 'data-count')) > 0);
  assert.ok(await page.isVisible('[data-testid=download-csv]'));
  const csv = await fetch(server.url + await page.getAttribute('[data-testid=download-csv]', 'href'));
  assert.equal(csv.status, 200);
  assert.match(csv.headers.get('content-disposition'), /-partial\.csv/);
  assert.deepEqual(page.errors, []);
  await page.close();
});

// Counts the pixels of the WebGL canvas that differ from its background: the body and its axes
// were really drawn.
async function litPixels(page) {
  return page.evaluate(() => {
    const gl = document.querySelector('[data-testid=attitude-canvas]');
    const copy = document.createElement('canvas');
    copy.width = gl.width; copy.height = gl.height;
    const ctx = copy.getContext('2d');
    ctx.drawImage(gl, 0, 0);
    const data = ctx.getImageData(0, 0, copy.width, copy.height).data;
    let lit = 0;
    for (let k = 0; k < data.length; k += 4) {
      if (Math.abs(data[k] - 0x0c) + Math.abs(data[k + 1] - 0x11) + Math.abs(data[k + 2] - 0x16) > 30) lit++;
    }
    return lit;
  });
}

test('an attitude job shows the paper-style figures and a live 3D view of the body axes', async () => {
  const page = await newPage({ width: 1500, height: 1100 }, 120000);
  // Figs 9-11: law (17) over 140 days, a sample every 600 s; at half the preset's step the run
  // takes long enough (about 16 s alone) to be watched while it runs.
  await submitPreset(page, 's0-law17-140day', (spec) => { spec.attitude.step_s = 5; });
  await page.waitForSelector('[data-testid=figures-panel]:not([hidden])');
  // Figs 9-11: nine phase variables (angles, rates, momentum), each as the first 4 h and the
  // whole run.
  assert.equal(await page.locator('[data-testid=figures] .plot[data-window=transient] canvas').count(), 9);
  assert.equal(await page.locator('[data-testid=figures] .plot[data-window=whole] canvas').count(), 9);
  assert.match(await page.textContent('[data-testid=figures]'), /Fig\. 11 of the paper: gyrostatic momentum/);
  await page.waitForSelector('[data-testid=attitude-canvas][data-ready=true]');

  // Live: while the job runs, the 3D view follows the newest sample.
  const first = await page.waitForFunction(() => {
    const k = Number(document.querySelector('[data-testid=attitude-canvas]').dataset.sample);
    const running = document.querySelector('[data-testid=job-state]').textContent === 'RUNNING';
    return running && k > 0 ? k : 0;
  }).then((handle) => handle.jsonValue());
  await page.waitForFunction((k) => Number(document.querySelector('[data-testid=attitude-canvas]').dataset.sample) > k, first);
  assert.ok(await litPixels(page) > 2000, 'the body and its axes are drawn');

  await page.waitForSelector('[data-testid=job-state].SUCCEEDED', { timeout: 240000 });
  await page.waitForFunction(() => Number(document.querySelector('[data-testid=job-points]').dataset.count) === 20161);
  // The transient window holds the first 4 h (t = 0, 600, ..., 14400 s); the whole run all.
  const points = await page.locator('[data-testid=figures] .plot[data-figure=gamma]').evaluateAll(
    (nodes) => nodes.map((n) => [n.dataset.window, Number(n.dataset.points)]));
  assert.deepEqual(Object.fromEntries(points), { transient: 25, whole: 20161 });
  // The slider picks any sample: t = 0 is the preset's initial attitude, gamma = delta = beta = 0.
  await page.fill('[data-testid=attitude-time]', '0');
  await page.dispatchEvent('[data-testid=attitude-time]', 'input');
  assert.equal(await page.getAttribute('[data-testid=attitude-canvas]', 'data-angles'), '0.0000,0.0000,0.0000');
  assert.match(await page.textContent('[data-testid=attitude-readout]'), /t = 0\.000 h/);
  // The AEM link serves the CCSDS attitude ephemeris of the run; the links are the formats the
  // server says the job offers (Job.result_formats), so no OEM for an attitude job.
  const aemHref = await page.getAttribute('[data-testid=download-aem]', 'href');
  assert.ok(await page.isVisible('[data-testid=download-aem]'));
  assert.ok(!(await page.isVisible('[data-testid=download-oem]')));
  const aem = await (await fetch(server.url + aemHref)).text();
  assert.match(aem, /^CCSDS_AEM_VERS = 2\.0/);
  assert.match(aem, /STOP_TIME = 2008-02-08T09:10:34\.000/);

  mkdirSync(artifacts, { recursive: true });
  await page.screenshot({ path: join(artifacts, 'dashboard-s0-law17-140day.png'), fullPage: true });
  assert.deepEqual(page.errors, []);
  await page.close();
});

test('inspection jobs show the trajectory in the target frame, the deformation and t*(theta0)', async () => {
  const page = await newPage();
  // Passive flight at theta0*_1 for 30 days, a sample every 10 min.
  await submitPreset(page, 's1-passive-circular-theta-star');
  await waitForSucceeded(page);
  await page.waitForFunction(() => document.querySelector('[data-testid=osk-view]').dataset.points === '4321');
  // The allowed region arrives with the summary: 0.8 x 5 km and 1.2 x 10 km.
  await page.waitForFunction(() => document.querySelector('[data-testid=osk-view]').dataset.region === '4000,12000');
  const deformation = page.locator('[data-testid=plots] .plot[data-column=deformation]');
  assert.equal(await deformation.locator('canvas').count(), 1);
  assert.match(await deformation.textContent(), /threshold 0\.05/);
  mkdirSync(artifacts, { recursive: true });
  await page.screenshot({ path: join(artifacts, 'dashboard-s1-passive.png'), fullPage: true });

  // A theta scan is plotted against theta0 (and, when asked, with the Moon on the same chart).
  await submitPreset(page, 's1-fig-2-14');
  await waitForSucceeded(page);
  await page.waitForFunction(() => Number(document.querySelector('[data-testid=job-points]').dataset.count) === 144);
  const scan = page.locator('[data-testid=plots] .plot[data-column=t_star]');
  assert.match(await scan.textContent(), /theta0 \[deg\]/);
  assert.ok(await page.locator('#osk-panel').isHidden());
  await page.screenshot({ path: join(artifacts, 'dashboard-s1-fig-2-14.png'), fullPage: true });

  // Monte Carlo: the histogram and F(t*) of both cycles, fed as units of 8 trials commit (200
  // trials here), then from the merged result; the campaign's units as a strip of cells.
  await submitPreset(page, 's1-mc-circular-a10km', (spec) => { spec.inspection.monte_carlo.runs = 200; });
  await waitForSucceeded(page);
  await page.waitForFunction(() => document.querySelector('[data-testid=mc-histogram]').dataset.trials === '200');
  await page.waitForFunction(() => document.querySelector('[data-testid=unit-count]').textContent === '25 of 25 units in');
  assert.ok(await page.locator('[data-testid=unit-cells]').isVisible());
  assert.match(await page.textContent('#mc-legend'), /position \(200 trials\).*velocity \(200 trials\)/);
  // Drawn as SVG: round bins in the unit the values read in, the quantiles marked; the median it
  // marks is the summary's (the same nearest-rank rule), and t* by run index is not plotted.
  const histogram = page.locator('[data-testid=mc-histogram]');
  assert.match(await histogram.getAttribute('data-unit'), /^(s|min|h|d)$/);
  assert.ok(Number(await histogram.getAttribute('data-bins')) >= 10);
  assert.ok(await histogram.locator('svg rect').count() > 10);
  assert.equal(await page.locator('[data-testid=mc-cdf] svg line[stroke-dasharray], [data-testid=mc-cdf] svg g[stroke-dasharray] line').count(), 6);
  await page.waitForSelector('[data-testid=summary-table] tr');
  const summaryMedian = await page.textContent('[data-testid=summary-table] tr[data-metric=t_star_median_position] td:nth-child(2)');
  assert.ok(summaryMedian, 'the summary has t_star_median_position');
  // The summary by its structure: a section per cycle, each histogram one row of its 20 bins.
  assert.deepEqual(await page.locator('[data-testid=summary-table] tr.summary-group').evaluateAll((rows) => rows.map((r) => r.dataset.group)),
    ['', 'position', 'velocity']);
  assert.equal(await page.locator('[data-testid=summary-table] tr[data-series=t_star_histogram]').count(), 2);
  assert.equal(await page.getAttribute('[data-testid=summary-table] tr[data-series=t_star_histogram][data-group=position]', 'data-count'), '20');
  assert.equal(await page.locator('[data-testid=summary-table] tr[data-metric=t_star_histogram_3_position]').count(), 0);
  assert.equal(await page.textContent('[data-testid=summary-table] tr[data-metric=t_star_median_position] td'), 't_star_median');
  assert.ok(Math.abs(Number(await histogram.getAttribute('data-median-days')) / Number(summaryMedian) - 1) < 1e-6);
  assert.equal(await page.locator('[data-testid=plots] .plot').count(), 0);
  const [svgFile] = await Promise.all([page.waitForEvent('download'), page.click('[data-testid=mc-svg][data-plot=mc-histogram]')]);
  assert.match(svgFile.suggestedFilename(), /^j[0-9a-f]+-mc-histogram\.svg$/);
  assert.match(readFileSync(await svgFile.path(), 'utf8'), /^<\?xml[^]*<svg[^]*<rect/);
  await page.screenshot({ path: join(artifacts, 'dashboard-s1-mc.png'), fullPage: true });

  // Figs 2.12-2.13: every disturbance's acceleration on one log chart, every t* on another.
  await submitPreset(page, 's1-fig-2-12-13');
  await waitForSucceeded(page);
  await page.waitForFunction(() => Number(document.querySelector('[data-testid=job-points]').dataset.count) === 15);
  const accel = page.locator('[data-testid=plots] .plot[data-column="accel_j2_a0.5km"]');
  assert.match(await accel.textContent(), /mean differential acceleration.*altitude \[km\]/s);
  assert.match(await accel.textContent(), /accel_moon.*accel_drag_dsigma0\.003/s);
  const tStar = page.locator('[data-testid=plots] .plot[data-column="t_star_j2_a0.5km"]');
  assert.match(await tStar.textContent(), /t_star_moon.*t_star_drag_dsigma0\.00094/s);
  await page.screenshot({ path: join(artifacts, 'dashboard-s1-fig-2-12-13.png'), fullPage: true });

  // Figs 2.8-2.11: rho*max and rho*min of every start on one chart against theta0.
  await submitPreset(page, 's1-fig-2-8');
  await waitForSucceeded(page);
  const sizes = page.locator('[data-testid=plots] .plot[data-column=rho_max_x1km]');
  await sizes.waitFor();
  assert.match(await sizes.textContent(), /rho\*max \(solid\).*rho_min_x5km/s);

  // Figs 2.1, 2.5-2.7: a family of nominal trajectories drawn together in the target frame.
  await submitPreset(page, 's1-fig-2-6');
  await waitForSucceeded(page);
  await page.waitForFunction(() => document.querySelector('[data-testid=osk-view]').dataset.members === '8');
  await page.screenshot({ path: join(artifacts, 'dashboard-s1-fig-2-6.png'), fullPage: true });
  assert.deepEqual(page.errors, []);
  await page.close();
});

test('chapter-3 and chapter-4 jobs show their cases side by side and the thesis-style table', async () => {
  const page = await newPage();
  await submitPreset(page, 's1-table-4-7');
  await waitForSucceeded(page);
  // One chart per quantity with every case on it: LQR against SDRE for each N.
  const dx = page.locator('[data-testid=plots] .plot[data-column=dx_lqr_n6]');
  await dx.waitFor();
  assert.match(await dx.textContent(), /dx: lqr_n6 \/ sdre_n6.*dx_sdre_n4/s);
  assert.equal(await page.locator('[data-testid=plots] .plot[data-column=u_x_lqr_n6]').count(), 1);
  await page.waitForFunction(() => document.querySelector('[data-testid=osk-view]').dataset.members === '6');
  // The summary as the thesis prints its tables: metrics by row, cases by column.
  const table = page.locator('[data-testid=case-table]');
  await table.waitFor({ state: 'visible' });
  assert.equal(await table.locator('tr').first().locator('th').count(), 2 + 6);
  const deltaV = table.locator('tr', { hasText: 'delta_v' }).first();
  assert.match(await deltaV.textContent(), /m\/s.*0\.06/s);
  mkdirSync(artifacts, { recursive: true });
  await page.screenshot({ path: join(artifacts, 'dashboard-s1-table-4-7.png'), fullPage: true });

  // Chapter 3: four correction points side by side, every impulse ringed on its trajectory.
  await submitPreset(page, 's1-table-3-1');
  await waitForSucceeded(page);
  await page.waitForFunction(() => document.querySelector('[data-testid=osk-view]').dataset.impulses === '40', null,
                             { timeout: 240000 });
  const used = page.locator('[data-testid=plots] .plot[data-column="delta_v_used_theta47.5"]');
  assert.match(await used.textContent(), /delta_v_used: theta47\.5 \/ theta132\.5.*delta_v_used_theta312\.5/s);
  const impulses = page.locator('[data-testid=case-table] tr', { hasText: 'impulses' }).first();
  assert.match(await impulses.textContent(), /10.*10.*10.*10/s);
  await page.screenshot({ path: join(artifacts, 'dashboard-s1-table-3-1.png'), fullPage: true });
  assert.deepEqual(page.errors, []);
  await page.close();
});

// A store written before results said their structure (tests/data/store-schema3, with the
// structure fields cleared from its results as they were then): the case jobs still pivot by
// case, decoded from the spec's labels and the names.
test('case results stored before they carried groups still show their cases side by side', async () => {
  const fixture = join(here, '..', 'data', 'store-schema3');
  const jobs = JSON.parse(readFileSync(join(fixture, 'jobs.json'), 'utf8'));
  const dataDir = mkdtempSync(join(tmpdir(), 'orbitlab-e2e-old-'));
  copyFileSync(join(fixture, 'orbitlab.db'), join(dataDir, 'orbitlab.db'));
  execFileSync('/usr/bin/python3', [join(here, '..', 'support', 'strip_result_structure.py'), join(dataDir, 'orbitlab.db')]);
  const old = await startServer({ dataDir });
  const page = await newPage();
  try {
    const result = await (await fetch(`${old.url}/v1/jobs/${jobs.continuous_control.id}/result`)).json();
    assert.ok(result.columns.every((c) => !c.group), 'the result is stored without groups');
    await page.goto(`${old.url}/#/jobs/${jobs.continuous_control.id}`);
    const table = page.locator('[data-testid=case-table]');
    await table.waitFor({ state: 'visible' });
    assert.match(await table.locator('tr').first().textContent(), /tk1.*tk2.*tk3/s);
    assert.match(await table.locator('tr', { hasText: 'delta_v' }).first().textContent(), /m\/s/);
    assert.equal(await page.locator('[data-testid=plots] .plot[data-column=dx_tk1]').count(), 1);
    assert.deepEqual(page.errors, []);
  } finally {
    await page.close();
    await old.stop();
  }
});

// A test with a page of its own, closed after it (after its screenshot, when it fails).
function pageTest(title, body) {
  test(title, async () => {
    const page = await newPage();
    await body(page);
    await page.close();
  });
}

// Waits until the job table lists exactly these ids, in this order.
async function waitForListed(page, want) {
  await page.waitForFunction((ids) => {
    const rows = [...document.querySelectorAll('[data-testid=job-table] tbody tr')].map((r) => r.dataset.jobId);
    return JSON.stringify(rows) === JSON.stringify(ids);
  }, want);
}

pageTest('runs are filtered by name and kind, their spec downloaded, edited and resubmitted, and deleted', async (page) => {
  const name = `e2e-manage-${Date.now()}`;
  await submitPreset(page, 'orbit-leo-two-body-1orbit', (spec) => { spec.name = name; });
  await waitForSucceeded(page);
  const first = page.url().split('/').pop();
  // The spec downloads as the JSON the job was accepted with.
  const [download] = await Promise.all([page.waitForEvent('download'), page.click('[data-testid=download-spec]')]);
  assert.equal(download.suggestedFilename(), `${first}-spec.json`);
  const spec = JSON.parse(readFileSync(await download.path(), 'utf8'));
  assert.equal(spec.name, name);
  assert.ok(spec.orbit, 'an orbit spec');
  // Edit and resubmit: the editor holds that spec; changed, it is a new job.
  await page.click('[data-testid=edit-button]');
  await page.waitForSelector('#jobs-view:not([hidden])');
  const edited = JSON.parse(await page.inputValue('[data-testid=spec-editor]'));
  assert.deepEqual(edited, spec);
  edited.name = `${name}-again`;
  edited.duration_s = spec.duration_s / 2;
  await page.fill('[data-testid=spec-editor]', JSON.stringify(edited, null, 2));
  await page.click('[data-testid=submit-button]');
  await page.waitForURL(/#\/jobs\/j[0-9a-f]+$/);
  await waitForSucceeded(page);
  const second = page.url().split('/').pop();
  assert.notEqual(second, first);
  // The list, filtered by the server: a name prefix, a longer one, a kind.
  await page.goto(server.url + '/#/');
  await page.fill('[data-testid=name-filter]', name);
  await waitForListed(page, [second, first]);
  await page.fill('[data-testid=name-filter]', `${name}-again`);
  await waitForListed(page, [second]);
  await page.selectOption('[data-testid=kind-filter]', 'inspection');
  await waitForListed(page, []);
  await page.selectOption('[data-testid=kind-filter]', 'orbit');
  await page.fill('[data-testid=name-filter]', name);
  await waitForListed(page, [second, first]);
  mkdirSync(artifacts, { recursive: true });
  await page.screenshot({ path: join(artifacts, 'dashboard-filtered-list.png'), fullPage: true });
  // Delete the first: asked once more, then gone from the server and the list.
  await page.goto(`${server.url}/#/jobs/${first}`);
  await waitForSucceeded(page);
  await page.click('[data-testid=delete-button]');
  await page.click('[data-testid=delete-yes]');
  await page.waitForFunction((id) => {
    const note = document.querySelector('[data-testid=list-note]');
    return !note.hidden && note.textContent.includes(id);
  }, first);
  assert.equal((await fetch(`${server.url}/v1/jobs/${first}`)).status, 404);
  await waitForListed(page, [second]);
  assert.deepEqual(page.errors, []);
});

pageTest('two finished runs are compared: overlaid on the union of their samples, summaries side by side, by a URL', async (page) => {
  const name = `e2e-compare-${Date.now()}`;
  // The same orbit sampled every 30 s and, a little higher, every 45 s.
  await submitPreset(page, 'orbit-leo-two-body-1orbit', (spec) => { spec.name = `${name}-a`; });
  await waitForSucceeded(page);
  const a = page.url().split('/').pop();
  await submitPreset(page, 'orbit-leo-two-body-1orbit', (spec) => {
    spec.name = `${name}-b`;
    spec.sample_interval_s = 45;
    spec.orbit.apogee_altitude_km = 460;
  });
  await waitForSucceeded(page);
  const b = page.url().split('/').pop();
  await page.goto(server.url + '/#/');
  await page.fill('[data-testid=name-filter]', name);
  await waitForListed(page, [b, a]);
  assert.equal(await page.isDisabled('[data-testid=compare-button]'), true);
  await page.check(`[data-testid=job-table] tr[data-job-id="${a}"] [data-testid=compare-box]`);
  await page.check(`[data-testid=job-table] tr[data-job-id="${b}"] [data-testid=compare-box]`);
  assert.match(await page.textContent('[data-testid=compare-pick]'), /2 orbit jobs picked/);
  await page.click('[data-testid=compare-button]');
  await page.waitForURL(new RegExp(`#/compare/${a},${b}$`));
  const check = async () => {
    const plot = page.locator('[data-testid=compare-plots] .plot[data-column=altitude]');
    await plot.waitFor();
    // 187 samples every 30 s and 125 every 45 s over 5580 s share the 63 multiples of 90 s.
    assert.equal(await plot.getAttribute('data-points'), String(187 + 125 - 63));
    assert.equal(await plot.getAttribute('data-values'), '187,125');
    assert.equal(await plot.locator('.u-legend .u-series').count(), 3);  // x and the two runs
    const rows = page.locator('[data-testid=compare-summary] tr[data-metric]');
    assert.ok(await rows.count() > 3);
    // The higher orbit's elements differ: those rows are marked, with B - A.
    const differing = page.locator('[data-testid=compare-summary] tr.differs');
    assert.ok(await differing.count() > 0);
    const cells = await differing.first().locator('td').allTextContents();
    assert.notEqual(cells[4], '');
  };
  await check();
  mkdirSync(artifacts, { recursive: true });
  await page.screenshot({ path: join(artifacts, 'dashboard-compare.png'), fullPage: true });
  // The URL reopens the comparison.
  await page.reload();
  await check();
  // A link naming one job says what a comparison takes.
  await page.goto(`${server.url}/#/compare/${a}`);
  await page.waitForFunction(() => /2 to 4 jobs/.test(document.querySelector('[data-testid=compare-error]').textContent));
  assert.deepEqual(page.errors, []);
});

pageTest('a result over an abscissa is read back as a table, equal to its CSV', async (page) => {
  // Table 2.1: y_dot0 for five x0 at two altitudes.
  await submitPreset(page, 's1-table-2-1');
  await waitForSucceeded(page);
  const table = page.locator('[data-testid=result-table]');
  await table.locator('td').first().waitFor();
  const rows = await table.locator('tr').evaluateAll((trs) => trs.map((tr) => [...tr.children].map((c) => c.dataset.value ?? c.textContent)));
  const header = rows.find((r) => r[0].startsWith('x0'));
  assert.ok(header, JSON.stringify(rows[0]));
  const body = rows.filter((r) => r !== header && r.length === header.length && !r[0].startsWith('x0'));
  assert.equal(body.length, 5);
  // Every cell is the CSV's number (the CSV has the abscissa first, then the same columns).
  const csv = (await (await fetch(server.url + await page.getAttribute('[data-testid=table-csv]', 'href'))).text()).trim().split('\n');
  assert.equal(csv.length, 1 + 5);
  csv.slice(1).forEach((line, i) => {
    line.split(',').forEach((cell, k) => assert.ok(Math.abs(Number(cell) - Number(body[i][k])) <= 1e-12 * Math.max(1, Math.abs(Number(cell))),
      `row ${i} column ${k}: ${cell} vs ${body[i][k]}`));
  });
  // A table job has no summary: no empty heading.
  assert.equal(await page.isVisible('#summary-panel'), false);
  mkdirSync(artifacts, { recursive: true });
  await page.screenshot({ path: join(artifacts, 'dashboard-s1-table-2-1.png'), fullPage: true });
  assert.deepEqual(page.errors, []);
});

// A data: link's CSV as rows of cells (the dashboard's per-table downloads; no cell is quoted here).
const csvOfLink = async (link) => decodeURIComponent((await link.getAttribute('href')).replace(/^data:text\/csv;charset=utf-8,/, ''))
  .trim().split('\n').map((line) => line.split(','));

pageTest('summaries read as tables: an analysis\'s gains and roots, flags as yes/no, capped t* as "> d", each table as CSV', async (page) => {
  // Section 6's law-19 analysis: its result is its summary, so no plots and no samples CSV.
  await submitPreset(page, 's0-law19-analysis');
  await waitForSucceeded(page);
  const roots = page.locator('[data-testid=summary-table] table.series-table[data-series="q2_root_re q2_root_im"]');
  await roots.waitFor();
  const id = page.url().split('/').pop();
  const result = await (await fetch(`${server.url}/v1/jobs/${id}/result`)).json();
  const byName = new Map(result.summary.map((m) => [m.name, m]));
  const cells = await roots.locator('tr').evaluateAll((trs) => trs.map((tr) => [...tr.children].map((c) => c.textContent)));
  assert.deepEqual(cells[0], ['#', 'q2_root_re [1/s]', 'q2_root_im [1/s]']);
  const q2 = result.summary.filter((m) => m.series === 'q2_root_re');
  assert.equal(cells.length, 1 + q2.length);
  // Each row is root k of Q2: the real and imaginary parts the result holds (paper: -2.01e-4 +- 1.13e-3 i, ...).
  cells.slice(1).forEach(([k, re, im]) => {
    assert.ok(Math.abs(Number(re) / byName.get(`q2_root${k}_re`).value - 1) < 1e-4, `root ${k}: ${re}`);
    assert.ok(Math.abs(Number(im) - byName.get(`q2_root${k}_im`).value) <= 1e-4 * Math.abs(byName.get(`q2_root${k}_im`).value) + 1e-12);
  });
  assert.ok(cells.slice(1).some(([, , im]) => Math.abs(Number(im)) > 1e-3), 'the oscillating pair is there');
  const gains = page.locator('[data-testid=summary-table] table.series-table[data-series="k_omega k_h k_a"]');
  assert.deepEqual(await gains.locator('tr').evaluateAll((trs) => trs.map((tr) => tr.children[0].textContent)), ['#', '1', '2', '3']);
  // k_omega3 = 721.26 N m s by the synthesis (the preprint's value)
  assert.ok(Math.abs(Number(await gains.locator('tr').nth(3).locator('td').nth(1).textContent()) - 721.26) < 0.01);
  // Its CSV: a row per root, the same numbers unrounded.
  const rootsCsv = await csvOfLink(page.locator('[data-testid=summary-table] tr.summary-block',
    { has: page.locator('table.series-table[data-series="q2_root_re q2_root_im"]') }).locator('a.csv-link'));
  assert.deepEqual(rootsCsv[0], ['index', 'q2_root_re', 'q2_root_im']);
  rootsCsv.slice(1).forEach(([k, re]) => assert.equal(Number(re), byName.get(`q2_root${k}_re`).value));
  assert.equal(await page.isVisible('#plots-panel'), false);
  assert.equal(await page.isVisible('[data-testid=download-csv]'), false);
  assert.equal(await page.isVisible('[data-testid=download-summary-csv]'), true);

  // A passive flight cut at one day while still inside (1.5): t* "> 1" day, its flag "no".
  await submitPreset(page, 's1-passive-circular-theta-star', (spec) => { spec.duration_s = 86400; });
  await waitForSucceeded(page);
  const tStar = page.locator('[data-testid=summary-table] tr[data-metric=t_star]');
  await tStar.waitFor();
  assert.equal(await tStar.getAttribute('data-kind'), 'lower_bound');
  assert.equal(await tStar.locator('td').nth(1).textContent(), '> 1');
  assert.equal(await page.textContent('[data-testid=summary-table] tr[data-metric=t_star_reached] td:nth-child(2)'), 'no');
  assert.match(await page.textContent('[data-testid=summary-table] tr[data-metric=deformation_measure] td:nth-child(2)'),
    /^(centre drift|revolution size) \([12]\.0+\)$/);

  // Monte Carlo cycles: a section each with its CSV; F(t*) a table at its durations.
  await submitPreset(page, 's1-mc-circular-a10km', (spec) => { spec.inspection.monte_carlo.runs = 24; });
  await waitForSucceeded(page);
  const cdf = page.locator('[data-testid=summary-table] tr.summary-block[data-group=position] table[data-series=t_star_cdf]');
  await cdf.waitFor();
  assert.deepEqual(await cdf.locator('tr').evaluateAll((trs) => trs.map((tr) => tr.children[0].textContent)),
    ['at [days]', '0.25', '0.5', '1', '2', '5', '10']);
  const section = await csvOfLink(page.locator('[data-testid=summary-table] tr.summary-group[data-group=velocity] a.csv-link'));
  assert.deepEqual(section[0], ['name', 'value', 'unit', 'group', 'quantity', 'series', 'index', 'value_name', 'value_kind', 'at', 'at_unit']);
  assert.ok(section.length > 30 && section.slice(1).every((r) => r[3] === 'velocity'), 'the velocity cycle\'s metrics, all of them');
  const mcId = page.url().split('/').pop();
  const serverCsv = await (await fetch(`${server.url}/v1/jobs/${mcId}/result?format=summary_csv`)).text();
  for (const row of section.slice(1)) assert.ok(serverCsv.includes(`${row[0]},`), `${row[0]} is in the server's summary CSV`);
  mkdirSync(artifacts, { recursive: true });
  await page.screenshot({ path: join(artifacts, 'dashboard-summary-tables.png'), fullPage: true });
  assert.deepEqual(page.errors, []);
});

test('an invalid spec shows the field errors inline and submits nothing', async () => {
  const page = await newPage();
  await openDashboard(page);
  const before = (await (await fetch(server.url + '/v1/jobs')).json()).jobs.length;
  await page.fill('[data-testid=spec-editor]', JSON.stringify({
    duration_s: -5, sample_interval_s: 60,
    orbit: { semi_major_axis_km: 7000, eccentricity: 1.3 },
  }));
  await page.click('[data-testid=submit-button]');
  const error = page.locator('[data-testid=submit-error]');
  await error.waitFor({ state: 'visible' });
  const text = await error.textContent();
  assert.match(text, /^The spec has \d+ errors:/);
  // Each field's error once (the message used to repeat them above the list).
  assert.equal(text.split('orbit.eccentricity').length - 1, 1, text);
  assert.equal(text.split('duration_s').length - 1, 1, text);
  // A field's path selects it in the editor.
  await page.click('[data-testid=submit-error] .field-path >> text=orbit.eccentricity');
  assert.equal(await page.evaluate(() => {
    const editor = document.querySelector('[data-testid=spec-editor]');
    return editor.value.slice(editor.selectionStart, editor.selectionEnd);
  }), '"eccentricity"');
  await page.fill('[data-testid=spec-editor]', '{ not json');
  await page.click('[data-testid=submit-button]');
  await page.waitForFunction(() => /not valid JSON/.test(document.querySelector('[data-testid=submit-error]').textContent));
  const afterCount = (await (await fetch(server.url + '/v1/jobs')).json()).jobs.length;
  assert.equal(afterCount, before);
  await page.close();
});

test('on a server with tokens the page asks for one, then shows only that tenant\'s jobs', async () => {
  const dir = mkdtempSync(join(tmpdir(), 'orbitlab-e2e-tokens-'));
  const sha = (t) => createHash('sha256').update(t).digest('hex');
  writeFileSync(join(dir, 'tokens.json'), JSON.stringify([
    { tenant: 'red', token_sha256: sha('red-e2e-token') },
    { tenant: 'blue', token_sha256: sha('blue-e2e-token') },
  ]));
  const guarded = await startServer({ args: ['--workers', '1', '--tokens', join(dir, 'tokens.json')] });
  try {
    // A job of another tenant, submitted over REST.
    const blue = await (await fetch(guarded.url + '/v1/jobs', {
      method: 'POST',
      headers: { Authorization: 'Bearer blue-e2e-token', 'Content-Type': 'application/json' },
      body: JSON.stringify({ name: 'blue-only', duration_s: 600, sample_interval_s: 60,
        orbit: { perigee_altitude_km: 400, apogee_altitude_km: 400, inclination_deg: 51.6 } }),
    })).json();
    assert.match(blue.id, /^j[0-9a-f]+$/);

    const page = await newPage();
    await page.goto(guarded.url + '/');
    await page.waitForFunction(() => document.querySelector('[data-testid=token-panel]').open);
    assert.match(await page.textContent('[data-testid=token-error]'), /access token is required/);
    await page.fill('[data-testid=token-input]', 'red-e2e-token');
    await page.click('[data-testid=token-use]');
    await page.waitForFunction(() => document.querySelector('[data-testid=token-who]').textContent === 'red');
    await page.waitForFunction(() => document.querySelector('[data-testid=preset-select]').options.length > 1);
    await page.selectOption('[data-testid=preset-select]', 'orbit-leo-j2-1day');
    await page.click('[data-testid=submit-button]');
    await page.waitForURL(/#\/jobs\/j[0-9a-f]+$/);
    // The live stream (EventSource, token in the query) delivers every sample.
    await waitForSucceeded(page);
    await page.waitForFunction(() => Number(document.querySelector('[data-testid=job-points]').dataset.count) === 1441);
    const csvHref = await page.getAttribute('[data-testid=download-csv]', 'href');
    assert.equal((await fetch(guarded.url + csvHref)).status, 200);
    const redJob = page.url().split('/').pop();
    await page.goto(guarded.url + '/#/');
    await page.waitForSelector(`[data-testid=job-table] tr[data-job-id="${redJob}"]`);
    assert.equal(await page.locator(`[data-testid=job-table] tr[data-job-id="${blue.id}"]`).count(), 0);
    // Forgetting the token leaves no access.
    await page.click('[data-testid=token-who]');
    await page.click('[data-testid=token-forget]');
    await page.waitForFunction(() => document.querySelector('[data-testid=token-who]').textContent === 'no access');
    assert.deepEqual(page.errors, []);
  } finally {
    await guarded.stop();
  }
});
