// uPlot helpers: time plots, log-frequency Bode plots, and merging series sampled on different
// grids. Colours are the Okabe-Ito palette (distinguishable with the common colour-vision
// deficiencies); dashes tell measured, analytic and ideal curves apart without colour.

import uPlot from '/vendor/uplot/uPlot.esm.js';
import { h } from './dom.js';
import { fmt } from './units.js';

export const COLORS = ['#0072B2', '#D55E00', '#009E73', '#CC79A7', '#E69F00', '#56B4E9', '#000000', '#F0E442'];
export const DASH = { measured: undefined, analytic: [8, 5], ideal: [2, 4], overlay: [12, 4, 2, 4] };

const AXIS = {
  stroke: '#16191d',
  grid: { stroke: '#e1e4e8', width: 1 },
  ticks: { stroke: '#b9bec6', width: 1 },
  font: '13px system-ui, "DejaVu Sans", sans-serif',
  labelFont: 'bold 13px system-ui, "DejaVu Sans", sans-serif',
};

const legendValue = (_u, v) => (v === null || v === undefined ? '—' : fmt(v));

/**
 * One plot in `container`:
 *   title, xLabel, yLabel (with units), series: [{label, color?, dash?, width?, points?}],
 *   height (px), logX, syncKey (cursor sync between plots), testid, xRange / yRange ([min, max] fixed).
 * Returns {u, el, setData(data, resetScales), destroy()}; data = [x, y1, y2, ...].
 */
export function createPlot(container, o) {
  const el = h('div', { class: 'plot', 'data-testid': o.testid, role: 'img', 'aria-label': `${o.title || 'plot'}: ${o.yLabel} against ${o.xLabel}` });
  container.append(el);
  const width = () => Math.max(280, Math.floor(el.clientWidth || container.clientWidth || 600));
  const opts = {
    title: o.title,
    width: width(),
    height: o.height || 220,
    pxAlign: 0,
    scales: {
      x: o.logX ? { time: false, distr: 3, log: 10 } : { time: false, ...(o.xRange ? { range: o.xRange } : {}) },
      y: o.yRange ? { range: o.yRange } : {},
    },
    cursor: o.syncKey ? { sync: { key: o.syncKey } } : {},
    legend: { show: true, live: true },
    series: [
      { label: o.xLabel, value: legendValue },
      ...o.series.map((s, i) => ({
        label: s.label,
        stroke: s.color || COLORS[i % COLORS.length],
        width: s.width || 1.5,
        dash: s.dash,
        spanGaps: true,
        points: { show: s.points ?? false },
        value: legendValue,
      })),
    ],
    axes: [
      { ...AXIS, label: o.xLabel, labelSize: 22, size: 42 },
      { ...AXIS, label: o.yLabel, labelSize: 22, size: 64, values: (_u, ticks) => ticks.map((t) => fmt(t, 3)) },
    ],
  };
  if (o.markers?.length) {
    // Vertical reference lines (e.g. crossover frequencies), labelled at the top.
    opts.hooks = { draw: [(u) => {
      const { ctx } = u;
      ctx.save();
      ctx.strokeStyle = '#444';
      ctx.fillStyle = '#222';
      ctx.setLineDash([4, 4]);
      ctx.lineWidth = 1;
      ctx.font = '12px system-ui, sans-serif';
      for (const m of o.markers) {
        if (!(m.x > 0) && o.logX) continue;
        const x = u.valToPos(m.x, 'x', true);
        if (x < u.bbox.left || x > u.bbox.left + u.bbox.width) continue;
        ctx.beginPath();
        ctx.moveTo(x, u.bbox.top);
        ctx.lineTo(x, u.bbox.top + u.bbox.height);
        ctx.stroke();
        ctx.fillText(m.label, x + 4, u.bbox.top + 14);
      }
      ctx.restore();
    }] };
  }
  const empty = [[], ...o.series.map(() => [])];
  const u = new uPlot(opts, o.data || empty, el);
  const ro = new ResizeObserver(() => {
    const w = width();
    if (Math.abs(w - u.width) > 2) u.setSize({ width: w, height: u.height });
  });
  ro.observe(el);
  const mark = (data) => {
    el.dataset.points = String(data[0]?.length || 0);
    el.dataset.series = String(data.length - 1);
    // Finite values drawn (uPlot draws nothing for an all-null series): the e2e test's "empty plot".
    el.dataset.finite = String(data.slice(1).reduce((n, ys) => n + ys.reduce((k, v) => k + (v !== null && Number.isFinite(v) ? 1 : 0), 0), 0));
  };
  if (o.png !== false) {
    el.prepend(h('button', { type: 'button', class: 'small png-button', 'data-testid': `png-${o.testid || 'plot'}`,
      'aria-label': `Download ${o.title || 'the plot'} as PNG`, onclick: () => downloadPng(u, o.title || o.testid || 'plot', o.series) }, 'PNG'));
  }
  if (o.data) mark(o.data);
  return {
    u, el,
    setData(data, reset = true) { u.setData(data, reset); mark(data); },
    destroy() { ro.disconnect(); u.destroy(); el.remove(); },
  };
}

