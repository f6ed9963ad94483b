// Downloads of a whole page: every plotted series in one CSV, every chart in one PNG.

import { chartPng, type Chart, type TimeWindow } from "../charts";
import { download } from "../dom";
import { fileName, joinTables, toCsv } from "../table";

export function downloadAll(charts: Chart[], name: string, window: TimeWindow): void {
  const table = joinTables(charts.map((c) => ({ title: c.spec.title, table: c.spec.table })));
  download(`${fileName(name)}.csv`, new Blob([toCsv(table, window)], { type: "text/csv" }));
}

// The charts stacked top to bottom as one image, like the paper's figure column.
export async function figurePng(charts: Chart[]): Promise<Blob> {
  const images = await Promise.all(charts.map((c) => chartPng(c).then((b) => createImageBitmap(b))));
  const width = Math.max(1, ...images.map((i) => i.width));
  const height = images.reduce((sum, i) => sum + i.height, 0);
  const canvas = document.createElement("canvas");
  canvas.width = width;
  canvas.height = Math.max(1, height);
  const ctx = canvas.getContext("2d")!;
  ctx.fillStyle = "#ffffff";
  ctx.fillRect(0, 0, width, canvas.height);
  let y = 0;
  for (const image of images) {
    ctx.drawImage(image, 0, y);
    y += image.height;
  }
  return new Promise((resolve, reject) =>
    canvas.toBlob((b) => (b ? resolve(b) : reject(new Error("the browser made no PNG"))), "image/png"),
  );
}

export async function downloadFigure(charts: Chart[], name: string): Promise<void> {
  download(`${fileName(name)}.png`, await figurePng(charts));
}
