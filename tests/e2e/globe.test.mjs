// The globe in headless Chromium: an orbit job's CZML export loaded by the dashboard's CesiumJS
// (the vendored build, offline): the craft, its ground track and start marker drawn over the
// Natural Earth II imagery, and what Cesium read of the file equal to the file. Any request to
// an address other than the server's loopback one fails the test (a globe that needs the
// network would be blank here and elsewhere). A screenshot is kept in $ORBITLAB_ARTIFACTS.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { mkdirSync, readFileSync } from 'node:fs';
import { join, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';
import { launchChromium } from './browser.mjs';
import { startServer } from '../support/server.mjs';

const here = dirname(fileURLToPath(import.meta.url));
const artifacts = process.env.ORBITLAB_ARTIFACTS || join(here, 'artifacts');
const examples = join(here, '..', '..', 'clients', 'examples');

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

async function submit(name, edit) {
  const spec = JSON.parse(readFileSync(join(examples, `${name}.json`), 'utf8'));
  edit?.(spec);
  const response = await fetch(`${server.url}/v1/jobs`, {
    method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(spec),
  });
  assert.equal(response.status, 201);
  return (await response.json()).id;
}

test('an orbit job on the globe: CZML loaded by CesiumJS, offline', async () => {
  const id = await submit('orbit-leo-j2-1day', (spec) => { spec.duration_s = 6 * 3600; });
  const page = await browser.newPage({ viewport: { width: 1400, height: 1200 } });
  page.setDefaultTimeout(180000);
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  const offsite = [];
  const served = new URL(server.url).host;
  await page.route('**/*', (route) => {
    const url = new URL(route.request().url());
    if (url.protocol === 'data:' || url.protocol === 'blob:' || url.host === served) return route.continue();
    offsite.push(url.href);
    return route.abort();
  });

  try {
    await showsTheGlobe(page, id);
  } finally {
    mkdirSync(artifacts, { recursive: true });
    const panel = page.locator('#globe-panel');
    await (await panel.isVisible() ? panel : page).screenshot({ path: join(artifacts, 'dashboard-globe.png') });
  }
  assert.deepEqual(offsite, [], 'requests off the loopback server');
  assert.deepEqual(errors, []);
  await page.close();
});

async function showsTheGlobe(page, id) {
  await page.goto(`${server.url}/#/jobs/${id}`);
  await page.waitForSelector(`[data-testid=job-state][data-job="${id}"].SUCCEEDED`, { timeout: 240000 });
  await page.click('[data-testid=globe-button]');
  await page.waitForSelector('[data-testid=globe][data-ready=true]');

  const globe = await page.$eval('[data-testid=globe]', (g) => ({ ...g.dataset }));
  assert.equal(globe.craft, id);
  assert.ok(Number(globe.entities) >= 1);
  assert.equal(Number(globe.spanS), 6 * 3600);
  assert.ok(Number(globe.trackPoints) >= 360, globe.trackPoints);
  // Cesium's reading of the first position (INERTIAL = GCRF, metres) is the file's.
  const czml = await (await fetch(`${server.url}/v1/jobs/${id}/result?format=czml`)).json();
  const [, x, y, z] = czml[1].position.cartesian;
  const read = globe.startInertialM.split(',').map(Number);
  for (const [k, v] of [x, y, z].entries()) assert.ok(Math.abs(read[k] - v) < 1, `axis ${k}: ${read[k]} vs ${v}`);

  // The imagery was drawn: a blank or single-colour globe has few distinct colours.
  const colours = await page.evaluate(() => {
    const gl = document.querySelector('[data-testid=globe] canvas');
    const copy = document.createElement('canvas');
    copy.width = gl.width; copy.height = gl.height;
    const ctx = copy.getContext('2d');
    ctx.drawImage(gl, 0, 0);
    const data = ctx.getImageData(0, 0, copy.width, copy.height).data;
    const seen = new Set();
    for (let k = 0; k < data.length; k += 16) seen.add((data[k] >> 3) << 10 | (data[k + 1] >> 3) << 5 | (data[k + 2] >> 3));
    return seen.size;
  });
  assert.ok(colours > 200, `only ${colours} distinct colours on the globe`);
  assert.ok(await page.isVisible('.cesium-timeline-main'), 'the time slider');
}
