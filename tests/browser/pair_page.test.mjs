// A pair page draws every row with data (issue 8): the F11 pair's five rows in the
// paper's layout on one time axis, each series with all its points, equal to what the API
// serves, and visibly drawn; the spectra and the summary; CSV and PNG downloads. The
// screenshot is kept as build/test-artifacts/pair_page.png.
import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import { test } from "node:test";
import {
  api,
  artifactPath,
  catalogueSpec,
  chartReports,
  close,
  seriesPixels,
  submitPair,
  waitForBatch,
  withServerAndBrowser,
} from "./harness.mjs";

// Sums over 12001 samples in float64, in the page and here, in the same order: equal to
// rounding. The tolerance allows for a different summation order only.
const SUM_REL = 1e-9;
// A 1.25 px line across a 1300 px chart covers well over this many pixels of its colour.
const MIN_LINE_PIXELS = 300;

test("the pair page draws the paper's rows with data, spectra and summary", async () => {
  await withServerAndBrowser("pair_page", async ({ server, page }) => {
    const spec = await catalogueSpec("F11");
    const submitted = await submitPair(server.base, spec, "pair-page");
    const batch = await waitForBatch(server.base, submitted.batch.id);
    assert.equal(batch.state, "RUN_STATE_SUCCEEDED");
    const [crest, trough] = submitted.runs;
    assert.equal(crest.phaseDeg, 0);
    assert.equal(trough.phaseDeg, 180);

    await page.goto(`${server.base}/?view=pair&batch=${batch.id}`);
    await page.waitForSelector(".page-pair[data-drawn=true]", { timeout: 60_000 });
    await page.waitForSelector(".spectra figure.chart", { timeout: 30_000 });
    await page.waitForSelector("#summary tr[data-channel=surge]");

    const reports = await chartReports(page);
    const titles = reports.map((r) => r.title);
    const rowTitles = ["elevation at WG9", "surge total", "surge odd", "surge even sub", "surge even super"];
    assert.deepEqual(titles.slice(0, 5), rowTitles);
    assert.ok(titles[5]?.startsWith("surge amplitude spectra"), `no spectra chart: ${titles.join(", ")}`);

    // Every row: its series have every sample, all finite, not all zero; one time axis.
    const samples = Math.round(spec.duration * spec.output_rate_hz) + 1;
    for (const r of reports.slice(0, 5)) {
      for (const s of r.series) {
        assert.ok(s.points >= samples - 2, `${r.title} / ${s.label}: ${s.points} points, expected about ${samples}`);
        assert.equal(s.finite, s.points, `${r.title} / ${s.label}: non-finite samples`);
        assert.ok(s.maxAbs > 0, `${r.title} / ${s.label}: all zero`);
      }
      assert.deepEqual([r.x.min, r.x.max], [reports[0].x.min, reports[0].x.max], `${r.title}: not on the shared time axis`);
    }
    assert.equal(reports[0].series.length, 2, "the elevation row shows the crest and the trough");
    assert.equal(reports[1].series.length, 2, "the total row shows the crest and the trough");

    // The plotted data are the API's: the crest elevation and the odd part, sample sums.
    const sum = (values) => values.reduce((a, v) => a + v, 0);
    const crestEta = (await api(server.base, "GET", `/api/v1/runs/${crest.id}/series?channels=eta.WG9`)).series[0].values;
    close(reports[0].series[0].sum, sum(crestEta), SUM_REL, 1e-12, "crest eta.WG9 sum");
    const odd = (await api(server.base, "GET", `/api/v1/batches/${batch.id}/decomposition/series?channels=surge.odd`)).series[0]
      .values;
    close(reports[2].series[0].sum, sum(odd), SUM_REL, 1e-12, "surge.odd sum");
    close(reports[2].series[0].maxAbs, Math.max(...odd.map(Math.abs)), 0, 0, "surge.odd max |v|");

    // Drawn: each series' colour covers a line's worth of canvas pixels.
    const pixels = await seriesPixels(page);
    for (const p of pixels) {
      p.counts.forEach((n, i) => assert.ok(n >= MIN_LINE_PIXELS, `${p.title}: series ${i} has ${n} pixels of its colour`));
    }

    // The summary row of the response shows the server's typed summary (runs.proto
    // DecompositionSummary), which says what the deprecated summaryJson says.
    const decomposition = await api(server.base, "GET", `/api/v1/batches/${batch.id}/decomposition`);
    const typed = decomposition.summary.channels.find((c) => c.channel === "surge");
    const ratioOf = (name) => typed.parts.find((p) => p.part === name).ratioToOdd;
    const summary = JSON.parse(decomposition.summaryJson).channels.find((c) => c.channel === "surge");
    for (const part of ["odd", "even", "even_sub", "even_super"]) {
      assert.equal(ratioOf(part), summary.parts[part].ratio_to_odd, `surge.${part} ratio_to_odd`);
    }
    const cells = await page.$$eval("#summary tr[data-channel=surge] td", (tds) => tds.map((td) => td.textContent));
    const pct = (ratio) => {
      const v = ratio * 100;
      return `${v.toFixed(Math.abs(v) >= 100 ? 0 : Math.abs(v) >= 10 ? 1 : 2)} %`;
    };
    // Columns: odd peak, at, even/odd, even sub/odd, even super/odd, free packet.
    assert.equal(cells[3], pct(ratioOf("even_sub")));
    assert.equal(cells[4], pct(ratioOf("even_super")));
    // F11 is unidirectional, so sway is round-off beside surge (about 1e-15 m against 0.08 m):
    // the engine flags it negligible and the page gives it no ratios and no packet.
    assert.equal(typed.negligible, false);
    const sway = decomposition.summary.channels.find((c) => c.channel === "sway");
    assert.equal(sway.negligible, true, `sway: ${JSON.stringify(sway)}`);
    assert.ok(sway.parts.every((p) => p.ratioToOdd === undefined), `sway has no ratios: ${JSON.stringify(sway)}`);
    const swayRow = await page.$eval("#summary tr[data-channel=sway]", (tr) => ({
      head: tr.querySelector("th").textContent,
      cells: [...tr.querySelectorAll("td")].map((td) => td.textContent),
    }));
    assert.ok(swayRow.head.includes("(round-off)"), swayRow.head);
    assert.deepEqual(swayRow.cells.slice(2), ["—", "—", "—", "—"]);

    await page.screenshot({ path: artifactPath("pair_page.png"), fullPage: true });

    // CSV of the odd row: the project's layout, the API's samples exactly.
    const [csvDownload] = await Promise.all([
      page.waitForEvent("download"),
      page.click('button[aria-label="download CSV of surge odd"]'),
    ]);
    const csv = readFileSync(await csvDownload.path(), "utf8").trim().split("\n");
    assert.equal(csv[0], "time,surge.odd");
    assert.equal(csv.length - 1, odd.length);
    csv.slice(1).forEach((line, i) => {
      const value = Number(line.split(",")[1]);
      if (value !== odd[i]) assert.fail(`CSV row ${i + 1}: ${value}, the API has ${odd[i]}`);
    });
    // PNG of a row: a PNG image.
    const [pngDownload] = await Promise.all([
      page.waitForEvent("download"),
      page.click('button[aria-label="download PNG of surge even sub"]'),
    ]);
    const png = readFileSync(await pngDownload.path());
    assert.deepEqual([...png.subarray(0, 8)], [0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]);
    assert.ok(png.length > 5000, `PNG of ${png.length} bytes`);

    // "CSV of all rows": the time series in one file with the time column, the spectra in a
    // second with the frequency column; no frequency bin under the time column (they were
    // merged into one file once).
    const downloads = [];
    page.on("download", (d) => downloads.push(d));
    await page.click("text=CSV of all rows");
    const deadline = Date.now() + 30_000;
    while (downloads.length < 2 && Date.now() < deadline) await page.waitForTimeout(100);
    assert.equal(downloads.length, 2, `downloads: ${downloads.map((d) => d.suggestedFilename())}`);
    const byName = Object.fromEntries(
      await Promise.all(downloads.map(async (d) => [d.suggestedFilename(), readFileSync(await d.path(), "utf8").trim().split("\n")])),
    );
    const timeName = Object.keys(byName).find((n) => !n.includes("frequency"));
    const spectraName = Object.keys(byName).find((n) => n.includes("frequency"));
    assert.ok(timeName && spectraName, Object.keys(byName).join(", "));
    const timeRows = byName[timeName];
    assert.ok(timeRows[0].startsWith("time,"), timeRows[0]);
    assert.equal(timeRows.length - 1, odd.length, "one row per sample of the record");
    assert.ok(byName[spectraName][0].startsWith('"frequency [Hz]",') || byName[spectraName][0].startsWith("frequency [Hz],"), byName[spectraName][0]);
    // PNG of the whole figure (with its title band naming case, batch and group): a PNG.
    const [figure] = await Promise.all([page.waitForEvent("download"), page.click("text=PNG of the figure")]);
    const figurePng = readFileSync(await figure.path());
    assert.deepEqual([...figurePng.subarray(0, 8)], [0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]);

    // The spectra on a log amplitude axis: redrawn, the choice in the URL.
    await page.check("#pair-slog");
    await page.waitForURL(/[?&]slog=1(&|$)/);
    await page.waitForFunction(() => {
      const s = window.basintwin.charts().find((c) => c.title.includes("spectra"));
      return s && s.y.min !== null && s.y.min > 0;
    });

    // Another response: the rows follow, and so does the URL.
    await page.selectOption("#pair-response", "pitch");
    await page.waitForFunction(() => window.basintwin.charts().some((c) => c.title === "pitch even super"));
    assert.match(page.url(), /[?&]response=pitch(&|$)/);
    const pitch = await chartReports(page);
    assert.deepEqual(
      pitch.slice(0, 5).map((r) => r.title),
      ["elevation at WG9", "pitch total", "pitch odd", "pitch even sub", "pitch even super"],
    );
  });
});
