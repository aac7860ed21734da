// Small SVG charts for the dashboard: axes with round ticks, point series with
// error bars, line series, and a particle side view. Our own code, no library.
const NS = 'http://www.w3.org/2000/svg';

export function el(name, attrs = {}, parent = null) {
  const node = document.createElementNS(NS, name);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
  if (parent) parent.appendChild(node);
  return node;
}

function niceTicks(lo, hi, count = 6) {
  if (!(hi > lo)) { hi = lo + 1; lo -= 1; }
  const raw = (hi - lo) / count;
  const mag = Math.pow(10, Math.floor(Math.log10(raw)));
  const step = [1, 2, 5, 10].map((m) => m * mag).find((s) => s >= raw);
  const ticks = [];
  for (let t = Math.ceil(lo / step) * step; t <= hi + step * 1e-9; t += step) ticks.push(+t.toPrecision(12));
  return ticks;
}

function extent(values, padFraction = 0.05) {
  const finite = values.filter(Number.isFinite);
  if (!finite.length) return [0, 1];
  let lo = Math.min(...finite), hi = Math.max(...finite);
  if (hi === lo) { lo -= Math.abs(lo) * 0.1 + 1; hi += Math.abs(hi) * 0.1 + 1; }
  const pad = (hi - lo) * padFraction;
  return [lo - pad, hi + pad];
}

// series: [{name, cls, color, points: [{x, y, err, title}], line: bool, marker: bool}]
// options: {xLabel, yLabel, xRange, yRange, equalAspect, width, height}
export function chart(svg, series, options = {}) {
  svg.replaceChildren();
  const width = options.width || 560, height = options.height || 340;
  const m = { left: 56, right: 16, top: 14, bottom: 44 };
  svg.setAttribute('viewBox', `0 0 ${width} ${height}`);
  svg.classList.add('chart');
  const all = series.flatMap((s) => s.points);
  const [x0, x1] = options.xRange || extent(all.map((p) => p.x));
  const [y0, y1] = options.yRange || extent(all.flatMap((p) => [p.y - (p.err || 0), p.y + (p.err || 0)]));
  const pw = width - m.left - m.right, ph = height - m.top - m.bottom;
  const sx = (x) => m.left + ((x - x0) / (x1 - x0)) * pw;
  const sy = (y) => m.top + ph - ((y - y0) / (y1 - y0)) * ph;
  const axis = el('g', { class: 'axis' }, svg);
  for (const t of niceTicks(x0, x1)) {
    if (t < x0 || t > x1) continue;
    el('line', { x1: sx(t), x2: sx(t), y1: m.top, y2: m.top + ph, class: 'gridline' }, axis);
    el('text', { x: sx(t), y: m.top + ph + 16, 'text-anchor': 'middle' }, axis).textContent = String(t);
  }
  for (const t of niceTicks(y0, y1)) {
    if (t < y0 || t > y1) continue;
    el('line', { x1: m.left, x2: m.left + pw, y1: sy(t), y2: sy(t), class: 'gridline' }, axis);
    el('text', { x: m.left - 6, y: sy(t) + 4, 'text-anchor': 'end' }, axis).textContent = String(t);
  }
  el('rect', { x: m.left, y: m.top, width: pw, height: ph, fill: 'none', stroke: '#6a737d' }, axis);
  el('text', { x: m.left + pw / 2, y: height - 8, 'text-anchor': 'middle', class: 'x-label' }, axis).textContent = options.xLabel || '';
  el('text', { x: 14, y: m.top + ph / 2, 'text-anchor': 'middle', transform: `rotate(-90 14 ${m.top + ph / 2})`, class: 'y-label' }, axis).textContent = options.yLabel || '';
  let legendY = m.top + 14;
  for (const s of series) {
    const g = el('g', { class: `series ${s.cls || ''}` }, svg);
    const color = s.color || '#2f81f7';
    if (s.line && s.points.length > 1) {
      const d = s.points.map((p, i) => `${i ? 'L' : 'M'}${sx(p.x).toFixed(1)},${sy(p.y).toFixed(1)}`).join('');
      el('path', { d, fill: 'none', stroke: color, 'stroke-width': s.width || 2, 'stroke-dasharray': s.dash || '' }, g);
    }
    if (s.marker !== false) {
      for (const p of s.points) {
        if (p.err) {
          el('line', { x1: sx(p.x), x2: sx(p.x), y1: sy(p.y - p.err), y2: sy(p.y + p.err), stroke: color, class: 'error-bar' }, g);
        }
        const dot = el('circle', { cx: sx(p.x), cy: sy(p.y), r: s.radius || 4, fill: color, class: s.pointClass || 'point' }, g);
        if (p.title) el('title', {}, dot).textContent = p.title;
      }
    }
    if (s.name) {
      el('rect', { x: m.left + pw - 190, y: legendY - 9, width: 10, height: 10, fill: color }, svg);
      el('text', { x: m.left + pw - 175, y: legendY, class: 'legend' }, svg).textContent = s.name;
      legendY += 16;
    }
  }
  return { sx, sy };
}

