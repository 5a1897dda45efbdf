// Plots as SVG built in the page: lines (time series), points with error bars (steady values
// against S) and polar plots (angular distributions). Presentation is in attributes, not in the
// page's style sheet, so a downloaded SVG looks the same on its own. Every figure offers its
// SVG and its data as CSV.
//
// In the SVG each series is a <g class="series" data-name=… data-count=N>, N the points it
// holds; a point of a 'points' series is a <circle class="pt">.

import { el, maxOf, minOf } from './util.js';

const SVG = 'http://www.w3.org/2000/svg';
const COLORS = ['#1f5fbf', '#c2410c', '#15803d', '#7e22ce', '#be123c', '#0e7490', '#4d7c0f',
                '#a16207'];
const FONT = 'DejaVu Sans, sans-serif';

function svg(tag, attrs = {}, ...children) {
  const node = document.createElementNS(SVG, tag);
  for (const [k, v] of Object.entries(attrs)) if (v !== undefined && v !== null) node.setAttribute(k, String(v));
  for (const c of children) node.append(c instanceof Node ? c : document.createTextNode(String(c)));
  return node;
}

function finite(v) { return typeof v === 'number' && Number.isFinite(v); }

// About `count` round tick values covering [lo, hi].
export function ticks(lo, hi, count = 5) {
  if (!(hi > lo)) { const d = Math.abs(lo) > 0 ? Math.abs(lo) * 0.1 : 1; lo -= d; hi += d; }
  const raw = (hi - lo) / count;
  const power = Math.pow(10, Math.floor(Math.log10(raw)));
  const step = [1, 2, 2.5, 5, 10].map((m) => m * power).find((s) => s >= raw) || 10 * power;
  const first = Math.ceil(lo / step - 1e-9) * step;
  const out = [];
  for (let t = first; t <= hi + step * 1e-9; t += step) out.push(Math.abs(t) < step * 1e-9 ? 0 : t);
  return { lo, hi, step, values: out };
}

function label(v, step) {
  const digits = Math.max(0, -Math.floor(Math.log10(step) + 1e-9));
  return digits > 6 ? v.toExponential(1) : v.toFixed(digits);
}

function extent(values, pad) {
  const f = values.filter(finite);
  if (!f.length) return [0, 1];
  let lo = minOf(f), hi = maxOf(f);
  if (pad && hi > lo) { const d = (hi - lo) * pad; lo -= d; hi += d; }
  return [lo, hi];
}

function download(name, type, text) {
  const url = URL.createObjectURL(new Blob([text], { type }));
  const a = el('a', { href: url, download: name });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}

