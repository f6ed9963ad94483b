// Shared pieces of the browser end-to-end tests: the REAL basintwin-server on loopback
// (its own data directory, ports picked by the OS and read from its log) serving the
// built dashboard, and Debian's chromium driven headless by playwright-core (a
// devDependency of web-dashboard/, resolved from its node_modules).
//
// Environment (CTest sets the first two; defaults fit a build in ./build):
//   BASINTWIN_BIN_DIR       folder of basintwin-server
//   BASINTWIN_SOURCE_DIR    the repository
//   BASINTWIN_ARTIFACT_DIR  where screenshots go (default BIN_DIR/../test-artifacts)
//   BASINTWIN_CHROMIUM      the browser (default /usr/bin/chromium)
//   BASINTWIN_KEEP_TEST_DIRS  keep the server's data directory and log

import { spawn } from "node:child_process";
import { existsSync, mkdirSync, mkdtempSync, readFileSync, rmSync } from "node:fs";
import { createRequire } from "node:module";
import { tmpdir } from "node:os";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";

const here = dirname(fileURLToPath(import.meta.url));
export const sourceDir = resolve(process.env.BASINTWIN_SOURCE_DIR ?? join(here, "..", ".."));
export const binDir = resolve(process.env.BASINTWIN_BIN_DIR ?? join(sourceDir, "build", "bin"));
export const artifactDir = resolve(process.env.BASINTWIN_ARTIFACT_DIR ?? join(binDir, "..", "test-artifacts"));
const dashboardDir = join(sourceDir, "web-dashboard");
const distDir = join(dashboardDir, "dist");

const require = createRequire(join(dashboardDir, "package.json"));
const { chromium } = require("playwright-core");

// Generous bounds for a 2-core machine shared with builds; the tests assert no speed.
export const SERVER_START_MS = 30_000;
export const RUN_FINISH_MS = 120_000;

export function fail(message) {
  throw new Error(message);
}

// Starts `basintwin-server serve` with both transports on port 0 and the dashboard's
// dist/ as static files; resolves once the HTTP gateway's log line names its port.
// `binary` may name the test bed (basintwin-server-testbed: the same serve code over a
// deterministic sine engine whose specs can ask to fail); `extraArgs` go to serve as they are
// (e.g. ["--auth-token-file", FILE]).
export async function startServer({ binary = "basintwin-server", extraArgs = [] } = {}) {
  const server = join(binDir, binary);
  if (!existsSync(server)) fail(`${server} does not exist: build first (./scripts/dev build)`);
  if (!existsSync(join(distDir, "index.html"))) {
    fail(`${distDir}/index.html does not exist: build the dashboard (./scripts/dev build runs npm ci and npm run build)`);
  }
  const dataDir = mkdtempSync(join(tmpdir(), "basintwin-browser-"));
  const child = spawn(
    server,
    [
      "serve",
      "--data-dir",
      dataDir,
      "--grpc-listen",
      "127.0.0.1:0",
      "--http-listen",
      "127.0.0.1:0",
      "--http-static-dir",
      distDir,
      "--workers",
      "2",
      ...extraArgs,
    ],
    { stdio: ["ignore", "pipe", "pipe"] },
  );
  let log = "";
  const port = await new Promise((resolvePort, reject) => {
    const timer = setTimeout(() => reject(new Error(`no HTTP port in the server log after ${SERVER_START_MS} ms:\n${log}`)), SERVER_START_MS);
    const take = (chunk) => {
      log += chunk.toString();
      const m = /serve: HTTP gateway on 127\.0\.0\.1:(\d+)/.exec(log);
      if (m) {
        clearTimeout(timer);
        resolvePort(Number(m[1]));
      }
    };
    child.stdout.on("data", take);
    child.stderr.on("data", take);
    child.on("exit", (code, signal) => {
      clearTimeout(timer);
      reject(new Error(`the server exited (${code ?? signal}) before listening:\n${log}`));
    });
  });
  child.removeAllListeners("exit");
  const base = `http://127.0.0.1:${port}`;
  return {
    base,
    dataDir,
    log: () => log,
    async stop() {
      if (child.exitCode === null && child.signalCode === null) {
        const exited = new Promise((r) => child.once("exit", r));
        child.kill("SIGTERM");
        const timer = setTimeout(() => child.kill("SIGKILL"), 15_000);
        await exited;
        clearTimeout(timer);
      }
      if (!process.env.BASINTWIN_KEEP_TEST_DIRS) rmSync(dataDir, { recursive: true, force: true });
      else console.log(`kept ${dataDir}`);
    },
  };
}