// Final particles seen from the side (x against z), coloured by radius.
export function sideView(svg, particles, options = {}) {
  svg.replaceChildren();
  const xs = particles.x_m.map((x) => x * 1e3), zs = particles.z_m.map((z) => z * 1e3);
  const rs = particles.radius_m.map((r) => r * 1e3);
  const width = options.width || 560, height = options.height || 340;
  const m = { left: 56, right: 16, top: 14, bottom: 44 };
  svg.setAttribute('viewBox', `0 0 ${width} ${height}`);
  svg.classList.add('chart');
  const [x0, x1] = extent(xs, 0.08), [z0, z1] = extent(zs, 0.08);
  // Equal scale on both axes: a pile's slope is seen as it is.
  const scale = Math.min((width - m.left - m.right) / (x1 - x0), (height - m.top - m.bottom) / (z1 - z0));
  const sx = (x) => m.left + (x - x0) * scale, sy = (z) => height - m.bottom - (z - z0) * scale;
  const axis = el('g', { class: 'axis' }, svg);
  for (const t of niceTicks(x0, x1)) el('text', { x: sx(t), y: height - m.bottom + 16, 'text-anchor': 'middle' }, axis).textContent = String(t);
  for (const t of niceTicks(z0, z1)) el('text', { x: m.left - 6, y: sy(t) + 4, 'text-anchor': 'end' }, axis).textContent = String(t);
  el('text', { x: width / 2, y: height - 8, 'text-anchor': 'middle' }, axis).textContent = 'x (mm)';
  el('text', { x: 14, y: height / 2, 'text-anchor': 'middle', transform: `rotate(-90 14 ${height / 2})` }, axis).textContent = 'z (mm)';
  const [r0, r1] = [Math.min(...rs), Math.max(...rs)];
  const palette = ['#440154', '#3b528b', '#21918c', '#5ec962', '#fde725'];
  const colorOf = (r) => palette[r1 > r0 ? Math.min(palette.length - 1, Math.floor(((r - r0) / (r1 - r0)) * palette.length)) : 2];
  const order = xs.map((_, i) => i).sort((a, b) => particles.y_m[a] - particles.y_m[b]);  // far ones first
  const g = el('g', { class: 'particles' }, svg);
  for (const i of order) el('circle', { cx: sx(xs[i]).toFixed(1), cy: sy(zs[i]).toFixed(1), r: Math.max(0.6, rs[i] * scale).toFixed(2), fill: colorOf(rs[i]), 'fill-opacity': 0.85 }, g);
  const sizes = [...new Set(rs.map((r) => r.toFixed(3)))].sort();
  let ly = m.top + 12;
  for (const s of sizes.slice(0, 6)) {
    el('circle', { cx: width - m.right - 110, cy: ly - 4, r: 5, fill: colorOf(+s) }, svg);
    el('text', { x: width - m.right - 100, y: ly }, svg).textContent = `r = ${(+s * 1e3).toFixed(0)} µm`;
    ly += 15;
  }
}
