// Dashboard drawing speed in Debian's headless chromium (software rendering, no GPU):
//  1. uPlot, configured as the dashboard's charts (charts.ts: 1.25 px lines, no points,
//     one 1300 x 170 px chart), drawing N-point series: the time of `new uPlot(...)` with
//     its first draw, and of a redraw after a zoom (setScale), for N = 10^4 .. 10^6.
//  2. The pair page of a finished F11 pair on the real server: navigation to the five
//     rows drawn (fetching 2 x 2 member series and 3 parts of 12001 samples each).
// Figures go to bench/RESULTS.md by hand; nothing asserts on them.
//
// Run after ./scripts/dev build:  node bench/dashboard_bench.mjs
import { createRequire } from "node:module";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";
import {
  catalogueSpec,
  sourceDir,
  startBrowser,
  startServer,
  submitPair,
  waitForBatch,
} from "../tests/browser/harness.mjs";

const require = createRequire(join(sourceDir, "web-dashboard", "package.json"));
const uplotScript = require.resolve("uplot/dist/uPlot.iife.min.js");
const uplotCss = join(dirname(uplotScript), "uPlot.min.css");
const REPEATS = 5;

function median(values) {
  const s = [...values].sort((a, b) => a - b);
  return s[Math.floor(s.length / 2)];
}

async function drawBench(page) {
  await page.setContent("<!doctype html><html><body><div id=c style='width:1300px'></div></body></html>");
  await page.addStyleTag({ path: uplotCss });
  await page.addScriptTag({ path: uplotScript });
  const rows = [];
  for (const n of [1e4, 1e5, 1e6]) {
    const create = [];
    const zoom = [];
    // The first chart of a page also pays for canvas and font set-up: one warm-up, dropped.
    for (let k = -1; k < REPEATS; ++k) {
      const t = await page.evaluate((n) => {
        const x = new Float64Array(n);
        const y = new Float64Array(n);
        // A focused-group-like signal: a wave packet with a slow drift.
        for (let i = 0; i < n; ++i) {
          const s = (60 * i) / (n - 1);
          x[i] = s;
          y[i] = 0.2 * Math.exp(-(((s - 30) / 6) ** 2)) * Math.cos(2 * Math.PI * 0.5 * s) + 0.02 * Math.sin(0.3 * s);
        }
        const el = document.getElementById("c");
        el.replaceChildren();
        // uPlot draws in a microtask after a change; its "draw" hook says it is done.
        let drawn;
        const opts = {
          width: 1300,
          height: 170,
          pxAlign: false,
          scales: { x: { time: false } },
          series: [{}, { stroke: "#202020", width: 1.25, points: { show: false } }],
          hooks: { draw: [() => drawn?.()] },
        };
        const next = () => new Promise((r) => (drawn = r));
        return (async () => {
          let wait = next();
          const t0 = performance.now();
          const u = new uPlot(opts, [x, y], el);
          await wait;
          const t1 = performance.now();
          wait = next();
          u.setScale("x", { min: 25, max: 35 });
          await wait;
          const t2 = performance.now();
          u.destroy();
          return [t1 - t0, t2 - t1];
        })();
      }, n);
      if (k < 0) continue;
      create.push(t[0]);
      zoom.push(t[1]);
    }
    rows.push({ points: n, create_ms: median(create), zoom_ms: median(zoom) });
  }
  return rows;
}

async function pairBench(page) {
  const server = await startServer();
  try {
    const spec = await catalogueSpec("F11");
    const submitted = await submitPair(server.base, spec, "bench");
    const batch = await waitForBatch(server.base, submitted.batch.id);
    const times = [];
    for (let k = 0; k < REPEATS; ++k) {
      const t0 = Date.now();
      await page.goto(`${server.base}/?view=pair&batch=${batch.id}`);
      await page.waitForSelector(".page-pair[data-drawn=true]", { timeout: 60_000 });
      times.push(Date.now() - t0);
    }
    return { page_ms: median(times), runs: REPEATS };
  } finally {
    await server.stop();
  }
}

const browser = await startBrowser();
try {
  const draw = await drawBench(browser.page);
  console.log("uPlot draw (median of 5), 1300 x 170 px:");
  for (const r of draw) {
    console.log(`  ${r.points.toExponential(0)} points: create + draw ${r.create_ms.toFixed(1)} ms, zoom redraw ${r.zoom_ms.toFixed(1)} ms`);
  }
  const pair = await pairBench(browser.page);
  console.log(`F11 pair page, navigation to five rows drawn (median of ${pair.runs}): ${pair.page_ms} ms`);
} finally {
  await browser.stop();
}
