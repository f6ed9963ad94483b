// Charts: uPlot (a small canvas chart library; 10^5 points draw in tens of ms) around the
// aligned tables of table.ts. Charts of one page share a TimeAxis: zooming one (drag
// across it) zooms all, a double click shows the whole record again, and the cursor is
// one vertical line through every chart, as in the paper's stacked figures.

import uPlot from "uplot";
import "uplot/dist/uPlot.min.css";
import { download, h } from "./dom";
import { tickLabels } from "./format";
import { fileName, toCsv, type Table } from "./table";

export const CREST_COLOR = "#1d5bbf";
export const TROUGH_COLOR = "#c8361d";
export const PALETTE = ["#1d5bbf", "#c8361d", "#2a8a3a", "#8a3fb0", "#c98a00", "#137a86", "#555555", "#d4508a"];

// Pixels reserved for the y axis, the same on every chart so the plotting areas of a
// stacked column line up exactly (the shared time axis).
const Y_AXIS_SIZE = 78;
// Axes in grey, lighter than any series colour, so a series is the only thing drawn in
// its colour (the browser tests count its pixels).
const AXIS_COLOR = "#5b6270";
const GRID = { stroke: "#e4e7ec", width: 1 };

export interface TimeWindow {
  from?: number | undefined;
  to?: number | undefined;
}

// The x (time) range shared by a page's time charts. With no window every chart shows
// the union of their records (parts are trimmed to the members' common span, so their own
// ranges differ from the members'); with one, every chart shows it.
export class TimeAxis {
  readonly key: string;
  private readonly charts = new Set<uPlot>();
  private syncing = false;
  private listeners: ((w: TimeWindow) => void)[] = [];

  constructor(
    private window: TimeWindow,
    key?: string,
  ) {
    this.key = key ?? `time-${Math.random().toString(36).slice(2)}`;
  }

  get current(): TimeWindow {
    return this.window;
  }

  onChange(listener: (w: TimeWindow) => void): void {
    this.listeners.push(listener);
  }

  add(plot: uPlot): void {
    this.charts.add(plot);
    this.applyAll();
  }

  remove(plot: uPlot): void {
    this.charts.delete(plot);
  }

  // Called from a chart's setScale hook: the user zoomed that chart, or reset it with a
  // double click (uPlot then shows that chart's own data range: the whole record).
  changed(source: uPlot): void {
    if (this.syncing || !this.charts.has(source)) return;
    const min = source.scales.x?.min;
    const max = source.scales.x?.max;
    if (min == null || max == null) return;
    const union = dataRange([...this.charts]);
    const own = dataRange([source]);
    const covers = (r: [number, number] | undefined) =>
      r !== undefined && min <= r[0] + 1e-9 && max >= r[1] - 1e-9;
    this.window = covers(union) || covers(own) ? {} : { from: min, to: max };
    this.applyAll();
    for (const listener of this.listeners) listener(this.window);
  }

  private applyAll(): void {
    const { from, to } = this.window;
    const range: [number, number] | undefined =
      from !== undefined && to !== undefined ? [from, to] : dataRange([...this.charts]);
    if (!range) return;
    this.syncing = true;
    try {
      for (const plot of this.charts) {
        if (plot.scales.x?.min !== range[0] || plot.scales.x?.max !== range[1]) {
          plot.setScale("x", { min: range[0], max: range[1] });
        }
      }
    } finally {
      this.syncing = false;
    }
  }
}

function dataRange(plots: uPlot[]): [number, number] | undefined {
  let lo = Infinity;
  let hi = -Infinity;
  for (const p of plots) {
    const x = p.data[0];
    if (!x || x.length === 0) continue;
    lo = Math.min(lo, x[0]!);
    hi = Math.max(hi, x[x.length - 1]!);
  }
  return lo <= hi ? [lo, hi] : undefined;
}

export interface ChartSpec {
  title: string;
  yLabel: string;
  xLabel?: string; // default "time [s]"
  table: Table;
  colors?: string[];
  widths?: number[]; // line widths [px]
  axis?: TimeAxis; // time charts of one page; none for spectra
  height?: number; // of the plotting canvas [CSS px], axes included
  xAxisTitle?: boolean; // the x axis' title under its ticks; default true (a stacked
  // column shows it under its last row only)
  yLog?: boolean; // logarithmic y axis (values <= 0 are not drawn)
  csvName: string; // download name without extension
}

