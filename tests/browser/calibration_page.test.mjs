// The calibration pages (docs/dashboard.md, docs/calibration.md "The server job") on the
// REAL server: a small synthetic fit (the test spar's plate drag and heave damping from a
// heave decay simulated with the truth plus 1 mm of seeded noise, 15 s at 10 Hz: a few seconds) submitted
// over the HTTP API and run to SUCCEEDED; the list shows it, and its page shows the numbers
// the server stored: each parameter's final value and standard deviation, each target's
// cost after the fit, the termination; a cost history plot on a log axis with one point per
// iteration; the fitted, initial and measured curves of the record target, drawn. And a
// fit that runs until cancelled: its page follows it live and its Cancel button stops it.
import assert from "node:assert/strict";
import { test } from "node:test";
import { api, artifactPath, chartReports, fail, withServerAndBrowser } from "./harness.mjs";

// The test spar of server/calibration/test_floaters.hpp.
function spar(plateCd, bHeave) {
  const mass = 1000.0 * 0.25 * Math.PI * 0.16 * 0.8;
  return {
    id: "test-spar",
    mass: { mass, cog: [0, 0, -0.7], inertia: [30, 30, 2] },
    reference_point: [0, 0, 0.2],
    damping: { linear: [0, 0, bHeave, 0, 10, 0] },
    members: [{ name: "hull", a: [0, 0, -0.8], b: [0, 0, 0.5], diameter: 0.4, cd: 0 }],
    heave_plates: [{ name: "plate", center: [0, 0, -0.8], diameter: 0.8, thickness: 0, axial_cd: plateCd, axial_ca: 1 }],
  };
}

const decay = { name: "heave-decay", wave: { type: "still" }, gauges: ["WG9"], duration: 15, output_rate_hz: 10, initial_offset: { heave: 0.08 } };
const spec = {
  name: "browser fit",
  floater: spar(4.0, 40.0),
  calibrated_id: "spar-browser",
  parameters: [
    { path: "heave_plates[plate].axial_cd", lower: 1, upper: 12 },
    { path: "damping.linear[2]", lower: 0, upper: 500, scale: 40 },
  ],
  targets: [{ name: "heave decay", type: "record", case: decay, channels: ["heave"], uncertainty: 1e-3, measured: { simulate: spar(5.5, 50.0), noise: { std: 1e-3, seed: 3 } } }],
};

async function waitForCalibration(base, id, timeoutMs = 120_000) {
  const end = Date.now() + timeoutMs;
  for (;;) {
    const c = await api(base, "GET", `/api/v1/calibrations/${id}`);
    if (["RUN_STATE_SUCCEEDED", "RUN_STATE_FAILED", "RUN_STATE_CANCELLED"].includes(c.state)) return c;
    if (Date.now() > end) fail(`calibration ${id} is still ${c.state} after ${timeoutMs} ms`);
    await new Promise((r) => setTimeout(r, 200));
  }
}

const six = (v) => String(Number(v.toPrecision(6)));

