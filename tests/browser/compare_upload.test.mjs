// Experiment against simulation (issue 8): a "measured" pair uploaded from the submit
// page's upload form -- the simulated F11 twins' eta.WG9, surge and pitch scaled by 1.1, so
// the references are analytic: NRMSE = 0.1, correlation = 1, peak ratio = 1.1, lag = 0,
// and every part 1.1 times the simulated part (the decomposition is linear) -- then the
// pair page of the upload and the compare view of runs (with the server's metrics, also
// over a zoomed window) and of pairs. A CSV the server refuses shows its message at the
// file input.
import assert from "node:assert/strict";
import { test } from "node:test";
import { api, catalogueSpec, chartReports, close, submitPair, waitForBatch, withServerAndBrowser } from "./harness.mjs";

const SCALE = 1.1;
const CHANNELS = ["eta.WG9", "surge", "pitch"];
// Scaled float64 samples: the ratios hold to rounding of 12001-sample sums and maxima.
const RATIO_REL = 1e-12;

async function measuredCsv(base, runId, scale) {
  const { series } = await api(base, "GET", `/api/v1/runs/${runId}/series?channels=${CHANNELS.join(",")}`);
  const n = series[0].values.length;
  const lines = [["time", ...CHANNELS].join(",")];
  for (let i = 0; i < n; ++i) {
    const t = series[0].startTimeS + i * series[0].dtS;
    lines.push([t, ...CHANNELS.map((c) => series.find((s) => s.channel === c).values[i] * scale)].join(","));
  }
  return `${lines.join("\n")}\n`;
}

