// How the dashboard writes numbers and times. Tick labels a reader can read at any magnitude: plain decimals, as many as the tick step needs,
// for values from 1e-3 to 1e6; otherwise one shared power of ten, in exponent form. A tick that
// is zero within the step prints as 0 (never -0), and neighbouring ticks never print alike.

const superscript = (n) => String(n).replace(/[-0-9]/g, (c) => '⁻⁰¹²³⁴⁵⁶⁷⁸⁹'['-0123456789'.indexOf(c)]);

function stepOf(ticks) {
  let step = Infinity;
  for (let k = 1; k < ticks.length; k++) {
    const d = Math.abs(ticks[k] - ticks[k - 1]);
    if (d > 0) step = Math.min(step, d);
  }
  if (step === Infinity) step = Math.abs(ticks[0]) || 1;
  return step;
}

// Decimals that print the step and every tick exactly (ticks are round multiples of the step).
function decimalsFor(values, step) {
  let d = Math.min(12, Math.max(0, -Math.floor(Math.log10(step) + 1e-9)));
  const exact = (v) => {
    const x = v * 10 ** d;
    return Math.abs(x - Math.round(x)) <= 1e-6 * Math.max(1, Math.abs(x));
  };
  while (d < 12 && !values.every(exact)) d++;
  return d;
}

// splits: the tick values (null entries, uPlot's gaps, print as '').
export function tickLabels(splits) {
  const ticks = splits.filter((v) => v != null && Number.isFinite(v));
  if (ticks.length === 0) return splits.map(() => '');
  const step = stepOf(ticks);
  const largest = Math.max(...ticks.map(Math.abs));
  const clean = (v) => (Math.abs(v) < step * 1e-6 ? 0 : v);
  if (largest === 0 || (largest >= 1e-3 && largest < 1e6)) {
    const decimals = decimalsFor(ticks.map(clean), step);
    return splits.map((v) => (v == null || !Number.isFinite(v) ? '' : clean(v).toFixed(decimals)));
  }
  const power = Math.floor(Math.log10(largest));
  const scale = 10 ** power;
  const decimals = decimalsFor(ticks.map((v) => clean(v) / scale), step / scale);
  return splits.map((v) => {
    if (v == null || !Number.isFinite(v)) return '';
    const m = clean(v) / scale;
    return m === 0 ? '0' : `${m.toFixed(decimals)}×10${superscript(power)}`;
  });
}

// A log axis: each tick as a power of ten (1, 10, 10², ..., 10⁻³) or its multiple.
export function logTickLabels(splits) {
  return splits.map((v) => {
    if (v == null || !(v > 0)) return '';
    const power = Math.floor(Math.log10(v) + 1e-9);
    const m = v / 10 ** power;
    const head = Math.abs(m - 1) < 1e-9 ? '' : `${Number(m.toPrecision(2))}×`;
    return power === 0 ? (head ? String(Number(m.toPrecision(2))) : '1') : `${head}10${superscript(power)}`;
  });
}

// A span of time as a person says it: "45 s", "12 min", "3.5 h".
export function duration(seconds) {
  if (seconds < 90) return `${Math.round(seconds)} s`;
  if (seconds < 5400) return `${Math.round(seconds / 60)} min`;
  return `${(seconds / 3600).toFixed(1)} h`;
}

// A job's progress: "42.0 % · about 3 min left" while it runs (the rate so far carried on; the
// per cent alone until 1 % and 2 s are in), its wall time once it has ended, "" before it starts.
export function progressText(job, nowMs) {
  const state = String(job.state || '').replace(/^JOB_STATE_/, '');
  const started = Number(job.started_unix_ms || 0), finished = Number(job.finished_unix_ms || 0);
  if (['SUCCEEDED', 'FAILED', 'CANCELLED'].includes(state)) {
    return started && finished ? `ran ${duration((finished - started) / 1000)}` : '';
  }
  if (state !== 'RUNNING') return '';
  const p = Number(job.progress || 0);
  const percent = `${(100 * p).toFixed(1)} %`;
  const elapsed = (nowMs - started) / 1000;
  if (!started || p < 0.01 || elapsed < 2) return percent;
  return `${percent} · about ${duration((elapsed * (1 - p)) / p)} left`;
}

// A round step (1, 2 or 5 times a power of ten) that cuts `span` into about `count` parts.
export function niceStep(span, count) {
  if (!(span > 0) || !(count > 0)) return 1;
  const raw = span / count;
  const power = 10 ** Math.floor(Math.log10(raw));
  const mantissa = raw / power;
  return (mantissa <= 1 ? 1 : mantissa <= 2 ? 2 : mantissa <= 5 ? 5 : 10) * power;
}

// The multiples of `step` from 0 to `max` (inclusive within rounding).
export function ticksUpTo(max, step) {
  const ticks = [];
  for (let k = 0; k * step <= max * (1 + 1e-9); k++) ticks.push(Number((k * step).toPrecision(12)));
  return ticks;
}

// The unit a span of days reads best in: seconds under two minutes, minutes under two hours,
// hours under two days, else days; `perDay` converts.
export function timeUnitForDays(days) {
  const seconds = days * 86400;
  if (seconds < 120) return { name: 's', perDay: 86400 };
  if (seconds < 7200) return { name: 'min', perDay: 1440 };
  if (seconds < 172800) return { name: 'h', perDay: 24 };
  return { name: 'd', perDay: 1 };
}

// The p-quantile of ascending values, by the nearest rank (as the engine's summary's p05...p95).
export function quantile(sorted, p) {
  if (!sorted.length) return NaN;
  return sorted[Math.min(sorted.length - 1, Math.max(0, Math.ceil(p * sorted.length) - 1))];
}
