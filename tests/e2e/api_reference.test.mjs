// The API described (#18 item 3): the server's /v1/openapi.json is a valid OpenAPI 3 document by
// @apidevtools/swagger-parser (schema and $ref checks), every path it lists is routed by the live
// server, and the dashboard's API reference page (/docs/, Swagger UI vendored from npm) draws
// one block per operation in Debian's headless Chromium, with no page errors, and its "Try it
// out" submits the example job to the server.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import SwaggerParser from '@apidevtools/swagger-parser';
import { launchChromium } from './browser.mjs';
import { startServer } from '../support/server.mjs';

let server;
let browser;
let document;

before(async () => {
  server = await startServer();
  const response = await fetch(server.url + '/v1/openapi.json');
  assert.equal(response.status, 200);
  document = await response.json();
});

after(async () => {
  await browser?.close();
  await server?.stop();
});

const operations = (doc) => Object.entries(doc.paths)
  .flatMap(([path, item]) => Object.keys(item).map((method) => ({ path, method })));

test('the document is valid OpenAPI 3 and its references resolve', async () => {
  assert.match(document.openapi, /^3\.0\./);
  // validate() checks the document against the OpenAPI 3.0 schema, then dereferences every $ref.
  const api = await SwaggerParser.validate(structuredClone(document));
  assert.equal(api.info.title, 'orbitlab');
  const submit = api.paths['/v1/jobs'].post;
  assert.ok(submit.requestBody.content['application/json'].schema.properties.orbit,
    'the JobSpec schema is reached through its reference');
  assert.ok(operations(document).length >= 14);
});

test('every path of the document is a route of the server', async () => {
  for (const { path, method } of operations(document)) {
    const url = server.url + path.replace(/\{[^}]+\}/g, 'x');
    const response = await fetch(url, { method: method.toUpperCase(), body: method === 'post' ? '{}' : undefined });
    const text = await response.text();
    assert.ok(!text.includes('no route'), `${method} ${path}: ${response.status} ${text}`);
  }
});

test('the API reference page draws every operation', async () => {
  browser = await launchChromium();
  const page = await browser.newPage();
  page.setDefaultTimeout(90000);
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  const outside = [];
  page.on('request', (r) => { if (!r.url().startsWith(server.url) && !r.url().startsWith('data:')) outside.push(r.url()); });
  await page.goto(server.url + '/');
  await page.click('[data-testid=api-docs-link]');
  await page.waitForURL(/\/docs\/$/);
  await page.waitForSelector('.opblock');
  const count = await page.locator('.opblock').count();
  assert.equal(count, operations(document).length);
  assert.match(await page.locator('.info .title').innerText(), /orbitlab/);
  // Opening an operation shows its parameters from the document.
  await page.click('#operations-jobs-getJobResult .opblock-summary');
  await page.waitForSelector('#operations-jobs-getJobResult tr[data-param-name="format"]');
  // "Try it out" on submitJob sends the preset example to this server and shows the 201.
  await page.click('#operations-jobs-submitJob .opblock-summary');
  await page.click('#operations-jobs-submitJob .try-out__btn');
  await page.click('#operations-jobs-submitJob .execute');
  await page.waitForSelector('#operations-jobs-submitJob .live-responses-table tbody .response-col_status');
  assert.match(await page.locator('#operations-jobs-submitJob .live-responses-table tbody .response-col_status').first().innerText(), /201/);
  assert.deepEqual(errors, []);
  assert.deepEqual(outside, [], 'the page loads nothing from outside the server');
  // /docs without its slash comes to the same page.
  const moved = await fetch(server.url + '/docs', { redirect: 'manual' });
  assert.equal(moved.status, 301);
  assert.equal(moved.headers.get('location'), '/docs/');
});