export interface Chart {
  element: HTMLElement;
  plot: uPlot;
  spec: ChartSpec;
  destroy(): void;
}

// Every live chart, for the downloads of a whole page and for the browser tests, which
// check that each chart has drawn series with points (window.basintwin.charts()).
const live = new Set<Chart>();

export interface SeriesReport {
  label: string;
  color: string;
  points: number; // samples in the chart's data
  finite: number; // of which finite (drawn)
  sum: number; // of the finite samples
  maxAbs: number;
}

export interface ChartReport {
  title: string;
  width: number; // [CSS px]
  height: number;
  x: { min: number | null; max: number | null; first: number | null; last: number | null };
  y: { min: number | null; max: number | null; ticks: string[] };
  series: SeriesReport[];
}

export function chartReports(): ChartReport[] {
  return [...live].map((c) => {
    const x = c.plot.data[0] as number[];
    const yAxis = c.plot.root.querySelectorAll(".u-axis")[1];
    return {
      title: c.spec.title,
      width: c.plot.width,
      height: c.plot.height,
      x: { min: c.plot.scales.x?.min ?? null, max: c.plot.scales.x?.max ?? null, first: x[0] ?? null, last: x[x.length - 1] ?? null },
      y: {
        min: c.plot.scales.y?.min ?? null,
        max: c.plot.scales.y?.max ?? null,
        ticks: yAxis ? [...yAxis.querySelectorAll(".u-value")].map((e) => e.textContent ?? "") : [],
      },
      series: c.plot.series.slice(1).map((s, i) => {
        const values = (c.plot.data[i + 1] ?? []) as (number | null)[];
        let finite = 0;
        let sum = 0;
        let maxAbs = 0;
        for (const v of values) {
          if (v === null || !Number.isFinite(v)) continue;
          ++finite;
          sum += v;
          maxAbs = Math.max(maxAbs, Math.abs(v));
        }
        const colors = c.spec.colors ?? PALETTE;
        return { label: String(s.label ?? ""), color: colors[i % colors.length]!, points: values.length, finite, sum, maxAbs };
      }),
    };
  });
}

declare global {
  interface Window {
    basintwin?: { charts: () => ChartReport[] };
  }
}
if (typeof window !== "undefined") window.basintwin = { charts: chartReports };

export function createChart(container: HTMLElement, spec: ChartSpec): Chart {
  const colors = spec.colors ?? PALETTE;
  const figure = h("figure", { class: "chart", "aria-label": spec.title });
  const caption = h("figcaption", { class: "chart-head" }, h("span", { class: "chart-title" }, spec.title));
  const tools = h("span", { class: "chart-tools" });
  caption.append(tools);
  const body = h("div", { class: "chart-body" });
  figure.append(caption, body);
  container.append(figure);

  const columns = spec.table.columns.map((c) => (spec.yLog ? c.values.map((v) => (v !== null && v > 0 ? v : null)) : c.values));
  const data: uPlot.AlignedData = [spec.table.time, ...columns];
  const axis = spec.axis;
  const opts: uPlot.Options = {
    width: Math.max(320, body.clientWidth || container.clientWidth || 800),
    height: spec.height ?? 170,
    pxAlign: false,
    scales: spec.yLog ? { x: { time: false }, y: { distr: 3, log: 10 } } : { x: { time: false } },
    cursor: {
      drag: { x: true, y: false, setScale: true },
      ...(axis ? { sync: { key: axis.key, setSeries: false } } : {}),
    },
    legend: { live: true },
    axes: [
      spec.xAxisTitle === false
        ? { size: 26, stroke: AXIS_COLOR, grid: GRID, ticks: GRID }
        : { label: spec.xLabel ?? "time [s]", labelSize: 18, size: 44, stroke: AXIS_COLOR, grid: GRID, ticks: GRID },
      {
        label: spec.yLabel,
        labelSize: 18,
        size: Y_AXIS_SIZE,
        space: 18,
        stroke: AXIS_COLOR,
        grid: GRID,
        ticks: GRID,
        values: spec.yLog
          ? (_u: uPlot, splits: (number | null)[]) => splits.map((v) => (v == null || v === 0 ? "" : v.toExponential(0)))
          : (_u: uPlot, splits: number[], _axis: number, _space: number, incr: number) => tickLabels(splits, incr),
      },
    ],
    series: [
      { label: spec.xLabel ?? "time [s]", value: (_u, v) => (v === null ? "—" : v.toFixed(3)) },
      ...spec.table.columns.map((c, i) => ({
        label: c.label,
        stroke: colors[i % colors.length]!,
        width: spec.widths?.[i] ?? 1.25,
        spanGaps: false,
        points: { show: false },
      })),
    ],
    hooks: axis ? { setScale: [(u: uPlot, key: string) => (key === "x" ? axis.changed(u) : undefined)] } : {},
  };
  const plot = new uPlot(opts, data, body);
  axis?.add(plot);

  const resize = new ResizeObserver(() => {
    const w = Math.max(320, body.clientWidth);
    if (Math.abs(w - plot.width) > 1) plot.setSize({ width: w, height: plot.height });
  });
  resize.observe(body);

  const chart: Chart = {
    element: figure,
    plot,
    spec,
    destroy() {
      resize.disconnect();
      axis?.remove(plot);
      live.delete(chart);
      plot.destroy();
    },
  };
  live.add(chart);

  tools.append(
    h(
      "button",
      {
        type: "button",
        class: "small",
        title: "the plotted series (in the zoomed window) as CSV",
        "aria-label": `download CSV of ${spec.title}`,
        onclick: () => downloadCsv(chart),
      },
      "CSV",
    ),
    h(
      "button",
      {
        type: "button",
        class: "small",
        title: "this plot as a PNG image",
        "aria-label": `download PNG of ${spec.title}`,
        onclick: () => void downloadPng(chart),
      },
      "PNG",
    ),
  );
  return chart;
}