/** "Torsion torque τs [N·m]" -> "torsion-torque-s-n-m": a file name. */
const slug = (s) => String(s).normalize('NFKD').replace(/[^A-Za-z0-9]+/g, '-').replace(/^-|-$/g, '').toLowerCase() || 'plot';

/**
 * Saves a plot as PNG: uPlot's canvas (axes, grid, series) on white, with the title above and
 * the legend's labels and colours below, at the canvas's device resolution.
 */
export function downloadPng(u, title, series = []) {
  const src = u.ctx.canvas;
  const ratio = src.width / Math.max(1, u.width);
  const pad = Math.round(8 * ratio);
  const titleH = Math.round(24 * ratio);
  const lineH = Math.round(18 * ratio);
  const out = document.createElement('canvas');
  out.width = src.width + 2 * pad;
  out.height = src.height + titleH + lineH * Math.max(1, series.length) + 2 * pad;
  const ctx = out.getContext('2d');
  ctx.fillStyle = '#ffffff';
  ctx.fillRect(0, 0, out.width, out.height);
  ctx.fillStyle = '#16191d';
  ctx.font = `bold ${Math.round(14 * ratio)}px system-ui, "DejaVu Sans", sans-serif`;
  ctx.fillText(title, pad, pad + Math.round(16 * ratio));
  ctx.drawImage(src, pad, pad + titleH);
  ctx.font = `${Math.round(12 * ratio)}px system-ui, "DejaVu Sans", sans-serif`;
  series.forEach((s, i) => {
    const y = pad + titleH + src.height + lineH * (i + 1) - Math.round(4 * ratio);
    ctx.strokeStyle = s.color || COLORS[i % COLORS.length];
    ctx.lineWidth = 2 * ratio;
    ctx.setLineDash((s.dash || []).map((d) => d * ratio));
    ctx.beginPath();
    ctx.moveTo(pad, y - Math.round(4 * ratio));
    ctx.lineTo(pad + Math.round(28 * ratio), y - Math.round(4 * ratio));
    ctx.stroke();
    ctx.fillText(s.label, pad + Math.round(36 * ratio), y);
  });
  out.toBlob((blob) => {
    if (!blob) return;
    const url = URL.createObjectURL(blob);
    const a = h('a', { href: url, download: `jointrig-${slug(title)}.png` });
    document.body.append(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(url), 10000);
  }, 'image/png');
}

/**
 * Aligns series sampled on different x grids onto the sorted union of the grids (uPlot wants
 * one x array); a series has null where it has no sample, drawn across with spanGaps.
 * list: [{x: [..], y: [..]}] -> {x: [..], ys: [[..], ..]}
 */
export function mergeX(list) {
  if (list.length === 1) return { x: Array.from(list[0].x), ys: [Array.from(list[0].y)] };
  const same = list.every((s) => s.x === list[0].x || (s.x.length === list[0].x.length && s.x.every((v, i) => v === list[0].x[i])));
  if (same) return { x: Array.from(list[0].x), ys: list.map((s) => Array.from(s.y)) };
  const x = [...new Set(list.flatMap((s) => Array.from(s.x)))].sort((a, b) => a - b);
  const index = new Map(x.map((v, i) => [v, i]));
  const ys = list.map((s) => {
    const y = new Array(x.length).fill(null);
    for (let i = 0; i < s.x.length; i++) y[index.get(s.x[i])] = s.y[i];
    return y;
  });
  return { x, ys };
}

