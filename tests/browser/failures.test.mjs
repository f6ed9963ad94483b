// Failures shown where they happen (issue 8: "its error if it failed"): on the test bed
// (the shipped serve code over a sine engine whose spec can make the run throw half-way),
// a failed run's page shows the engine's message as an alert; a pair with a failed twin
// shows that twin's error on its pair page instead of a figure, and the list shows the
// FAILED run and batch.
import assert from "node:assert/strict";
import { test } from "node:test";
import { api, waitForBatch, withServerAndBrowser } from "./harness.mjs";

const MESSAGE = "the solver diverged at t = 1.0 s";
const spec = (extra) => JSON.stringify({ name: "faults", wave: { type: "focused", focus_amplitude: 0.02, tp: 1.0 }, duration: 2.0, dt: 0.01, ...extra });

test("failed runs and pairs show their errors", async () => {
  await withServerAndBrowser(
    "failures",
    async ({ server, page }) => {
      const single = await api(server.base, "POST", "/api/v1/runs", { specJson: spec({ fail: MESSAGE }) });
      const runId = single.runs[0].id;
      const failed = await waitForBatch(server.base, single.batch.id);
      assert.equal(failed.state, "RUN_STATE_FAILED");

      await page.goto(`${server.base}/?view=run&id=${runId}`);
      const alert = page.locator(".page-run .notice-error[role=alert]");
      await alert.waitFor({ state: "visible" });
      assert.match(await alert.textContent(), new RegExp(`The run failed: .*${MESSAGE.replace(/[.]/g, "\\.")}`));
      assert.equal(await page.getAttribute(".page-run [data-state]", "data-state"), "FAILED");
      assert.equal(await page.locator(".page-run figure.chart").count(), 0, "a failed run has no plots");

      // A pair whose twins both fail (the phase does not change the spec's "fail").
      const pair = await api(server.base, "POST", "/api/v1/pairs", { baseSpecsJson: [spec({ fail: MESSAGE })] });
      const batch = await waitForBatch(server.base, pair.batch.id);
      assert.equal(batch.state, "RUN_STATE_FAILED");
      await page.goto(`${server.base}/?view=pair&batch=${batch.id}`);
      await page.waitForSelector(".page-pair .notice-error[role=alert]");
      const errors = await page.$$eval(".page-pair .notice-error", (els) => els.map((e) => e.textContent));
      for (const id of batch.runIds) {
        assert.ok(
          errors.some((e) => e.includes(`Run ${id} failed`) && e.includes(MESSAGE)),
          `no error for run ${id}: ${errors.join(" | ")}`,
        );
      }
      assert.equal(await page.locator(".page-pair figure.chart").count(), 0, "a failed pair has no figure");

      // The list.
      await page.goto(`${server.base}/?view=runs&state=FAILED`);
      await page.waitForSelector(`#runs tr[data-run-id="${runId}"][data-state="FAILED"]`);
      assert.equal(await page.locator("#runs tr[data-run-id]").count(), 3);
      assert.equal(await page.locator(`#batches tr[data-batch-id="${batch.id}"][data-state="FAILED"]`).count(), 1);
    },
    { binary: "basintwin-server-testbed" },
  );
});

// Compare overlays groups of one multi-case batch, each item with its own group ("ID:G"):
// the batch's two groups are the sine engine at A = 0.02 and 0.04 m, so the odd part of
// group 1 is exactly twice group 0's (eta = A cos(w t) + A^2 cos(2 w t): odd = A cos).
test("compare overlays two groups of one batch", async () => {
  await withServerAndBrowser(
    "compare_groups",
    async ({ server, page }) => {
      const pair = await api(server.base, "POST", "/api/v1/pairs", {
        baseSpecsJson: [spec({ wave: { type: "focused", focus_amplitude: 0.02, tp: 1.0 } }), spec({ wave: { type: "focused", focus_amplitude: 0.04, tp: 1.0 } })],
      });
      const batch = await waitForBatch(server.base, pair.batch.id);
      assert.equal(batch.state, "RUN_STATE_SUCCEEDED");
      assert.equal(batch.groupCount, 2);
      await page.goto(`${server.base}/?view=compare&pairs=${batch.id}:0,${batch.id}:1`);
      await page.waitForSelector(".page-compare[data-drawn=true]", { timeout: 60_000 });
      const reports = await page.evaluate(() => window.basintwin.charts());
      const odd = reports.find((r) => r.title.includes("odd"));
      assert.ok(odd, reports.map((r) => r.title).join(", "));
      assert.deepEqual(
        odd.series.map((s) => s.label.match(/group \d/)?.[0]),
        ["group 0", "group 1"],
        odd.series.map((s) => s.label).join(" | "),
      );
      const ratio = odd.series[1].maxAbs / odd.series[0].maxAbs;
      assert.ok(Math.abs(ratio - 2) < 1e-9, `odd ratio ${ratio}`);
      // A group the batch lacks is refused naming the groups it has.
      await page.goto(`${server.base}/?view=compare&pairs=${batch.id}:0,${batch.id}:5`);
      await page.waitForSelector(".page-compare .notice-error");
      assert.match(await page.textContent(".page-compare .notice-error"), /has no group 5 \(groups 0 to 1\)/);
    },
    { binary: "basintwin-server-testbed" },
  );
});

