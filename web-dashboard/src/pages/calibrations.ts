// Calibrations (docs/calibration.md, "The server job"): the list, and a page per calibration
// with its state and progress (live from the server's event stream while it is active; polled
// once a second from a server without calibration events), the cost history
// on a logarithmic axis, the parameter table (initial, final, std dev, bounds,
// identifiability), the targets' cost before and after, and the fitted against measured
// curves of its record and pair targets.

import {
  cancelCalibration,
  getCalibration,
  isFinal,
  listCalibrations,
  type Calibration,
  type CalibrationCurve,
  type CalibrationHistoryRow,
  type CalibrationResult,
} from "../api";
import { TimeAxis, createChart } from "../charts";
import { unitOf } from "../channels";
import { facts, h, notice, download } from "../dom";
import { formatDuration, formatTime } from "../format";
import { Resources, type Navigator, type Page } from "../page";
import { EventStream } from "../sse";
import { shortState, type CalibrationView, type CalibrationsView } from "../url";
import { stateBadge } from "./runs";

const POLL_MS = 1000;

// A number for a table cell: 6 significant digits, "—" when absent.
export function cell(value: number | null | undefined): string {
  if (value === null || value === undefined || !Number.isFinite(value)) return "—";
  return String(Number(value.toPrecision(6)));
}

function parse<T>(text: string): T | undefined {
  if (!text) return undefined;
  try {
    return JSON.parse(text) as T;
  } catch {
    return undefined;
  }
}

function costText(c: Calibration): string {
  const p = c.progress;
  if (!p || !p.stage || p.stage === "initial") return "—";
  return cell(p.cost);
}

export function calibrationsPage(state: CalibrationsView, nav: Navigator): Page {
  const root = h("section", { class: "page page-calibrations", "aria-labelledby": "calibrations-title" });
  const res = new Resources();
  const message = h("div", { class: "messages" });
  const body = h("tbody", {});
  const table = h(
    "table",
    { class: "list", id: "calibrations" },
    h("caption", {}, state.state ? `Calibrations ${shortState(state.state)}` : "Calibrations, newest first"),
    h(
      "thead",
      {},
      h(
        "tr",
        {},
        ...["id", "name", "state", "floater", "iteration", "cost", "engine runs", "created", "finished"].map((t) => h("th", { scope: "col" }, t)),
      ),
    ),
    body,
  );
  root.append(
    h("h1", { id: "calibrations-title" }, "Calibrations"),
    h("p", { class: "hint" }, "Fits of a floater's parameters run in the server: ", h("code", {}, "basintwin calibrate CAL.json --wait"), " (docs/calibration.md)."),
    message,
    h("div", { class: "table-wrap" }, table),
  );
  let timer: ReturnType<typeof setTimeout> | undefined;
  let stopped = false;
  const load = async () => {
    try {
      let list = await listCalibrations();
      if (state.state) list = list.filter((c) => c.state === state.state);
      list.reverse();
      body.replaceChildren(
        ...(list.length
          ? list.map((c) =>
              h(
                "tr",
                { "data-calibration-id": c.id, "data-state": shortState(c.state) },
                h("td", {}, h("a", { href: nav.href({ view: "calibration", id: c.id }), "data-nav": true }, c.id)),
                h("td", {}, c.name, c.label ? h("span", { class: "hint" }, ` (${c.label})`) : null),
                h("td", {}, stateBadge(c.state)),
                h("td", {}, `${c.baseFloater} → ${c.calibratedFloater}`),
                h("td", { class: "num" }, c.progress ? `${c.progress.iteration} / ${c.progress.maxIterations}` : "—"),
                h("td", { class: "num" }, costText(c)),
                h("td", { class: "num" }, c.progress?.engineRuns ?? "0"),
                h("td", { class: "time" }, formatTime(c.createdAtUnixMs)),
                h("td", { class: "time" }, formatTime(c.finishedAtUnixMs)),
              ),
            )
          : [h("tr", {}, h("td", { class: "empty", colspan: 9 }, "No calibrations yet."))]),
      );
      message.replaceChildren();
      if (!stopped && list.some((c) => !isFinal(c.state))) timer = setTimeout(() => void load(), 2 * POLL_MS);
    } catch (e) {
      message.replaceChildren(notice("error", (e as Error).message));
    }
  };
  void load();
  res.onDestroy(() => {
    stopped = true;
    if (timer) clearTimeout(timer);
  });
  return { element: root, destroy: () => res.destroy() };
}