function csvCell(v) {
  const s = v === null || v === undefined ? '' : String(v);
  return /[",\n]/.test(s) ? `"${s.replace(/"/g, '""')}"` : s;
}

// The figure's data as CSV: one row per point, the series' name first.
export function toCsv(spec) {
  const polar = spec.kind === 'polar';
  const head = polar ? ['series', 'theta_rad', 'value'] : ['series', spec.xName || 'x', spec.yName || 'y', 'error'];
  const rows = [head.join(',')];
  for (const s of spec.series)
    for (const p of s.points)
      rows.push((polar ? [s.name, p.theta, p.r] : [s.name, p.x, p.y, p.err ?? '']).map(csvCell).join(','));
  return rows.join('\n') + '\n';
}

function legend(root, series, x, y) {
  series.forEach((s, i) => {
    const color = s.color || COLORS[i % COLORS.length];
    root.append(svg('rect', { x, y: y + i * 16 - 8, width: 10, height: 10, fill: color }),
                svg('text', { x: x + 14, y: y + i * 16 + 1, 'font-size': 11, 'font-family': FONT }, s.name));
  });
}

function cartesian(spec, W, H) {
  const m = { l: 58, r: 14, t: 26, b: 40 };
  const pts = spec.series.flatMap((s) => s.points);
  const [x0, x1] = spec.xRange || extent(pts.map((p) => p.x), 0.04);
  const ys = pts.flatMap((p) => (finite(p.err) ? [p.y - p.err, p.y + p.err] : [p.y]));
  const [y0, y1] = spec.yRange || extent(ys, 0.06);
  const tx = ticks(x0, x1), ty = ticks(y0, y1);
  const X = (v) => m.l + ((v - tx.lo) / (tx.hi - tx.lo)) * (W - m.l - m.r);
  const Y = (v) => H - m.b - ((v - ty.lo) / (ty.hi - ty.lo)) * (H - m.t - m.b);
  const root = svg('g');
  if (spec.band) {
    const [b0, b1] = spec.band;
    root.append(svg('rect', { class: 'band', x: X(Math.max(b0, tx.lo)), y: m.t,
                              width: Math.max(0, X(Math.min(b1, tx.hi)) - X(Math.max(b0, tx.lo))),
                              height: H - m.t - m.b, fill: '#fde68a', 'fill-opacity': 0.45 }));
  }
  const axis = svg('g', { stroke: '#9ca3af', 'stroke-width': 1 });
  axis.append(svg('line', { x1: m.l, y1: H - m.b, x2: W - m.r, y2: H - m.b }),
              svg('line', { x1: m.l, y1: m.t, x2: m.l, y2: H - m.b }));
  root.append(axis);
  for (const t of tx.values) {
    root.append(svg('line', { x1: X(t), y1: H - m.b, x2: X(t), y2: H - m.b + 4, stroke: '#9ca3af' }),
                svg('text', { x: X(t), y: H - m.b + 16, 'text-anchor': 'middle', 'font-size': 11, 'font-family': FONT }, label(t, tx.step)));
  }
  for (const t of ty.values) {
    root.append(svg('line', { x1: m.l - 4, y1: Y(t), x2: W - m.r, y2: Y(t), stroke: '#eef0f3' }),
                svg('text', { x: m.l - 7, y: Y(t) + 4, 'text-anchor': 'end', 'font-size': 11, 'font-family': FONT }, label(t, ty.step)));
  }
  root.append(svg('text', { x: (m.l + W - m.r) / 2, y: H - 6, 'text-anchor': 'middle', 'font-size': 12, 'font-family': FONT }, spec.xLabel || ''),
              svg('text', { x: 14, y: (m.t + H - m.b) / 2, 'text-anchor': 'middle', 'font-size': 12, 'font-family': FONT,
                            transform: `rotate(-90 14 ${(m.t + H - m.b) / 2})` }, spec.yLabel || ''));
  spec.series.forEach((s, i) => {
    const color = s.color || COLORS[i % COLORS.length];
    const good = s.points.filter((p) => finite(p.x) && finite(p.y));
    const g = svg('g', { class: 'series', 'data-name': s.name, 'data-count': good.length });
    if ((s.style || spec.style) === 'points') {
      for (const p of good) {
        if (finite(p.err) && p.err > 0)
          g.append(svg('line', { class: 'err', x1: X(p.x), x2: X(p.x), y1: Y(p.y - p.err), y2: Y(p.y + p.err), stroke: color }));
        g.append(svg('circle', { class: 'pt', cx: X(p.x), cy: Y(p.y), r: 3.5, fill: color },
                     svg('title', {}, `${s.name}: ${p.x}, ${p.y}${finite(p.err) ? ' ± ' + p.err : ''}`)));
      }
      if (s.join && good.length > 1)
        g.prepend(svg('polyline', { points: good.map((p) => `${X(p.x).toFixed(1)},${Y(p.y).toFixed(1)}`).join(' '),
                                    fill: 'none', stroke: color, 'stroke-width': 1, 'stroke-opacity': 0.6 }));
    } else {
      g.append(svg('polyline', { points: good.map((p) => `${X(p.x).toFixed(1)},${Y(p.y).toFixed(1)}`).join(' '),
                                 fill: 'none', stroke: color, 'stroke-width': s.width || 1.4,
                                 'stroke-dasharray': s.dash || null }));
    }
    root.append(g);
  });
  return root;
}

function polar(spec, W, H) {
  const cx = W / 2, cy = H / 2 + 8, R = Math.min(W, H) / 2 - 26;
  const rmax = Math.max(1e-12, maxOf(spec.series.flatMap((s) => s.points.map((p) => Math.abs(p.r)).filter(finite))));
  const t = ticks(0, rmax, 3);
  const scale = R / t.hi;
  const root = svg('g');
  for (const v of t.values.filter((v) => v > 0))
    root.append(svg('circle', { cx, cy, r: v * scale, fill: 'none', stroke: '#e5e7eb' }),
                svg('text', { x: cx + 3, y: cy - v * scale - 2, 'font-size': 10, 'font-family': FONT, fill: '#6b7280' }, label(v, t.step)));
  root.append(svg('line', { x1: cx - R, y1: cy, x2: cx + R, y2: cy, stroke: '#d1d5db' }),
              svg('line', { x1: cx, y1: cy - R, x2: cx, y2: cy + R, stroke: '#d1d5db' }));
  // theta in [0, pi) drawn with its mirror theta + pi: a contact direction is an axis.
  const P = (theta, r) => [cx + Math.abs(r) * scale * Math.cos(theta), cy - Math.abs(r) * scale * Math.sin(theta)];
  spec.series.forEach((s, i) => {
    const color = s.color || COLORS[i % COLORS.length];
    const good = s.points.filter((p) => finite(p.theta) && finite(p.r));
    const g = svg('g', { class: 'series', 'data-name': s.name, 'data-count': good.length });
    if (s.style === 'points') {
      for (const p of good)
        for (const th of [p.theta, p.theta + Math.PI]) {
          const [x, y] = P(th, p.r);
          g.append(svg('circle', { class: th === p.theta ? 'pt' : 'mirror', cx: x, cy: y, r: 2.6, fill: color }));
        }
    } else {
      const all = [...good, ...good.map((p) => ({ theta: p.theta + Math.PI, r: p.r }))];
      g.append(svg('polygon', { points: all.map((p) => P(p.theta, p.r).map((v) => v.toFixed(1)).join(',')).join(' '),
                                fill: 'none', stroke: color, 'stroke-width': 1.4 }));
    }
    root.append(g);
  });
  return root;
}

// A figure: the SVG and its download buttons. spec: {name (file and data-plot name), title,
// kind: 'cartesian' | 'polar', style: 'line' | 'points', xLabel, yLabel, xName, yName,
// band: [x0, x1] shaded, series: [{name, points: [{x, y, err}] or [{theta, r}], style, join}]}.
export function figure(spec) {
  const W = spec.width || (spec.kind === 'polar' ? 340 : 440);
  const H = spec.height || (spec.kind === 'polar' ? 340 : 280);
  // The legend goes below the plot, where it hides no point.
  const keyed = spec.series.length > 1 || spec.legend ? spec.series.length : 0;
  const total = H + (keyed ? keyed * 16 + 4 : 0);
  const root = svg('svg', { xmlns: SVG, class: 'plot', width: W, height: total, viewBox: `0 0 ${W} ${total}`,
                            'data-plot': spec.name });
  root.append(svg('rect', { x: 0, y: 0, width: W, height: total, fill: '#ffffff' }),
              svg('text', { x: W / 2, y: 16, 'text-anchor': 'middle', 'font-size': 13, 'font-weight': 'bold', 'font-family': FONT }, spec.title || ''));
  root.append(spec.kind === 'polar' ? polar(spec, W, H) : cartesian(spec, W, H));
  if (keyed) legend(root, spec.series, 20, H + 10);
  const box = el('div', { class: 'figure', 'data-figure': spec.name });
  box.append(root, el('div', { class: 'downloads' },
    el('button', { type: 'button', 'data-download': 'svg',
                   onclick: () => download(`${spec.name}.svg`, 'image/svg+xml',
                     '<?xml version="1.0" encoding="UTF-8"?>\n' + new XMLSerializer().serializeToString(root)) }, 'SVG'),
    el('button', { type: 'button', 'data-download': 'csv',
                   onclick: () => download(`${spec.name}.csv`, 'text/csv', toCsv(spec)) }, 'CSV')));
  box.csv = () => toCsv(spec);  // for scripts driving the page
  return box;
}
