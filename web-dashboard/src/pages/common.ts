// Downloads of a whole page: the plotted series as CSV (one file per x axis: time series in
// one, spectra in another, so that frequency bins never land under the time column), every
// chart in one PNG under a title naming what it shows.

import { chartPng, type Chart, type TimeWindow } from "../charts";
import { download } from "../dom";
import { fileName, joinTables, toCsv } from "../table";

const TIME_AXIS = "time [s]";

// The charts grouped by their x axis, the time axis first: [xLabel, charts][].
export function chartsByXAxis(charts: Chart[]): [string, Chart[]][] {
  const groups = new Map<string, Chart[]>();
  for (const c of charts) {
    const x = c.spec.xLabel ?? TIME_AXIS;
    groups.set(x, [...(groups.get(x) ?? []), c]);
  }
  return [...groups.entries()].sort(([a], [b]) => Number(b === TIME_AXIS) - Number(a === TIME_AXIS));
}

// The file name of a group: NAME.csv for the time series, NAME_<x axis>.csv for the others
// ("batch3_g0_surge_frequency.csv").
export function csvNameFor(name: string, xLabel: string): string {
  if (xLabel === TIME_AXIS) return `${fileName(name)}.csv`;
  return `${fileName(`${name}_${xLabel.replace(/\s*\[.*\]\s*/g, "")}`)}.csv`;
}

export function downloadAll(charts: Chart[], name: string, window: TimeWindow): void {
  for (const [xLabel, group] of chartsByXAxis(charts)) {
    const table = joinTables(group.map((c) => ({ title: c.spec.title, table: c.spec.table })));
    // The zoomed time window applies to time series only.
    const csv = xLabel === TIME_AXIS ? toCsv(table, window) : toCsv(table, {}, xLabel);
    download(csvNameFor(name, xLabel), new Blob([csv], { type: "text/csv" }));
  }
}

// Height of the title band of a figure [px].
const TITLE_BAND = 36;

// The charts stacked top to bottom as one image, like the paper's figure column, under a
// title band naming the case, batch and group (or the runs) when one is given.
export async function figurePng(charts: Chart[], title = ""): Promise<Blob> {
  const images = await Promise.all(charts.map((c) => chartPng(c).then((b) => createImageBitmap(b))));
  const width = Math.max(1, ...images.map((i) => i.width));
  const band = title ? TITLE_BAND : 0;
  const height = band + images.reduce((sum, i) => sum + i.height, 0);
  const canvas = document.createElement("canvas");
  canvas.width = width;
  canvas.height = Math.max(1, height);
  const ctx = canvas.getContext("2d")!;
  ctx.fillStyle = "#ffffff";
  ctx.fillRect(0, 0, width, canvas.height);
  if (title) {
    ctx.fillStyle = "#111111";
    ctx.font = "bold 16px sans-serif";
    ctx.textBaseline = "middle";
    ctx.fillText(title, 12, band / 2, width - 24);
  }
  let y = band;
  for (const image of images) {
    ctx.drawImage(image, 0, y);
    y += image.height;
  }
  return new Promise((resolve, reject) =>
    canvas.toBlob((b) => (b ? resolve(b) : reject(new Error("the browser made no PNG"))), "image/png"),
  );
}

export async function downloadFigure(charts: Chart[], name: string, title = ""): Promise<void> {
  download(`${fileName(name)}.png`, await figurePng(charts, title));
}