// JSON over the server's HTTP API; throws with the server's message on an error status.
export async function api(base, method, path, body) {
  const response = await fetch(`${base}${path}`, {
    method,
    headers: body === undefined ? {} : { "Content-Type": "application/json" },
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  const text = await response.text();
  if (!response.ok) fail(`${method} ${path}: HTTP ${response.status}: ${text}`);
  return JSON.parse(text);
}

// A catalogue case's full spec, from the offline tool (the same catalogue the server uses).
export function catalogueSpec(name) {
  return new Promise((resolveSpec, reject) => {
    const child = spawn(join(binDir, "basintwin-server"), ["cases", "--output", "json"], { stdio: ["ignore", "pipe", "pipe"] });
    let out = "";
    let err = "";
    child.stdout.on("data", (c) => (out += c));
    child.stderr.on("data", (c) => (err += c));
    child.on("exit", (code) => {
      if (code !== 0) return reject(new Error(`basintwin-server cases failed (${code}): ${err}`));
      const parsed = JSON.parse(out);
      const list = Array.isArray(parsed) ? parsed : parsed.cases;
      const found = list.find((c) => (c.spec?.name ?? c.name) === name);
      if (!found) return reject(new Error(`no case ${name} in the catalogue`));
      resolveSpec(found.spec ?? found);
    });
  });
}

export async function submitPair(base, spec, label) {
  return api(base, "POST", "/api/v1/pairs", { baseSpecsJson: [JSON.stringify(spec)], label });
}

export async function waitForBatch(base, id, timeoutMs = RUN_FINISH_MS) {
  const end = Date.now() + timeoutMs;
  for (;;) {
    const batch = await api(base, "GET", `/api/v1/batches/${id}`);
    if (["RUN_STATE_SUCCEEDED", "RUN_STATE_FAILED", "RUN_STATE_CANCELLED"].includes(batch.state)) return batch;
    if (Date.now() > end) fail(`batch ${id} is still ${batch.state} after ${timeoutMs} ms`);
    await new Promise((r) => setTimeout(r, 200));
  }
}

// Headless chromium with the flags of the brief: no sandbox (root in a container), no
// GPU, and nothing that reaches the network on its own; a fresh profile every time.
export async function startBrowser() {
  const executablePath = process.env.BASINTWIN_CHROMIUM ?? "/usr/bin/chromium";
  if (!existsSync(executablePath)) fail(`${executablePath} does not exist: install Debian's chromium (./scripts/dev install)`);
  const profile = mkdtempSync(join(tmpdir(), "basintwin-chromium-"));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath,
    headless: true,
    args: [
      "--no-sandbox",
      "--disable-gpu",
      "--disable-quic",
      "--no-first-run",
      "--disable-background-networking",
      "--disable-component-update",
      "--disable-sync",
    ],
    viewport: { width: 1366, height: 900 },
    acceptDownloads: true,
  });
  const page = context.pages()[0] ?? (await context.newPage());
  // Every request the page makes must go to the server under test (no CDN, no fonts).
  const outside = [];
  page.on("request", (r) => {
    const url = r.url();
    if (!url.startsWith("http://127.0.0.1:") && !url.startsWith("data:") && !url.startsWith("blob:")) outside.push(url);
  });
  const problems = [];
  const pageErrors = [];
  page.on("pageerror", (e) => {
    problems.push(`page error: ${e.message}`);
    pageErrors.push(e.message);
  });
  page.on("console", (m) => {
    if (m.type() === "error") problems.push(`console error: ${m.text()}`);
  });
  return {
    context,
    page,
    outside,
    problems,
    pageErrors,
    async stop() {
      await context.close();
      rmSync(profile, { recursive: true, force: true });
    },
  };
}

export function artifactPath(name) {
  mkdirSync(artifactDir, { recursive: true });
  return join(artifactDir, name);
}

// Runs `body` with a server and a browser, stopping both whatever happens; on failure
// the server's log and a screenshot are kept to read.
export async function withServerAndBrowser(name, body, serverOptions = {}) {
  const server = await startServer(serverOptions);
  let browser;
  try {
    browser = await startBrowser();
    await body({ server, browser, page: browser.page });
    if (browser.outside.length) fail(`the page reached outside the server: ${browser.outside.join(", ")}`);
    // An uncaught exception in the page is a failure even when the checks passed.
    if (browser.pageErrors.length) fail(`the page threw: ${browser.pageErrors.join("; ")}`);
  } catch (e) {
    if (browser) {
      try {
        await browser.page.screenshot({ path: artifactPath(`${name}-failure.png`), fullPage: true });
      } catch {
        // no screenshot: the browser may be gone
      }
      if (browser.problems.length) console.error(browser.problems.join("\n"));
    }
    console.error(`server log:\n${server.log()}`);
    throw e;
  } finally {
    if (browser) await browser.stop();
    await server.stop();
  }
}

export function readJson(path) {
  return JSON.parse(readFileSync(path, "utf8"));
}

// The dashboard's own account of its charts (window.basintwin.charts(), charts.ts):
// title, size, x and y ranges and, per series, points, finite points, sum and max |v|.
export function chartReports(page) {
  return page.evaluate(() => window.basintwin.charts());
}

// For each chart (in page order), how many canvas pixels are close to each series'
// colour: a drawn line leaves hundreds; a chart whose series have no points leaves none.
export function seriesPixels(page) {
  return page.evaluate(() => {
    const reports = window.basintwin.charts();
    const figures = [...document.querySelectorAll("figure.chart")];
    return figures.map((figure) => {
      const title = figure.getAttribute("aria-label");
      const report = reports.find((r) => r.title === title);
      const canvas = figure.querySelector("canvas");
      const ctx = canvas.getContext("2d");
      const { data } = ctx.getImageData(0, 0, canvas.width, canvas.height);
      const counts = (report?.series ?? []).map((s) => {
        const r = parseInt(s.color.slice(1, 3), 16);
        const g = parseInt(s.color.slice(3, 5), 16);
        const b = parseInt(s.color.slice(5, 7), 16);
        let n = 0;
        for (let i = 0; i < data.length; i += 4) {
          if (Math.abs(data[i] - r) + Math.abs(data[i + 1] - g) + Math.abs(data[i + 2] - b) < 60 && data[i + 3] > 200) ++n;
        }
        return n;
      });
      return { title, width: canvas.width, height: canvas.height, counts };
    });
  });
}

export function close(actual, expected, rel, abs, what) {
  if (!(Math.abs(actual - expected) <= Math.max(abs, rel * Math.abs(expected)))) {
    fail(`${what}: ${actual} is not within ${rel} (relative) or ${abs} (absolute) of ${expected}`);
  }
}