// The lists page 50 rows at a time, newest first, paged by the server (294 batches once
// made a 16,000 px page, and the page fetched every run): 260 single runs of the test bed's
// sine engine make 260 runs and 260 batches; the first page shows the newest 50 of each,
// fetched as one page of 50 (order=newest_first, never a page of 1000), "older" walks down
// to the last 10, "newer" back up; a run submitted meanwhile appears on the newest page.
test("run and batch lists page newest first on the server", async () => {
  await withServerAndBrowser(
    "lists_paged",
    async ({ server, page }) => {
      const total = 260;
      let last;
      for (let i = 0; i < total; ++i) {
        last = await api(server.base, "POST", "/api/v1/runs", {
          specJson: spec({ wave: { type: "focused", focus_amplitude: 0.0001 * (i + 1), tp: 1.0 } }),
        });
      }
      await waitForBatch(server.base, last.batch.id);
      const listings = [];
      page.on("request", (request) => {
        const url = new URL(request.url());
        if (url.pathname === "/api/v1/runs" || url.pathname === "/api/v1/batches") listings.push(url.pathname + url.search);
      });
      await page.goto(`${server.base}/?view=runs`);
      await page.waitForFunction(() => document.querySelectorAll("#runs tbody tr").length === 50);
      const ids = async (table) => page.$$eval(`#${table} tbody tr`, (trs) => trs.map((tr) => Number(tr.querySelector("td").textContent)));
      const firstRuns = await ids("runs");
      assert.equal(firstRuns[0], Number(last.runs[0].id), "the newest run first");
      assert.deepEqual(firstRuns, [...firstRuns].sort((a, b) => b - a), "newest first");
      assert.equal(await page.textContent("#runs-pager-info"), "1 to 50, newest first");
      assert.equal((await ids("batches")).length, 50);
      assert.equal(await page.textContent("#batches-pager-info"), "1 to 50, newest first");
      assert.ok(listings.length >= 2, listings.join(" "));
      for (const l of listings) {
        assert.match(l, /order=newest_first/, `${l}: not the server's newest-first paging`);
        assert.match(l, /page_size=50(&|$)/, `${l}: fetched more than a page`);
      }
      // Down to the oldest page: 5 pages of 50, then 10.
      const seen = new Set(firstRuns);
      for (let p = 1; p <= 5; ++p) {
        await page.click("#runs-older");
        await page.waitForFunction((first) => document.querySelector("#runs-pager-info")?.textContent.startsWith(`${first} to`), 50 * p + 1);
        for (const id of await ids("runs")) {
          assert.ok(!seen.has(id), `run ${id} shown on two pages`);
          seen.add(id);
        }
      }
      assert.equal(await page.textContent("#runs-pager-info"), "251 to 260, newest first");
      assert.ok(await page.isDisabled("#runs-older"));
      assert.equal(seen.size, total, "every run on exactly one page");
      assert.equal(Math.min(...seen), Number(last.runs[0].id) - total + 1);
      for (let p = 4; p >= 0; --p) {
        await page.click("#runs-newer");
        await page.waitForFunction((first) => document.querySelector("#runs-pager-info")?.textContent.startsWith(`${first} to`), 50 * p + 1);
      }
      assert.ok(await page.isDisabled("#runs-newer"));
      assert.deepEqual(await ids("runs"), firstRuns);
      // A new run appears at the top of the newest page, live.
      const fresh = await api(server.base, "POST", "/api/v1/runs", {
        specJson: spec({ wave: { type: "focused", focus_amplitude: 0.5, tp: 1.0 } }),
      });
      await page.waitForSelector(`#runs tr[data-run-id="${fresh.runs[0].id}"]`);
      assert.equal((await ids("runs"))[0], Number(fresh.runs[0].id));
      assert.equal((await ids("runs")).length, 50);
      // A page shorter than 50 rows needs no pager.
      await page.goto(`${server.base}/?view=runs&batch=${last.batch.id}`);
      await page.waitForFunction(() => document.querySelectorAll("#runs tbody tr").length === 1);
      assert.ok(await page.locator("[aria-label='pages of runs']").isHidden());
    },
    { binary: "basintwin-server-testbed" },
  );
});
