// Small helpers of every page: building elements (text always as text, never as HTML), the
// JSON API, number formatting, run states.

export function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attrs)) {
    if (value === undefined || value === null || value === false) continue;
    if (key === 'class') node.className = value;
    else if (key.startsWith('on')) node.addEventListener(key.slice(2), value);
    else node.setAttribute(key, value === true ? '' : String(value));
  }
  for (const child of children.flat()) {
    if (child === undefined || child === null || child === false) continue;
    node.append(child instanceof Node ? child : document.createTextNode(String(child)));
  }
  return node;
}

export class ApiError extends Error {
  constructor(status, body) {
    super(body && body.error ? body.error : `HTTP ${status}`);
    this.status = status;
    this.code = body && body.code;
  }
}

export async function api(path) {
  const res = await fetch(path, { headers: { Accept: 'application/json' } });
  let body = null;
  try { body = await res.json(); } catch (e) { body = null; }
  if (!res.ok) throw new ApiError(res.status, body);
  return body;
}

// A number for a table: `digits` significant figures; '' for null, NaN or a string NaN.
export function fmt(value, digits = 4) {
  const v = typeof value === 'string' ? Number(value) : value;
  if (v === null || v === undefined || !Number.isFinite(v)) return '';
  if (v === 0) return '0';
  const a = Math.abs(v);
  if (Number.isInteger(v) && a < 1e15) return String(v);  // counts, bytes, steps
  if (a >= 1e5 || a < 1e-3) return v.toExponential(digits - 1);
  return Number(v.toPrecision(digits)).toString();
}

export function meanStd(m, digits = 4) {
  if (!m) return '';
  return `${fmt(m.mean, digits)} ± ${fmt(m.std, 2)}`;
}

export function stateName(state) {
  return String(state || '').replace(/^RUN_STATE_/, '');
}

export function stateCell(state) {
  const name = stateName(state);
  return el('td', { class: `state state-${name}` }, name);
}

export function bar(fraction, label) {
  const f = Math.max(0, Math.min(1, Number(fraction) || 0));
  const fill = el('span');
  fill.style.width = `${(f * 100).toFixed(1)}%`;  // through the CSSOM: no inline style needed
  return el('span', { class: 'bar', title: label || `${Math.round(f * 100)} %`,
                      'data-fraction': f.toFixed(4) }, fill);
}

export function time(ms) {
  const n = Number(ms);
  if (!n) return '';
  return new Date(n).toISOString().replace('T', ' ').slice(0, 19) + ' UTC';
}

export function duration(seconds) {
  const s = Number(seconds);
  if (!Number.isFinite(s) || s <= 0) return '';
  if (s < 90) return `${Math.round(s)} s`;
  if (s < 5400) return `${Math.round(s / 60)} min`;
  return `${(s / 3600).toFixed(1)} h`;
}

export function caseName(c) {
  return String(c || '').replace(/^SHAPE_CASE_/, '');
}

export function ended(study) {
  const c = study.counts || {};
  return (c.queued || 0) + (c.running || 0) === 0;
}

// The largest and smallest of many numbers (the spread operator overflows the call stack
// beyond about 100 000 arguments).
export function maxOf(values) { return values.reduce((a, b) => (b > a ? b : a), -Infinity); }
export function minOf(values) { return values.reduce((a, b) => (b < a ? b : a), Infinity); }

export function errorBox(error) {
  return el('p', { class: 'error', 'data-error': error.code || 'ERROR' }, String(error.message));
}