// The window a chart shows, or nothing when it shows its whole data.
function visibleWindow(chart: Chart): TimeWindow {
  const min = chart.plot.scales.x?.min;
  const max = chart.plot.scales.x?.max;
  const range = dataRange([chart.plot]);
  if (min == null || max == null || !range) return {};
  return min <= range[0] && max >= range[1] ? {} : { from: min, to: max };
}

export function chartCsv(chart: Chart): string {
  // A spectrum's x column is its frequency, not "time".
  return toCsv(chart.spec.table, visibleWindow(chart), chart.spec.xLabel ?? "time");
}

export function downloadCsv(chart: Chart): void {
  download(`${fileName(chart.spec.csvName)}.csv`, new Blob([chartCsv(chart)], { type: "text/csv" }));
}

// The chart's canvas (axes and series) under a title and a legend line, on white.
export function chartPng(chart: Chart): Promise<Blob> {
  const source = chart.plot.ctx.canvas;
  const ratio = source.width / Math.max(1, chart.plot.width);
  const head = Math.round(44 * ratio);
  const canvas = document.createElement("canvas");
  canvas.width = source.width;
  canvas.height = source.height + head;
  const ctx = canvas.getContext("2d")!;
  ctx.fillStyle = "#ffffff";
  ctx.fillRect(0, 0, canvas.width, canvas.height);
  ctx.fillStyle = "#111111";
  ctx.font = `bold ${Math.round(14 * ratio)}px sans-serif`;
  ctx.textBaseline = "top";
  ctx.fillText(chart.spec.title, Math.round(8 * ratio), Math.round(4 * ratio));
  ctx.font = `${Math.round(12 * ratio)}px sans-serif`;
  let x = Math.round(8 * ratio);
  const y = Math.round(24 * ratio);
  chart.spec.table.columns.forEach((c, i) => {
    const color = (chart.spec.colors ?? PALETTE)[i % (chart.spec.colors ?? PALETTE).length]!;
    ctx.fillStyle = color;
    ctx.fillRect(x, y + Math.round(5 * ratio), Math.round(16 * ratio), Math.round(3 * ratio));
    x += Math.round(20 * ratio);
    ctx.fillStyle = "#111111";
    ctx.fillText(c.label, x, y);
    x += ctx.measureText(c.label).width + Math.round(16 * ratio);
  });
  ctx.drawImage(source, 0, head);
  return new Promise((resolve, reject) =>
    canvas.toBlob((blob) => (blob ? resolve(blob) : reject(new Error("the browser made no PNG"))), "image/png"),
  );
}

export async function downloadPng(chart: Chart): Promise<void> {
  download(`${fileName(chart.spec.csvName)}.png`, await chartPng(chart));
}
