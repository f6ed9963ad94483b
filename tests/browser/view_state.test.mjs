// View state in the URL survives a reload (issue 8): a pair page's response, gauge and
// zoom window, a run page's channels, the run list's filters; zooming writes the window
// into the URL; the compare view overlays and scales pairs from its link.
import assert from "node:assert/strict";
import { test } from "node:test";
import { api, catalogueSpec, chartReports, close, submitPair, waitForBatch, withServerAndBrowser } from "./harness.mjs";

async function pairDrawn(page) {
  await page.waitForSelector(".page-pair[data-drawn=true]", { timeout: 60_000 });
}

function windowOf(url) {
  const p = new URL(url).searchParams;
  return [Number(p.get("from")), Number(p.get("to"))];
}

test("views are links: reloads keep them, zooming writes them", async () => {
  await withServerAndBrowser("view_state", async ({ server, page }) => {
    const spec = await catalogueSpec("F11");
    const submitted = await submitPair(server.base, spec, "view-state");
    const batch = await waitForBatch(server.base, submitted.batch.id);
    assert.equal(batch.state, "RUN_STATE_SUCCEEDED");

    // A pair view from its link.
    await page.goto(`${server.base}/?view=pair&batch=${batch.id}&response=pitch&gauge=eta.WG3&from=25&to=40`);
    await pairDrawn(page);
    assert.equal(await page.inputValue("#pair-response"), "pitch");
    assert.equal(await page.inputValue("#pair-gauge"), "eta.WG3");
    let reports = (await chartReports(page)).filter((r) => !r.title.includes("spectra"));
    assert.equal(reports[0].title, "elevation at WG3");
    for (const r of reports) assert.deepEqual([r.x.min, r.x.max], [25, 40], `${r.title} does not show the linked window`);

    // Zoom by dragging across the odd row: every row follows, and the URL records it.
    const over = page.locator("figure.chart[aria-label='pitch odd'] .u-over");
    const box = await over.boundingBox();
    await page.mouse.move(box.x + box.width * 0.2, box.y + box.height / 2);
    await page.mouse.down();
    await page.mouse.move(box.x + box.width * 0.6, box.y + box.height / 2, { steps: 8 });
    await page.mouse.up();
    await page.waitForFunction(() => !/[?&]from=25&to=40(&|$)/.test(location.search));
    const [from, to] = windowOf(page.url());
    assert.ok(from > 25 && to < 40 && to > from, `zoomed window ${from}..${to}`);
    // About 0.2 to 0.6 of 25..40 s (the drag's ends are rounded to pixels).
    close(from, 28, 0, 0.3, "zoom start [s]");
    close(to, 34, 0, 0.3, "zoom end [s]");
    reports = (await chartReports(page)).filter((r) => !r.title.includes("spectra"));
    for (const r of reports) {
      close(r.x.min, from, 0, 1e-9, `${r.title} start`);
      close(r.x.max, to, 0, 1e-9, `${r.title} end`);
    }

    // Reload: the same view.
    await page.reload();
    await pairDrawn(page);
    assert.equal(await page.inputValue("#pair-response"), "pitch");
    assert.equal(await page.inputValue("#pair-gauge"), "eta.WG3");
    reports = (await chartReports(page)).filter((r) => !r.title.includes("spectra"));
    for (const r of reports) {
      close(r.x.min, from, 0, 1e-9, `${r.title} start after reload`);
      close(r.x.max, to, 0, 1e-9, `${r.title} end after reload`);
    }

    // One cursor through every row: hovering one row moves the time readout of all.
    const hover = await page.locator("figure.chart[aria-label='pitch even sub'] .u-over").boundingBox();
    await page.mouse.move(hover.x + hover.width * 0.5, hover.y + hover.height / 2);
    await page.waitForFunction(() =>
      [...document.querySelectorAll(".plots figure.chart .u-legend .u-series:first-child .u-value")].every((e) =>
        /^\d/.test(e.textContent),
      ),
    );
    const readouts = await page.$$eval(".plots figure.chart .u-legend .u-series:first-child .u-value", (els) =>
      els.map((e) => Number(e.textContent)),
    );
    assert.equal(readouts.length, 5);
    for (const t of readouts) close(t, readouts[0], 0, 0.0051, "cursor time in every row [s]");
    close(readouts[0], (from + to) / 2, 0, (to - from) / 50, "cursor time at the middle of the window [s]");

    // A double click shows the whole record again and takes the window out of the URL.
    await page.locator("figure.chart[aria-label='pitch odd'] .u-over").dblclick();
    await page.waitForFunction(() => !/[?&]from=/.test(location.search));
    reports = (await chartReports(page)).filter((r) => !r.title.includes("spectra"));
    for (const r of reports) assert.deepEqual([r.x.min, r.x.max], [0, spec.duration], `${r.title} after the reset`);

    // A run page's channels.
    const crest = submitted.runs[0].id;
    await page.goto(`${server.base}/?view=run&id=${crest}&ch=eta.WG3,heave`);
    await page.waitForFunction(() => window.basintwin.charts().length === 2);
    assert.deepEqual((await chartReports(page)).map((r) => r.title), ["eta.WG3", "heave"]);
    await page.check("#ch-pitch");
    await page.waitForFunction(() => window.basintwin.charts().length === 3);
    assert.match(page.url(), /[?&]ch=eta\.WG3,heave,pitch(&|$)/);
    await page.reload();
    await page.waitForFunction(() => window.basintwin.charts().length === 3);
    assert.deepEqual((await chartReports(page)).map((r) => r.title), ["eta.WG3", "heave", "pitch"]);
    assert.equal(await page.isChecked("#ch-pitch"), true);

    // The run list's filters.
    await page.goto(`${server.base}/?view=runs`);
    await page.waitForSelector("#runs tr[data-run-id]");
    await page.selectOption("#filter-state", "SUCCEEDED");
    await page.waitForURL(/[?&]state=SUCCEEDED/);
    await page.fill("#filter-case", "F11");
    await page.click("form.filters button[type=submit]");
    await page.waitForURL(/[?&]case=F11/);
    await page.reload();
    await page.waitForSelector("#runs tr[data-run-id]");
    assert.equal(await page.inputValue("#filter-state"), "SUCCEEDED");
    assert.equal(await page.inputValue("#filter-case"), "F11");
    assert.equal(await page.locator("#runs tr[data-run-id]").count(), 2);
    // In-page navigation keeps the history: to a run and back to the filtered list.
    await page.click(`#runs tr[data-run-id="${crest}"] td:first-child a`);
    await page.waitForURL(new RegExp(`[?&]view=run&id=${crest}(&|$)`));
    await page.goBack();
    await page.waitForSelector("#runs tr[data-run-id]");
    assert.equal(await page.inputValue("#filter-state"), "SUCCEEDED");
    assert.equal(await page.locator("#runs tr[data-run-id]").count(), 2);

    // The compare view from its link: the pair against itself, scaled by A and A^2.
    const a = spec.wave.focus_amplitude;
    await page.goto(`${server.base}/?view=compare&pairs=${batch.id}&response=surge&norm=amplitude`);
    await page.waitForSelector(".page-compare[data-drawn=true]", { timeout: 60_000 });
    const compared = await chartReports(page);
    const odd = (await api(server.base, "GET", `/api/v1/batches/${batch.id}/decomposition/series?channels=surge.odd,surge.even_sub`))
      .series;
    const maxAbs = (v) => Math.max(...v.map(Math.abs));
    const oddRow = compared.find((r) => r.title === "surge odd / A");
    const subRow = compared.find((r) => r.title === "surge even sub / A²");
    assert.ok(oddRow && subRow, `rows: ${compared.map((r) => r.title).join(", ")}`);
    close(oddRow.series[0].maxAbs, maxAbs(odd[0].values) / a, 1e-12, 0, "odd / A");
    close(subRow.series[0].maxAbs, maxAbs(odd[1].values) / (a * a), 1e-12, 0, "even sub / A^2");
    assert.match(oddRow.series[0].label, /A = 0\.196 m/);
  });
});