test("a finished calibration's page shows the server's numbers", async () => {
  await withServerAndBrowser("calibration_page", async ({ server, page }) => {
    const submitted = await api(server.base, "POST", "/api/v1/calibrations", { specJson: JSON.stringify(spec), label: "browser" });
    const done = await waitForCalibration(server.base, submitted.id);
    assert.equal(done.state, "RUN_STATE_SUCCEEDED", done.error);
    const full = await api(server.base, "GET", `/api/v1/calibrations/${submitted.id}?details=true`);
    const result = JSON.parse(full.resultJson);
    const history = JSON.parse(full.historyJson);
    assert.equal(result.parameters.length, 2);

    // The list.
    await page.goto(`${server.base}/?view=calibrations`);
    const row = page.locator(`#calibrations tr[data-calibration-id="${submitted.id}"][data-state="SUCCEEDED"]`);
    await row.waitFor();
    assert.match(await row.textContent(), /spar-browser/);

    // The page: parameters, targets, termination, as the server stored them.
    await row.locator("a").first().click();
    await page.waitForSelector("#calibration-parameter-table");
    for (const q of result.parameters) {
      const tr = page.locator(`#calibration-parameter-table tr[data-path="${q.path}"]`);
      assert.equal(await tr.locator('[data-field="final"]').textContent(), six(q.final), q.path);
      assert.equal(await tr.locator('[data-field="std-dev"]').textContent(), six(q.std_dev), q.path);
    }
    const target = page.locator(`#calibration-target-table tr[data-target="heave decay"]`);
    assert.equal(await target.locator('[data-field="cost-after"]').textContent(), six(result.targets[0].cost_after));
    assert.match(await page.locator("#calibration-termination").textContent(), new RegExp(`^${result.termination} after ${result.iterations} iterations`));
    assert.equal(await page.getAttribute(".page-calibration [data-state]", "data-state"), "SUCCEEDED");

    // Plots: the cost history (log y, one point per iteration) and the record's three curves.
    await page.waitForSelector("#calibration-curves figure.chart");
    const charts = await chartReports(page);
    const cost = charts.find((c) => c.title.startsWith("cost"));
    assert.ok(cost, `no cost history chart among ${charts.map((c) => c.title).join(", ")}`);
    assert.equal(cost.series[0].points, history.length);
    assert.equal(cost.x.first, 0);
    assert.equal(cost.x.last, history.length - 1);
    const curve = charts.find((c) => c.title.startsWith("heave decay: heave"));
    assert.ok(curve, "no curve chart");
    assert.deepEqual(curve.series.map((s) => s.label), ["measured", "initial", "fitted"]);
    for (const s of curve.series) assert.equal(s.finite, 151, s.label); // 15 s at 10 Hz
    await page.screenshot({ path: artifactPath("calibration_page.png"), fullPage: true });
  });
});

// A running calibration's page follows the fit live (the server's event stream,
// /api/v1/events?calibration=ID, not a poll: no GET of the record while it runs): the
// iteration count rises and the cost history gains a point per iteration without a reload;
// its Cancel button stops the fit, and the page shows CANCELLED, then reads the details once. The fit: the same two parameters on 300 s decays with
// tolerances no fit reaches, so it runs until cancelled.
test("a running calibration's page is live and cancels", async () => {
  await withServerAndBrowser("calibration_live", async ({ server, page }) => {
    const long = structuredClone(spec);
    long.calibrated_id = "spar-live";
    long.targets[0].case = { ...decay, duration: 300 };
    long.solver = { max_iterations: 200, function_tolerance: 1e-30, gradient_tolerance: 1e-30, parameter_tolerance: 1e-30 };
    const submitted = await api(server.base, "POST", "/api/v1/calibrations", { specJson: JSON.stringify(long) });
    const reads = []; // the page's GETs of this calibration's record (their query strings)
    const streams = [];
    page.on("request", (request) => {
      const url = new URL(request.url());
      if (url.pathname === `/api/v1/calibrations/${submitted.id}` && request.method() === "GET") reads.push(url.search);
      if (url.pathname === "/api/v1/events") streams.push(url.search);
    });
    await page.goto(`${server.base}/?view=calibration&id=${submitted.id}`);
    // Two iterations seen live: iteration 0 (the start) and 1.
    await page.waitForFunction(
      () => {
        const chart = window.basintwin.charts().find((c) => c.title.startsWith("cost"));
        return chart !== undefined && chart.series[0].points >= 2;
      },
      undefined,
      { timeout: 120_000 },
    );
    assert.equal(await page.getAttribute(".page-calibration [data-state]", "data-state"), "RUNNING");
    assert.match(await page.locator('[data-field="iteration"]').textContent(), /^[1-9][0-9]* of at most 200$/);
    assert.deepEqual(streams, [`?calibration=${submitted.id}`]);
    assert.deepEqual(reads, [], "the running calibration's record was polled");
    const t0 = Date.now();
    await page.getByRole("button", { name: "Cancel calibration" }).click();
    await page.waitForSelector('.page-calibration [data-state="CANCELLED"]', { timeout: 10_000 });
    const took = Date.now() - t0;
    assert.ok(took < 10_000, `CANCELLED shown after ${took} ms`);
    const stored = await api(server.base, "GET", `/api/v1/calibrations/${submitted.id}`);
    assert.equal(stored.state, "RUN_STATE_CANCELLED");
    // Once it ended, the page read its details, once.
    const until = Date.now() + 10_000;
    while (reads.length === 0 && Date.now() < until) await new Promise((r) => setTimeout(r, 50));
    await new Promise((r) => setTimeout(r, 500)); // and nothing after it
    assert.deepEqual(reads, ["?details=true"]);
  });
});
