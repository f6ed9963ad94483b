// The dashboard against a server with an access token (issue 22 item 6: it used to show
// raw JSON 401s). The app's files load without the token; the first API refusal brings the
// sign-in form; a wrong token is refused with a message; the right one shows the view that
// was asked for, with its data; the token is sent as the bearer header, kept in this tab's
// sessionStorage and never appears in a URL; "Sign out" forgets it.
import assert from "node:assert/strict";
import { mkdtempSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { test } from "node:test";
import { withServerAndBrowser } from "./harness.mjs";

const TOKEN = "dashboard-signin-test-0123456789";

test("a token server asks for its token and then shows the view", async () => {
  const dir = mkdtempSync(join(tmpdir(), "basintwin-signin-"));
  const tokenFile = join(dir, "token");
  writeFileSync(tokenFile, `${TOKEN}\n`);
  try {
    await withServerAndBrowser(
      "signin",
      async ({ server, page }) => {
        // A run to see once signed in (submitted with the token, as any client must; the
        // test bed runs the sine engine).
        const submitted = await fetch(`${server.base}/api/v1/runs`, {
          method: "POST",
          headers: { "Content-Type": "application/json", Authorization: `Bearer ${TOKEN}` },
          body: JSON.stringify({
            specJson: JSON.stringify({ name: "signin", wave: { type: "focused", focus_amplitude: 0.02, tp: 1.0 }, duration: 2.0, dt: 0.01 }),
          }),
        });
        assert.equal(submitted.status, 200, await submitted.text());
        const anonymous = await fetch(`${server.base}/api/v1/runs`);
        assert.equal(anonymous.status, 401, "the API itself still needs the token");

        const urls = [];
        const bearers = [];
        page.on("request", (r) => {
          urls.push(r.url());
          if (r.url().includes("/api/")) bearers.push(r.headers()["authorization"] ?? "");
        });
        await page.goto(`${server.base}/?view=runs`);
        await page.waitForSelector("#signin-token");
        assert.equal(await page.locator(".page-runs").count(), 0, "no view behind the form");

        // A wrong token: refused, said so, the form stays.
        await page.fill("#signin-token", "not-the-token");
        await page.click(".page-signin button[type=submit]");
        await page.waitForSelector("#signin-problem .notice-error");
        assert.match(await page.textContent("#signin-problem"), /refused this token/);

        // The right token: the runs view with the run.
        await page.fill("#signin-token", TOKEN);
        await page.click(".page-signin button[type=submit]");
        await page.waitForSelector(".page-runs");
        await page.waitForFunction(() => document.querySelector(".page-runs")?.textContent.includes("signin"));
        assert.equal(await page.evaluate(() => sessionStorage.getItem("basintwin.token")), TOKEN);
        assert.ok(bearers.includes(`Bearer ${TOKEN}`), "the token goes as the bearer header");
        // The live updates (the event stream) are accepted too: no refusal notice.
        await page.waitForTimeout(500);
        assert.equal(await page.locator(".notice-error").count(), 0, await page.textContent("main"));

        // A reload of the tab keeps the session; nothing ever put the token in a URL.
        await page.reload();
        await page.waitForSelector(".page-runs");
        assert.equal(await page.locator("#signin-token").count(), 0);
        for (const url of [...urls, page.url()]) assert.ok(!url.includes(TOKEN), `token in a URL: ${url}`);

        // Sign out: the token is forgotten and the form is back.
        await page.click("#signout");
        await page.waitForSelector("#signin-token");
        assert.equal(await page.evaluate(() => sessionStorage.getItem("basintwin.token")), null);
      },
      { binary: "basintwin-server-testbed", extraArgs: ["--auth-token-file", tokenFile] },
    );
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});
