// The run list updates live (issue 8): the page is open before anything is submitted; a
// pair submitted over the API appears, progresses and finishes in the list through the
// server-sent events, with no reload.
import assert from "node:assert/strict";
import { test } from "node:test";
import { RUN_FINISH_MS, api, catalogueSpec, submitPair, withServerAndBrowser } from "./harness.mjs";

test("the run list shows a pair appear, run and finish without a reload", async () => {
  await withServerAndBrowser("runs_live", async ({ server, page }) => {
    await page.goto(`${server.base}/?view=runs`);
    await page.waitForFunction(() => document.getElementById("live")?.textContent === "live");
    await page.waitForSelector("#runs td.empty");
    const origin = await page.evaluate(() => performance.timeOrigin);

    // Every state each run row shows, as the page changes it.
    await page.evaluate(() => {
      window.__seen = {};
      const note = () => {
        for (const row of document.querySelectorAll("#runs tr[data-run-id], #batches tr[data-batch-id]")) {
          const key = row.dataset.runId ? `run ${row.dataset.runId}` : `batch ${row.dataset.batchId}`;
          const list = (window.__seen[key] ??= []);
          if (list[list.length - 1] !== row.dataset.state) list.push(row.dataset.state);
        }
      };
      new MutationObserver(note).observe(document.getElementById("main"), { subtree: true, childList: true, attributes: true });
    });

    const spec = await catalogueSpec("F11");
    const submitted = await submitPair(server.base, spec, "live-list");
    const runIds = submitted.runs.map((r) => r.id);
    const batchId = submitted.batch.id;
    assert.equal(runIds.length, 2);

    for (const id of runIds) await page.waitForSelector(`#runs tr[data-run-id="${id}"]`, { timeout: 30_000 });
    await page.waitForSelector(`#batches tr[data-batch-id="${batchId}"]`, { timeout: 30_000 });
    for (const id of runIds) {
      await page.waitForSelector(`#runs tr[data-run-id="${id}"][data-state="SUCCEEDED"]`, { timeout: RUN_FINISH_MS });
    }
    // A pair batch succeeds once its decomposition is stored.
    await page.waitForSelector(`#batches tr[data-batch-id="${batchId}"][data-state="SUCCEEDED"]`, { timeout: RUN_FINISH_MS });

    const seen = await page.evaluate(() => window.__seen);
    for (const id of runIds) {
      const states = seen[`run ${id}`];
      assert.ok(states, `run ${id} was never shown`);
      assert.equal(states[states.length - 1], "SUCCEEDED");
      assert.ok(
        states.some((s) => s === "QUEUED" || s === "RUNNING"),
        `run ${id} was shown only as ${states.join(" -> ")}: the list did not follow it live`,
      );
    }
    const rows = await page.$$eval(`#runs tr[data-run-id]`, (trs) =>
      trs.map((tr) => [...tr.querySelectorAll("td")].map((td) => td.textContent.trim())),
    );
    // Columns: run, batch, case, phase, source, state, progress, created, finished, duration.
    for (const cells of rows) {
      assert.equal(cells[1], batchId);
      assert.equal(cells[2], "F11");
      assert.equal(cells[5], "SUCCEEDED");
      assert.equal(cells[6], "100 %");
      assert.match(cells[7], /^\d{4}-\d\d-\d\d \d\d:\d\d:\d\d$/);
      assert.match(cells[8], /^\d{4}-\d\d-\d\d \d\d:\d\d:\d\d$/);
      assert.match(cells[9], /\d (ms|s|min)/);
    }
    assert.deepEqual(rows.map((c) => c[3]).sort(), ["0°", "180°"]);
    assert.equal(await page.evaluate(() => performance.timeOrigin), origin, "the page reloaded");

    // Cancelling from the list: a long run (600 s simulated) is cancelled by its row's
    // button while it runs, and the row says so, still without a reload.
    const long = { ...spec, name: "F11-long", duration: 600, wave: { ...spec.wave } };
    delete long.wave.n_frequencies; // the default keeps the group from repeating in 600 s
    const single = await api(server.base, "POST", "/api/v1/runs", { specJson: JSON.stringify(long) });
    const longId = single.runs[0].id;
    await page.waitForSelector(`#runs tr[data-run-id="${longId}"][data-state="RUNNING"]`, { timeout: RUN_FINISH_MS });
    await page.click(`#runs tr[data-run-id="${longId}"] button[aria-label="cancel run ${longId}"]`);
    await page.waitForSelector(`#runs tr[data-run-id="${longId}"][data-state="CANCELLED"]`, { timeout: 60_000 });
    const cancelled = await api(server.base, "GET", `/api/v1/runs/${longId}`);
    assert.equal(cancelled.state, "RUN_STATE_CANCELLED");
    assert.ok(cancelled.progress < 1, `the cancelled run reached progress ${cancelled.progress}`);
    assert.equal(await page.evaluate(() => performance.timeOrigin), origin, "the page reloaded");

    // Deleting the finished pair's batch (as another client would: over the API) takes its
    // rows off the open list, from the stream's deletion event, still without a reload; the
    // cancelled run's row stays.
    const pairBatch = submitted.batch.id;
    await page.waitForSelector(`#batches tr[data-batch-id="${pairBatch}"]`);
    const deleted = await api(server.base, "POST", "/api/v1/delete", { batchIds: [pairBatch] });
    assert.deepEqual([...deleted.runIds].sort(), [...runIds].sort());
    for (const id of runIds) {
      await page.waitForSelector(`#runs tr[data-run-id="${id}"]`, { state: "detached", timeout: 10_000 });
    }
    await page.waitForSelector(`#batches tr[data-batch-id="${pairBatch}"]`, { state: "detached", timeout: 10_000 });
    assert.ok(await page.$(`#runs tr[data-run-id="${longId}"]`), "the cancelled run's row went too");
    assert.equal(await page.evaluate(() => performance.timeOrigin), origin, "the page reloaded");

    // Its run page says it was cancelled.
    await page.click(`#runs tr[data-run-id="${longId}"] td:first-child a`);
    await page.waitForSelector(".page-run [data-state=CANCELLED]");
    assert.match(await page.textContent(".page-run .messages"), /cancelled/);
  });
});