export function calibrationPage(state: CalibrationView, nav: Navigator): Page {
  const root = h("section", { class: "page page-calibration", "aria-labelledby": "calibration-title" });
  const res = new Resources();
  if (!state.id) {
    root.append(h("h1", { id: "calibration-title" }, "Calibration"), notice("error", "the link names no calibration: ?view=calibration&id=ID"));
    return { element: root, destroy: () => res.destroy() };
  }
  const id = state.id;
  const title = h("h1", { id: "calibration-title" }, `Calibration ${id}`);
  const header = h("div", { class: "record" });
  const problem = h("div", { class: "messages" });
  const history = h("div", { class: "plots", id: "calibration-history" });
  const parameters = h("div", { class: "table-wrap", id: "calibration-parameters" });
  const targets = h("div", { class: "table-wrap", id: "calibration-targets" });
  const warnings = h("div", { class: "messages", id: "calibration-warnings" });
  const curves = h("div", { class: "plots", id: "calibration-curves" });
  root.append(
    title,
    header,
    problem,
    h("h2", {}, "Cost history"),
    history,
    h("h2", {}, "Parameters"),
    parameters,
    warnings,
    h("h2", {}, "Targets"),
    targets,
    h("h2", {}, "Fitted and measured curves"),
    curves,
  );
  const axis = new TimeAxis({ from: state.from, to: state.to });
  axis.onChange((w) => nav.replace({ ...state, from: w.from, to: w.to }));

  // The iterations seen while the fit runs (the stored history replaces them at the end).
  const seen = new Map<number, number>();
  let timer: ReturnType<typeof setTimeout> | undefined;
  let stopped = false;
  let detailed = false;

  const drawHistory = (rows: { iteration: number; cost: number }[]) => {
    for (const c of res.charts.filter((c) => c.spec.csvName.endsWith("cost-history"))) {
      c.destroy();
      res.charts.splice(res.charts.indexOf(c), 1);
    }
    history.replaceChildren();
    if (rows.length === 0) {
      history.append(h("p", { class: "hint" }, "No iteration yet."));
      return;
    }
    res.chart(
      createChart(history, {
        title: "cost 1/2 Σ r² per iteration",
        yLabel: "cost [-]",
        xLabel: "iteration",
        yLog: true,
        table: { time: rows.map((r) => r.iteration), columns: [{ label: "cost", values: rows.map((r) => r.cost) }] },
        csvName: `calibration-${id}-cost-history`,
      }),
    );
  };

  const showRecord = (c: Calibration) => {
    const p = c.progress;
    title.textContent = `Calibration ${c.id}: ${c.name}`;
    const elapsed = p ? formatDuration(p.elapsedS * 1000) : "—";
    header.replaceChildren(
      facts([
        ["State", h("span", { "data-state": shortState(c.state) }, stateBadge(c.state))],
        ["Floater", `${c.baseFloater} → `, h("code", {}, c.calibratedFloater)],
        ["Iteration", h("span", { "data-field": "iteration" }, p ? `${p.iteration} of at most ${p.maxIterations}` : "—")],
        ["Cost", h("span", { "data-field": "cost" }, p && p.stage && p.stage !== "initial" ? `${cell(p.initialCost)} → ${cell(p.cost)}` : "—")],
        ["Trust region", p && p.stage === "iterating" ? `radius ${cell(p.trustRegionRadius)}${p.stepAccepted ? "" : " (step rejected)"}` : "—"],
        ["Engine runs", h("span", { "data-field": "engine-runs" }, p ? `${p.engineRuns} (${p.engineRunsPerIteration} per iteration, at most ${p.engineRunsPlanned})` : "—")],
        ["Elapsed", `${elapsed}${p?.threads ? ` on ${p.threads} thread(s)` : ""}`],
        ["Created", formatTime(c.createdAtUnixMs)],
        ["Finished", formatTime(c.finishedAtUnixMs) || "—"],
        ...(c.attempts > 1 ? [["Attempts", String(c.attempts)] as [string, ...(Node | string)[]]] : []),
        ...(c.label ? [["Label", c.label] as [string, ...(Node | string)[]]] : []),
      ]),
      h(
        "p",
        { class: "actions" },
        isFinal(c.state)
          ? null
          : h(
              "button",
              {
                type: "button",
                onclick: () => cancelCalibration(c.id).catch((e: Error) => problem.replaceChildren(notice("error", e.message))),
              },
              "Cancel calibration",
            ),
        c.floaterJson
          ? h(
              "button",
              {
                type: "button",
                onclick: () => download(`${c.calibratedFloater}.json`, new Blob([JSON.stringify(JSON.parse(c.floaterJson), null, 2)], { type: "application/json" })),
              },
              "Download the fitted floater",
            )
          : null,
      ),
    );
    if (c.state === "RUN_STATE_FAILED") {
      problem.replaceChildren(h("div", { class: "notice notice-error", role: "alert" }, h("strong", {}, "The calibration failed: "), c.error || "(no message)"));
    } else if (c.state === "RUN_STATE_CANCELLED") {
      problem.replaceChildren(notice("warning", `The calibration was cancelled: ${c.error}`));
    }
    if (!detailed && p && p.stage === "iterating" && !seen.has(p.iteration)) {
      seen.set(p.iteration, p.cost);
      drawHistory([...seen.entries()].sort((a, b) => a[0] - b[0]).map(([iteration, cost]) => ({ iteration, cost })));
    }
  };

  const showResult = (c: Calibration) => {
    const result = parse<CalibrationResult>(c.resultJson);
    const rows = parse<CalibrationHistoryRow[]>(c.historyJson) ?? [];
    drawHistory(rows);
    if (!result) {
      parameters.replaceChildren(h("p", { class: "hint" }, "No result: the fit ended without one."));
      return;
    }
    problem.append(
      h("p", { class: "notice notice-info", role: "status", id: "calibration-termination" }, `${result.termination} after ${result.iterations} iterations: ${result.message}`),
    );
    parameters.replaceChildren(
      h(
        "table",
        { class: "list", id: "calibration-parameter-table" },
        h("caption", {}, "Parameters: initial, fitted, standard deviation from the covariance, bounds"),
        h("thead", {}, h("tr", {}, ...["parameter", "initial", "final", "std dev", "lower", "upper", "note"].map((t) => h("th", { scope: "col" }, t)))),
        h(
          "tbody",
          {},
          ...result.parameters.map((q) =>
            h(
              "tr",
              { "data-path": q.path, class: q.identifiable ? null : "warning" },
              h("td", {}, h("code", {}, q.path), q.tied.length ? h("span", { class: "hint" }, ` (and ${q.tied.join(", ")})`) : null),
              h("td", { class: "num" }, cell(q.initial)),
              h("td", { class: "num", "data-field": "final" }, cell(q.final)),
              h("td", { class: "num", "data-field": "std-dev" }, cell(q.std_dev)),
              h("td", { class: "num" }, cell(q.lower)),
              h("td", { class: "num" }, cell(q.upper)),
              h("td", {}, [q.identifiable ? "" : "not identifiable", q.at_bound ? "at a bound" : ""].filter((x) => x).join(", ")),
            ),
          ),
        ),
      ),
    );
    warnings.replaceChildren(...result.warnings.map((w) => notice("warning", w)));
    targets.replaceChildren(
      h(
        "table",
        { class: "list", id: "calibration-target-table" },
        h("caption", {}, "Targets: cost 1/2 Σ r² and the compared value before and after the fit"),
        h("thead", {}, h("tr", {}, ...["target", "type", "cost before", "cost after", "measured", "before", "after"].map((t) => h("th", { scope: "col" }, t)))),
        h(
          "tbody",
          {},
          ...result.targets.map((t) => {
            const series = t.measured === undefined;
            return h(
              "tr",
              { "data-target": t.name },
              h("td", {}, t.name),
              h("td", {}, t.type),
              h("td", { class: "num" }, cell(t.cost_before)),
              h("td", { class: "num", "data-field": "cost-after" }, cell(t.cost_after)),
              h("td", { class: "num" }, series ? "—" : cell(t.measured)),
              h("td", { class: "num" }, series ? `rms ${cell(t.rms_before)}` : cell(t.before)),
              h("td", { class: "num" }, series ? `rms ${cell(t.rms_after)}` : cell(t.after)),
            );
          }),
        ),
      ),
    );
    const list = parse<CalibrationCurve[]>(c.curvesJson) ?? [];
    curves.replaceChildren();
    if (list.length === 0) {
      curves.append(h("p", { class: "hint" }, "No record or pair targets: nothing to plot."));
      return;
    }
    for (const curve of list) {
      const time = curve.measured.map((_, k) => curve.t0 + k * curve.dt);
      res.chart(
        createChart(curves, {
          title: `${curve.target}: ${curve.series}${curve.decimation > 1 ? ` (every ${curve.decimation}th of ${curve.samples} samples)` : ""}`,
          yLabel: unitOf(curve.series) ? `${curve.series} [${unitOf(curve.series)}]` : curve.series,
          axis,
          table: {
            time,
            columns: [
              { label: "measured", values: curve.measured },
              { label: "initial", values: curve.before },
              { label: "fitted", values: curve.after },
            ],
          },
          colors: ["#222222", "#c98a00", "#1d5bbf"],
          widths: [1.5, 1, 1.5],
          csvName: `calibration-${id}-${curve.target}-${curve.series}`.replace(/[^A-Za-z0-9_.-]+/g, "_"),
        }),
      );
    }
  };

  // A record from the stream or a poll; once final, the details (result, history, curves).
  let finishing = false;
  const take = async (c: Calibration): Promise<boolean> => {
    if (detailed || finishing) return true;
    showRecord(c);
    if (!isFinal(c.state)) return false;
    finishing = true;
    stream?.stop();
    const full = await getCalibration(id, true);
    detailed = true;
    showRecord(full);
    showResult(full);
    return true;
  };
  const fail = (e: unknown) => problem.replaceChildren(notice("error", (e as Error).message));
  const poll = async () => {
    try {
      if (await take(await getCalibration(id))) return;
      if (!stopped) timer = setTimeout(() => void poll(), POLL_MS);
    } catch (e) {
      fail(e);
    }
  };
  // Live: the stream sends the current record first, then every change (each iteration's
  // cost, so the history above misses none); a server that refuses the subscription (one
  // without calibration events) is polled instead.
  let stream: EventStream | undefined;
  stream = new EventStream(`/api/v1/events?calibration=${encodeURIComponent(id)}`, {
    onOpen() {},
    onEvent(event) {
      if (event.type !== "calibration") return;
      let c: Calibration;
      try {
        c = JSON.parse(event.data) as Calibration;
      } catch {
        return; // a malformed event
      }
      if (c.id === id) take(c).catch(fail);
    },
    onProblem(text, retrying) {
      if (retrying || stopped || detailed) return;
      stream?.stop();
      stream = undefined;
      problem.replaceChildren(notice("warning", `${text}; polling once a second instead`));
      void poll();
    },
  }).start();
  res.onDestroy(() => {
    stopped = true;
    stream?.stop();
    if (timer) clearTimeout(timer);
  });
  return { element: root, destroy: () => res.destroy() };
}
