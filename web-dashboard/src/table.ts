// Aligned tables of time series: what a chart draws and what its CSV download holds.
// Series on one time axis may start at different times (decomposition parts are trimmed
// to the members' common span) or, for compared records, be sampled differently; a table
// has one time column and one column per series, with null where a series has no sample.

import type { Series } from "./api";

export interface Column {
  label: string; // CSV header and legend, e.g. "surge.odd" or "run 7 surge"
  values: (number | null)[];
}

export interface Table {
  time: number[]; // [s], increasing
  columns: Column[];
}

// Times closer than this are one sample time [s]. Sample times are start + i * dt in
// float64, so two records at the same rate agree to far better than a microsecond, while
// the basin's fastest logging (2 kHz) is 500 microseconds apart.
export const TIME_TOLERANCE_S = 1e-6;

export interface LabelledSeries {
  label: string;
  series: Series;
  scale?: number; // values are multiplied by this (normalisation); default 1
}

function sampleTimes(s: Series): number[] {
  const out = new Array<number>(s.values.length);
  for (let i = 0; i < s.values.length; ++i) out[i] = s.startTimeS + i * s.dtS;
  return out;
}

// One table over the union of the series' sample times.
export function joinSeries(items: LabelledSeries[]): Table {
  const times = items.map((item) => sampleTimes(item.series));
  const sameGrid = items.every(
    (item, k) =>
      item.series.values.length === items[0]!.series.values.length &&
      Math.abs(item.series.startTimeS - items[0]!.series.startTimeS) < TIME_TOLERANCE_S &&
      Math.abs(item.series.dtS - items[0]!.series.dtS) * Math.max(1, times[k]!.length) < TIME_TOLERANCE_S,
  );
  const finite = (v: number) => (Number.isFinite(v) ? v : null);
  if (items.length === 0) return { time: [], columns: [] };
  if (sameGrid) {
    return {
      time: times[0]!,
      columns: items.map((item) => ({
        label: item.label,
        values: item.series.values.map((v) => finite(v * (item.scale ?? 1))),
      })),
    };
  }
  // Merge the sorted time lists, then place each series' samples on the merged axis.
  const all = times.flat().sort((a, b) => a - b);
  const time: number[] = [];
  for (const t of all) {
    if (time.length === 0 || t - time[time.length - 1]! > TIME_TOLERANCE_S) time.push(t);
  }
  const columns = items.map((item, k) => {
    const values = new Array<number | null>(time.length).fill(null);
    const ts = times[k]!;
    let j = 0;
    for (let i = 0; i < ts.length; ++i) {
      while (j < time.length && time[j]! < ts[i]! - TIME_TOLERANCE_S) ++j;
      if (j < time.length) values[j] = finite(item.series.values[i]! * (item.scale ?? 1));
    }
    return { label: item.label, values };
  });
  return { time, columns };
}

function csvField(text: string): string {
  return /[",\r\n]/.test(text) ? `"${text.replace(/"/g, '""')}"` : text;
}

// Shortest text that reads back as the same float64 (the CSV holds what is plotted,
// exactly); an empty field where there is no sample.
function csvNumber(value: number | null): string {
  return value === null ? "" : String(value);
}

// The project's CSV layout (docs/conventions.md): header row, "time" first, one column
// per series. Rows outside [from, to] are left out when a window is given.
// The x column's header is "time" (the project's CSV convention) unless another is given
// ("frequency [Hz]" for spectra).
export function toCsv(
  table: Table,
  window: { from?: number | undefined; to?: number | undefined } = {},
  xHeader = "time",
): string {
  const lines = [[xHeader, ...table.columns.map((c) => c.label)].map(csvField).join(",")];
  for (let i = 0; i < table.time.length; ++i) {
    const t = table.time[i]!;
    if (window.from !== undefined && t < window.from - TIME_TOLERANCE_S) continue;
    if (window.to !== undefined && t > window.to + TIME_TOLERANCE_S) continue;
    const row = [String(t)];
    for (const c of table.columns) row.push(csvNumber(c.values[i] ?? null));
    lines.push(row.join(","));
  }
  return `${lines.join("\n")}\n`;
}

// A file name from free text: letters, digits, "-", "_" and "." only.
export function fileName(...parts: string[]): string {
  return parts
    .filter((p) => p !== "")
    .join("_")
    .replace(/[^A-Za-z0-9._-]+/g, "-")
    .replace(/-+/g, "-")
    .replace(/^-|-$/g, "");
}

// Tables of several charts as one (a page's "CSV of everything plotted"): the union of
// their times; a label that repeats gets its chart's title in front.
export function joinTables(parts: { title: string; table: Table }[]): Table {
  const seen = new Map<string, number>();
  for (const p of parts) for (const c of p.table.columns) seen.set(c.label, (seen.get(c.label) ?? 0) + 1);
  const all = parts.flatMap((p) => p.table.time).sort((a, b) => a - b);
  const time: number[] = [];
  for (const t of all) {
    if (time.length === 0 || t - time[time.length - 1]! > TIME_TOLERANCE_S) time.push(t);
  }
  const columns: Column[] = [];
  for (const p of parts) {
    // Row i of this table sits at the merged index of its time (both lists increase).
    const index = new Array<number>(p.table.time.length);
    let j = 0;
    for (let i = 0; i < p.table.time.length; ++i) {
      while (j < time.length && time[j]! < p.table.time[i]! - TIME_TOLERANCE_S) ++j;
      index[i] = j;
    }
    for (const c of p.table.columns) {
      const values = new Array<number | null>(time.length).fill(null);
      for (let i = 0; i < index.length; ++i) values[index[i]!] = c.values[i] ?? null;
      columns.push({ label: (seen.get(c.label) ?? 0) > 1 ? `${p.title}: ${c.label}` : c.label, values });
    }
  }
  return { time, columns };
}