/**
 * A Bode plot: magnitude [dB], phase [°] and (optional) coherence [-] against ω [rad/s] on a
 * log axis, cursors synchronised. curves: [{label, w, mag_db, phase_deg?, color?, dash?}];
 * idealDb: a horizontal reference line (e.g. 1/J_ln) drawn on the magnitude plot;
 * coherence: [{label, w, values}]; markers: [{x: ω, label}] drawn as vertical lines.
 * Returns {el, plots, destroy()}.
 */
export function bodePlot(container, { curves, idealDb = null, idealLabel = 'ideal', coherence = [], magLabel = 'Magnitude [dB]', testid = 'bode-plot', title, markers = [] }) {
  const el = h('div', { class: 'bode', 'data-testid': testid });
  container.append(el);
  const key = `bode-${Math.random().toString(36).slice(2)}`;
  const plots = [];
  const colored = curves.map((c, i) => ({ ...c, color: c.color || COLORS[i % COLORS.length] }));

  const magList = colored.map((c) => ({ x: c.w, y: c.mag_db }));
  const magSeries = colored.map((c) => ({ label: c.label, color: c.color, dash: c.dash, width: c.width }));
  if (idealDb !== null && idealDb !== undefined && colored.length) {
    const wAll = colored.flatMap((c) => [c.w[0], c.w[c.w.length - 1]]);
    const w = [Math.min(...wAll), Math.max(...wAll)];
    magList.push({ x: w, y: [idealDb, idealDb] });
    magSeries.push({ label: idealLabel, color: '#000000', dash: DASH.ideal, width: 1.5 });
  }
  const mag = mergeX(magList);
  plots.push(createPlot(el, { title: title ? `${title}: magnitude` : 'Magnitude', xLabel: 'ω [rad/s]', yLabel: magLabel, logX: true,
    series: magSeries, data: [mag.x, ...mag.ys], syncKey: key, height: 260, testid: `${testid}-mag`, markers }));

  const withPhase = colored.filter((c) => c.phase_deg);
  if (withPhase.length) {
    const ph = mergeX(withPhase.map((c) => ({ x: c.w, y: c.phase_deg })));
    plots.push(createPlot(el, { title: 'Phase', xLabel: 'ω [rad/s]', yLabel: 'Phase [°]', logX: true,
      series: withPhase.map((c) => ({ label: c.label, color: c.color, dash: c.dash, width: c.width })),
      data: [ph.x, ...ph.ys], syncKey: key, height: 200, testid: `${testid}-phase`, markers }));
  }
  if (coherence.length) {
    const co = mergeX(coherence.map((c) => ({ x: c.w, y: c.values })));
    plots.push(createPlot(el, { title: 'Coherence', xLabel: 'ω [rad/s]', yLabel: 'γ² [-]', logX: true, yRange: [0, 1.05],
      series: coherence.map((c, i) => ({ label: c.label, color: c.color || COLORS[(i + 2) % COLORS.length], dash: c.dash })),
      data: [co.x, ...co.ys], syncKey: key, height: 150, testid: `${testid}-coherence` }));
  }
  return { el, plots, destroy() { plots.forEach((p) => p.destroy()); el.remove(); } };
}

/** A fixed-capacity ring of samples per channel for the rolling live plots. */
export class Ring {
  constructor(capacity, channels) {
    this.capacity = capacity;
    this.t = new Float64Array(capacity);
    this.ch = Object.fromEntries(channels.map((c) => [c, new Float64Array(capacity)]));
    this.start = 0;
    this.size = 0;
  }
  push(t, values) {
    const i = (this.start + this.size) % this.capacity;
    this.t[i] = t;
    for (const [c, arr] of Object.entries(this.ch)) arr[i] = values[c] ?? NaN;
    if (this.size < this.capacity) this.size++;
    else this.start = (this.start + 1) % this.capacity;
  }
  clear() { this.start = 0; this.size = 0; }
  lastT() { return this.size ? this.t[(this.start + this.size - 1) % this.capacity] : null; }
  /** [t, values] in time order, t relative to the newest sample (so the x axis reads -5 … 0 s). */
  window(channel) {
    const n = this.size;
    const t = new Float64Array(n);
    const y = new Float64Array(n);
    const tEnd = this.lastT() ?? 0;
    for (let k = 0; k < n; k++) {
      const i = (this.start + k) % this.capacity;
      t[k] = this.t[i] - tEnd;
      y[k] = this.ch[channel][i];
    }
    return [t, y];
  }
}