test("an uploaded pair against the simulated one", async () => {
  await withServerAndBrowser("compare_upload", async ({ server, page }) => {
    const spec = await catalogueSpec("F11");
    const simulated = await submitPair(server.base, spec, "simulated");
    const sim = await waitForBatch(server.base, simulated.batch.id);
    assert.equal(sim.state, "RUN_STATE_SUCCEEDED");
    const [simCrest, simTrough] = simulated.runs;
    const crestCsv = await measuredCsv(server.base, simCrest.id, SCALE);
    const troughCsv = await measuredCsv(server.base, simTrough.id, SCALE);

    await page.goto(`${server.base}/?view=submit`);
    await page.waitForSelector("#upload-file");

    // A record with a gap: refused, with the reader's message at the file input.
    const broken = crestCsv.split("\n");
    broken[3] = broken[3].replace(/,[^,]*$/, ",nan");
    await page.setInputFiles("#upload-file", { name: "broken.csv", mimeType: "text/csv", buffer: Buffer.from(broken.join("\n")) });
    await page.fill("#upload-case", "F11-basin");
    await page.selectOption("#upload-into", "PAIR");
    await page.click(".upload-form button[type=submit]");
    await page.locator("#upload-file-error").waitFor({ state: "visible" });
    assert.match(await page.textContent("#upload-file-error"), /body/);
    assert.equal(await page.getAttribute("#upload-file", "aria-invalid"), "true");
    const before = (await api(server.base, "GET", "/api/v1/runs")).runs.length;
    assert.equal(before, 2, "the refused upload made a run");

    // The crest twin into a new pair; the form then offers the trough twin into it.
    await page.setInputFiles("#upload-file", { name: "crest.csv", mimeType: "text/csv", buffer: Buffer.from(crestCsv) });
    await page.click(".upload-form button[type=submit]");
    await page.locator("#uploaded-run").waitFor({ state: "visible" });
    assert.equal(await page.locator("#upload-file-error").isVisible(), false);
    assert.equal(await page.inputValue("#upload-into"), "join");
    assert.equal(await page.inputValue("#upload-phase"), "180");
    const measuredBatch = await page.inputValue("#upload-batch");
    await page.setInputFiles("#upload-file", { name: "trough.csv", mimeType: "text/csv", buffer: Buffer.from(troughCsv) });
    await page.click(".upload-form button[type=submit]");
    await page.waitForFunction(() => document.getElementById("upload-result")?.textContent.includes("has 2 of 2 twins"));
    const meas = await waitForBatch(server.base, measuredBatch);
    assert.equal(meas.state, "RUN_STATE_SUCCEEDED", "the uploaded pair did not decompose");
    const [measCrest, measTrough] = meas.runIds;
    const measRun = await api(server.base, "GET", `/api/v1/runs/${measCrest}`);
    assert.equal(measRun.source, "RUN_SOURCE_MEASURED");

    // Its pair page: the paper's rows, the odd part 1.1 times the simulated one.
    await page.click("#uploaded-pair");
    await page.waitForSelector(".page-pair[data-drawn=true]", { timeout: 60_000 });
    const rows = await chartReports(page);
    assert.deepEqual(
      rows.slice(0, 5).map((r) => r.title),
      ["elevation at WG9", "surge total", "surge odd", "surge even sub", "surge even super"],
    );
    const simOdd = (await api(server.base, "GET", `/api/v1/batches/${sim.id}/decomposition/series?channels=surge.odd`)).series[0]
      .values;
    const maxAbs = (v) => Math.max(...v.map(Math.abs));
    close(rows[2].series[0].maxAbs, SCALE * maxAbs(simOdd), RATIO_REL, 0, "measured surge.odd peak");

    // Runs compared, the simulation as the reference: the server's metrics in the table.
    await page.goto(`${server.base}/?view=compare&runs=${simCrest.id},${measCrest}&ch=eta.WG9,surge`);
    await page.waitForSelector("#compare-metrics tbody tr");
    const metrics = await page.$$eval("#compare-metrics tbody tr", (trs) =>
      trs.map((tr) => [...tr.children].map((c) => c.textContent.trim())),
    );
    // Columns: channel, NRMSE, correlation, peak ratio, lag, correlation at lag, samples.
    assert.deepEqual(
      metrics.map((m) => m[0]),
      ["eta.WG9", "surge"],
    );
    for (const m of metrics) {
      close(Number(m[1]), SCALE - 1, 1e-3, 0, `${m[0]} NRMSE`);
      close(Number(m[2]), 1, 0, 1e-4, `${m[0]} correlation`);
      close(Number(m[3]), SCALE, 1e-3, 0, `${m[0]} peak ratio`);
      close(Number(m[4]), 0, 0, 1e-9, `${m[0]} lag [s]`);
      assert.equal(m[6], String(Math.round(spec.duration * spec.output_rate_hz) + 1), `${m[0]} samples`);
    }
    const plotted = await chartReports(page);
    assert.deepEqual(plotted.map((r) => [r.title, r.series.length]), [["eta.WG9", 2], ["surge", 2]]);
    close(plotted[1].series[1].maxAbs / plotted[1].series[0].maxAbs, SCALE, RATIO_REL, 0, "plotted surge ratio");

    // Zoomed: the metrics are asked again over the window.
    const over = await page.locator("figure.chart[aria-label='surge'] .u-over").boundingBox();
    await page.mouse.move(over.x + over.width * 0.4, over.y + over.height / 2);
    await page.mouse.down();
    await page.mouse.move(over.x + over.width * 0.6, over.y + over.height / 2, { steps: 6 });
    await page.mouse.up();
    await page.waitForFunction(() => document.querySelector("#compare-metrics caption")?.textContent.includes("zoomed"));
    const zoomedSamples = Number(await page.textContent("#compare-metrics tbody tr td:last-child"));
    // 0.4 to 0.6 of 60 s at 200 Hz: about 2400 samples.
    close(zoomedSamples, 0.2 * spec.duration * spec.output_rate_hz, 0.05, 0, "samples in the zoomed window");

    // Pairs compared part by part: the upload is 1.1 times the simulation in every row.
    await page.goto(`${server.base}/?view=compare&pairs=${sim.id},${measuredBatch}&response=surge`);
    await page.waitForSelector(".page-compare[data-drawn=true]", { timeout: 60_000 });
    const charts = await chartReports(page);
    const parts = charts.slice(0, 5);
    assert.deepEqual(
      parts.map((r) => r.title),
      ["eta.WG9 crest", "surge total (crest)", "surge odd", "surge even sub", "surge even super"],
    );
    for (const r of parts) {
      assert.equal(r.series.length, 2, r.title);
      close(r.series[1].maxAbs / r.series[0].maxAbs, SCALE, 1e-9, 0, `${r.title}: upload / simulation`);
    }
    // Two pairs: the server's part-by-part comparison (CompareDecompositions). The upload B
    // is SCALE times the simulation A, so each part's B - A is (SCALE - 1) times A's part,
    // and the table's peak ratio is SCALE, NRMSE SCALE - 1, correlation 1.
    assert.equal(charts.length, 6, charts.map((r) => r.title).join(", "));
    const difference = charts[5];
    assert.match(difference.title, /^surge parts: batch \d+ .* - batch \d+/);
    assert.deepEqual(difference.series.map((s) => s.label), ["odd B - A", "even_sub B - A", "even_super B - A"]);
    const byTitle = { odd: "surge odd", even_sub: "surge even sub", even_super: "surge even super" };
    for (const s of difference.series) {
      const part = parts.find((r) => r.title === byTitle[s.label.split(" ")[0]]);
      close(s.maxAbs, (SCALE - 1) * part.series[0].maxAbs, 1e-6, 0, `${s.label}: (SCALE - 1) x the simulation's part`);
    }
    const partMetrics = await page.$$eval("#compare-part-metrics tbody tr", (trs) =>
      trs.map((tr) => [tr.dataset.part, ...[...tr.querySelectorAll("td")].map((td) => td.textContent.trim())]),
    );
    assert.deepEqual(partMetrics.map((m) => m[0]), ["surge.odd", "surge.even_sub", "surge.even_super"]);
    for (const m of partMetrics) {
      // Columns after the part: unit, peak A, peak B, peak ratio, RMS diff, NRMSE, correlation, lag, samples.
      assert.equal(m[1], "m", `${m[0]} unit`);
      close(Number(m[4]), SCALE, 1e-3, 0, `${m[0]} peak ratio`);
      close(Number(m[6]), SCALE - 1, 1e-3, 0, `${m[0]} NRMSE`);
      close(Number(m[7]), 1, 0, 1e-4, `${m[0]} correlation`);
    }
    assert.ok(measTrough, "the trough twin is a member");
  });
});
