// Curves with axes and units (uPlot): one function for every line plot of the app.
import uPlot from './vendor/uPlot.esm.js';

const COLOURS = ['#1f77b4', '#d62728', '#2ca02c', '#ff7f0e', '#9467bd', '#8c564b', '#e377c2', '#17becf'];

/**
 * A line plot in `el`: `x` = {label, values}, `series` = [{label, values, colour, dash,
 * points}], optional `logY`, `xBand` = [lo, hi] shaded along x (a confidence interval) with
 * `xBandLabel`, `title`.
 */
export function linePlot(el, { title, x, y, series, logY = false, xBand, xBandLabel }) {
  const box = document.createElement('figure');
  box.className = 'plot';
  if (title) {
    const cap = document.createElement('figcaption');
    cap.textContent = title;
    box.append(cap);
  }
  const area = document.createElement('div');
  box.append(area);
  el.append(box);
  const clean = (v) => v.map((a) => (a === null || !Number.isFinite(a) || (logY && a <= 0) ? null : a));
  // uPlot wants x ascending: sort the rows by x
  const order = x.values.map((_, i) => i).sort((a, b) => x.values[a] - x.values[b]);
  const data = [order.map((i) => x.values[i]), ...series.map((s) => clean(order.map((i) => s.values[i])))];
  const width = () => Math.max(260, Math.min(area.clientWidth || el.clientWidth || 600, 900));
  const bandHook = (u) => {
    if (!xBand) return;
    const [lo, hi] = xBand.map((v) => u.valToPos(v, 'x', true));
    const ctx = u.ctx;
    ctx.save();
    ctx.fillStyle = 'rgba(31, 119, 180, 0.15)';
    ctx.fillRect(lo, u.bbox.top, Math.max(1, hi - lo), u.bbox.height);
    ctx.restore();
  };
  const opts = {
    width: width(),
    height: 280,
    scales: { x: { time: false }, y: logY ? { distr: 3, log: 10 } : {} },
    axes: [
      { label: x.label, stroke: '#333', grid: { stroke: '#eee' } },
      {
        label: y,
        stroke: '#333',
        grid: { stroke: '#eee' },
        size: 70,
        // a log axis labels its decades as powers of ten (uPlot would round them to 0)
        values: logY ? (u, ticks) => ticks.map((v) => (Math.abs(Math.log10(v) % 1) < 1e-9 ? `1e${Math.round(Math.log10(v))}` : '')) : undefined,
      },
    ],
    legend: { live: false },
    series: [
      { label: x.label },
      ...series.map((s, i) => ({
        label: s.label,
        stroke: s.colour || COLOURS[i % COLOURS.length],
        width: 2,
        dash: s.dash,
        points: { show: s.points ?? data[0].length < 60 },
        spanGaps: true,
      })),
    ],
    hooks: { drawClear: [bandHook] },
  };
  const plot = new uPlot(opts, data, area);
  if (xBand && xBandLabel) {
    const note = document.createElement('p');
    note.className = 'muted plot-note';
    note.textContent = xBandLabel;
    box.append(note);
  }
  const resize = () => plot.setSize({ width: width(), height: 280 });
  new ResizeObserver(resize).observe(el);
  return plot;
}
