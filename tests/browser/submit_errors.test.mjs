// A bad submission shows the field's error at the field (issue 8): the server's message
// appears next to the input of the field it names, the input is marked invalid, nothing
// is queued; a field without its own input gets the message at the JSON editor; the
// corrected spec submits.
import assert from "node:assert/strict";
import { test } from "node:test";
import { api, withServerAndBrowser } from "./harness.mjs";

test("validation errors appear at the field they name", async () => {
  await withServerAndBrowser("submit_errors", async ({ server, page }) => {
    await page.goto(`${server.base}/?view=submit&case=F11`);
    await page.waitForFunction(() => document.getElementById("field-wave-focus_amplitude")?.value === "0.196");

    // Submit with a negative focus amplitude.
    await page.fill("#field-wave-focus_amplitude", "-0.2");
    assert.match(await page.inputValue("#submit-json"), /"focus_amplitude": -0.2/);
    await page.click("button[type=submit]");
    const error = page.locator("#field-wave-focus_amplitude-error");
    await error.waitFor({ state: "visible" });
    const text = await error.textContent();
    assert.match(text, /wave\.focus_amplitude/);
    assert.match(text, /-0\.2/);
    assert.equal(await page.getAttribute("#field-wave-focus_amplitude", "aria-invalid"), "true");
    assert.equal(await page.evaluate(() => document.activeElement?.id), "field-wave-focus_amplitude");
    // The error is announced and belongs to the input for assistive technology.
    assert.equal(await error.getAttribute("role"), "alert");
    assert.match(await page.getAttribute("#field-wave-focus_amplitude", "aria-describedby"), /field-wave-focus_amplitude-error/);
    // No other field is blamed.
    assert.equal(await page.locator(".field-error:visible").count(), 1);
    assert.equal((await api(server.base, "GET", "/api/v1/batches")).batches.length, 0, "a refused spec queued something");

    // Validate a bad Tp: the message moves to the Tp input.
    await page.fill("#field-wave-focus_amplitude", "0.196");
    await page.fill("#field-wave-tp", "-1");
    await page.click("text=Validate");
    await page.locator("#field-wave-tp-error").waitFor({ state: "visible" });
    assert.match(await page.textContent("#field-wave-tp-error"), /wave\.tp/);
    assert.equal(await page.locator("#field-wave-focus_amplitude-error").isVisible(), false);

    // Corrected, Validate says so with the case's derived steepness (the catalogue's 0.193).
    await page.fill("#field-wave-tp", "2.024");
    await page.click("text=Validate");
    await page.waitForFunction(() => document.getElementById("submit-result")?.textContent.includes("The spec is valid"));
    assert.match(await page.textContent("#submit-result"), /F11: focused, kp·A 0\.193/);
    assert.equal(await page.locator(".field-error:visible").count(), 0);

    // A field the form has no input for: the message is shown at the JSON editor.
    const json = JSON.parse(await page.inputValue("#submit-json"));
    json.wave.gamma = 50;
    await page.fill("#submit-json", JSON.stringify(json, null, 2));
    await page.click("button[type=submit]");
    await page.locator("#submit-json-error").waitFor({ state: "visible" });
    assert.match(await page.textContent("#submit-json-error"), /wave\.gamma/);
    assert.equal(await page.getAttribute("#submit-json", "aria-invalid"), "true");
    assert.equal((await api(server.base, "GET", "/api/v1/batches")).batches.length, 0);

    // Corrected, it submits as a pair.
    json.wave.gamma = 3.3;
    await page.fill("#submit-json", JSON.stringify(json, null, 2));
    await page.click("button[type=submit]");
    await page.locator("#submitted-link").waitFor({ state: "visible" });
    assert.equal(await page.locator(".field-error:visible").count(), 0);
    const batches = (await api(server.base, "GET", "/api/v1/batches")).batches;
    assert.equal(batches.length, 1);
    assert.equal(batches[0].kind, "BATCH_KIND_PAIR");
    assert.deepEqual(batches[0].phasesDeg, [0, 180]);
    assert.equal(await page.getAttribute("#submitted-link", "href"), `?view=pair&batch=${batches[0].id}`);
  });
});
