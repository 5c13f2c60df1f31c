// The dashboard's tick labels and progress text (web/plot_format.js), in Node: ticks readable at
// any magnitude, no "-0", no two neighbouring ticks printed alike; progress with the time left.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import {
  tickLabels, logTickLabels, progressText, niceStep, ticksUpTo, timeUnitForDays, quantile,
} from '../../web/plot_format.js';

const distinct = (labels) => labels.every((l, k) => k === 0 || l !== labels[k - 1]);

test('small control accelerations get their digits, not 0, 0, -0, -0', () => {
  const labels = tickLabels([-2e-6, -1e-6, -1e-22, 1e-6, 2e-6]);
  assert.deepEqual(labels, ['-2×10⁻⁶', '-1×10⁻⁶', '0', '1×10⁻⁶', '2×10⁻⁶']);
});

test('ordinary values keep as many decimals as the step needs', () => {
  assert.deepEqual(tickLabels([6795.3, 6795.35, 6795.4]), ['6795.30', '6795.35', '6795.40']);
  assert.deepEqual(tickLabels([0, 2.5, 5, 7.5]), ['0.0', '2.5', '5.0', '7.5']);
  assert.deepEqual(tickLabels([0.002, 0.003, 0.004]), ['0.002', '0.003', '0.004']);
  assert.deepEqual(tickLabels([-0.5, 0, 0.5]), ['-0.5', '0.0', '0.5']);
});

test('large and tiny magnitudes share a power of ten', () => {
  assert.deepEqual(tickLabels([0, 2e7, 4e7]), ['0', '2×10⁷', '4×10⁷']);
  assert.deepEqual(tickLabels([1.5e-12, 2e-12, 2.5e-12]), ['1.5×10⁻¹²', '2.0×10⁻¹²', '2.5×10⁻¹²']);
  for (const ticks of [[1e-9, 1.1e-9, 1.2e-9], [123456789, 123456790, 123456791], [-3e-5, -2e-5, -1e-5]]) {
    assert.ok(distinct(tickLabels(ticks)), tickLabels(ticks).join(' '));
  }
});

test('gaps stay empty and a log axis reads in powers of ten', () => {
  assert.deepEqual(tickLabels([null, 1, 2]), ['', '1', '2']);
  assert.deepEqual(logTickLabels([1e-13, 1e-12, 1, 10, 100, 2e-3]), ['10⁻¹³', '10⁻¹²', '1', '10¹', '10²', '2×10⁻³']);
});

test('progress reads in per cent, then with the time left at the rate so far, then the wall time', () => {
  const t0 = Date.UTC(2026, 11, 17, 12, 0, 0);
  const running = (progress, seconds) => progressText({ state: 'JOB_STATE_RUNNING', progress, started_unix_ms: String(t0) }, t0 + 1000 * seconds);
  assert.equal(progressText({ state: 'JOB_STATE_QUEUED' }, t0), '');
  assert.equal(running(0.005, 10), '0.5 %');
  assert.equal(running(0.5, 1), '50.0 %');
  assert.equal(running(0.25, 60), '25.0 % · about 3 min left');
  assert.equal(running(0.9, 90), '90.0 % · about 10 s left');
  assert.equal(running(0.01, 3600), '1.0 % · about 99.0 h left');
  assert.equal(progressText({ state: 'JOB_STATE_SUCCEEDED', started_unix_ms: String(t0), finished_unix_ms: String(t0 + 42000) }, t0), 'ran 42 s');
  assert.equal(progressText({ state: 'JOB_STATE_CANCELLED' }, t0), '');
});

test('histogram bins are round steps, and t* reads in the unit its scale needs', () => {
  assert.equal(niceStep(2.71, 25), 0.2);
  assert.equal(niceStep(30, 25), 2);
  assert.equal(niceStep(7, 6), 2);
  assert.equal(niceStep(0.0058, 5), 0.002);
  assert.deepEqual(ticksUpTo(1, 0.2), [0, 0.2, 0.4, 0.6, 0.8, 1]);
  // 0.004 days is 5.8 minutes, not "0.004 days".
  assert.deepEqual(timeUnitForDays(0.004), { name: 'min', perDay: 1440 });
  assert.equal(timeUnitForDays(0.001).name, 's');
  assert.equal(timeUnitForDays(0.5).name, 'h');
  assert.equal(timeUnitForDays(30).name, 'd');
});

test('quantiles by the nearest rank, as the engine\'s summary', () => {
  const values = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10];
  assert.equal(quantile(values, 0.5), 5);
  assert.equal(quantile(values, 0.9), 9);
  assert.equal(quantile(values, 0.975), 10);
  assert.equal(quantile(values, 0.05), 1);
  assert.ok(Number.isNaN(quantile([], 0.5)));
});
