// Compare: runs overlaid channel by channel (experiment against simulation), or pairs
// overlaid part by part (spread against unspread; F11 against m1F11 and m2F11, with the
// odd parts and the total divided by A and the even parts by A^2, as the paper's
// steepness figure). Two runs also get the server's comparison metrics when it has them.

import {
  ApiError,
  compareDecompositions,
  compareRuns,
  decompositionSeries,
  getBatch,
  getDecomposition,
  getRun,
  listChannels,
  listRuns,
  runSeries,
  type Batch,
  type Comparison,
  type PartComparison,
  type Run,
  type Series,
} from "../api";
import { PALETTE, TimeAxis, createChart } from "../charts";
import {
  PART_SHORT,
  amplitudePower,
  defaultGauge,
  defaultResponse,
  focusAmplitude,
  gaugesOf,
  pairRows,
  responsesOf,
  unitOf,
} from "../channels";
import { h, notice } from "../dom";
import { formatValue } from "../format";
import { Resources, type Navigator, type Page } from "../page";
import { joinSeries, type LabelledSeries } from "../table";
import { pairItem, type CompareView } from "../url";
import { downloadAll, downloadFigure } from "./common";
import { defaultRunChannels } from "./run";

// Run ids, or for pairs batch ids with an optional group ("4:2" is group 2 of batch 4).
function parseIds(text: string, pairs = false): string[] {
  return text
    .split(/[\s,]+/)
    .map((t) => t.trim())
    .filter((t) => (pairs ? /^[1-9][0-9]*(:[0-9]+)?$/ : /^[1-9][0-9]*$/).test(t));
}

function metricsTable(rows: Comparison[], a: Run, b: Run, window: { from?: number | undefined; to?: number | undefined }): HTMLElement {
  const span = rows[0] && rows[0].startTimeS !== undefined ? ` over ${formatValue(rows[0].startTimeS)} to ${formatValue(rows[0].endTimeS)} s` : "";
  return h(
    "div",
    { class: "table-wrap" },
    h(
      "table",
      { class: "list", id: "compare-metrics" },
      h(
        "caption",
        {},
        `Run ${b.id} (${b.caseName}) against run ${a.id} (${a.caseName}, the reference)${span}`,
        window.from !== undefined ? " (the zoomed window)" : "",
      ),
      h(
        "thead",
        {},
        h(
          "tr",
          {},
          ...["Channel", "NRMSE", "Correlation", "Peak ratio", "Lag [s]", "Correlation at lag", "Samples"].map((t) =>
            h("th", { scope: "col" }, t),
          ),
        ),
      ),
      h(
        "tbody",
        {},
        ...rows.map((r) =>
          h(
            "tr",
            {},
            h("th", { scope: "row", title: r.unit ? `unit: ${r.unit}` : "" }, r.channel),
            ...(r.negligible
              ? ["round-off", "-", "-", "-", "-"].map((text) =>
                  h("td", { class: "num", title: "round-off in both runs: its ratios mean nothing" }, text),
                )
              : [
                  h("td", { class: "num" }, formatValue(r.nrmse)),
                  h("td", { class: "num" }, formatValue(r.correlation)),
                  h("td", { class: "num" }, formatValue(r.peakRatio)),
                  h("td", { class: "num" }, formatValue(r.lagS)),
                  h("td", { class: "num" }, formatValue(r.correlationAtLag)),
                ]),
            h("td", { class: "num" }, r.samples),
          ),
        ),
      ),
    ),
  );
}

// The server's part-by-part metrics of two pairs (b against a, the reference).
function partMetricsTable(rows: PartComparison[], a: string, b: string): HTMLElement {
  return h(
    "div",
    { class: "table-wrap" },
    h(
      "table",
      { class: "list", id: "compare-part-metrics" },
      h("caption", {}, `${b} against ${a} (the reference), part by part`),
      h(
        "thead",
        {},
        h(
          "tr",
          {},
          ...["Part", "Unit", "Peak A", "Peak B", "Peak ratio", "RMS diff", "NRMSE", "Correlation", "Lag [s]", "Samples"].map((t) =>
            h("th", { scope: "col" }, t),
          ),
        ),
      ),
      h(
        "tbody",
        {},
        ...rows.map((p) => {
          const r = p.comparison;
          return h(
            "tr",
            { "data-part": p.part },
            h("th", { scope: "row" }, p.part),
            h("td", {}, r.unit || "-"),
            h("td", { class: "num" }, formatValue(r.peakA ?? 0)),
            h("td", { class: "num" }, formatValue(r.peakB ?? 0)),
            ...(r.negligible
              ? [h("td", { class: "num", title: "round-off in both pairs: its ratios mean nothing" }, "round-off")]
              : [h("td", { class: "num" }, formatValue(r.peakRatio))]),
            h("td", { class: "num" }, formatValue(r.rmsDiff ?? 0)),
            ...(r.negligible
              ? ["-", "-", "-"].map((t) => h("td", { class: "num" }, t))
              : [
                  h("td", { class: "num" }, formatValue(r.nrmse)),
                  h("td", { class: "num" }, formatValue(r.correlation)),
                  h("td", { class: "num" }, formatValue(r.lagS)),
                ]),
            h("td", { class: "num" }, r.samples),
          );
        }),
      ),
    ),
  );
}

export function comparePage(state: CompareView, nav: Navigator): Page {
  const root = h("section", { class: "page page-compare", "aria-labelledby": "compare-title" });
  const res = new Resources();
  const mode: "runs" | "pairs" = state.pairs.length > 0 ? "pairs" : "runs";

  const modeSelect = h(
    "select",
    { id: "compare-mode", name: "mode" },
    h("option", { value: "runs", selected: mode === "runs" }, "runs, channel by channel"),
    h("option", { value: "pairs", selected: mode === "pairs" }, "pairs, part by part"),
  );
  const idsInput = h("input", {
    id: "compare-ids",
    name: "ids",
    size: 20,
    placeholder: "e.g. 3, 5, 7",
    value: (mode === "pairs" ? state.pairs : state.runs).join(", "),
  });
  const channelsInput = h("input", {
    id: "compare-channels",
    name: "channels",
    size: 28,
    placeholder: "eta.WG9, surge, pitch",
    value: state.channels.join(", "),
  });
  const responseInput = h("input", {
    id: "compare-response",
    name: "response",
    size: 14,
    placeholder: "surge",
    value: state.response ?? "",
  });
  const normSelect = h(
    "select",
    { id: "compare-norm", name: "norm" },
    h("option", { value: "none", selected: state.norm === "none" }, "as recorded"),
    h("option", { value: "amplitude", selected: state.norm === "amplitude" }, "odd and total / A, even / A²"),
  );
  const groupInput = h("input", { id: "compare-group", name: "group", type: "number", min: 0, step: 1, size: 3, value: state.group });
  const form = h(
    "form",
    {
      class: "controls",
      "aria-label": "what to compare",
      onsubmit: (e: Event) => {
        e.preventDefault();
        const pairs = modeSelect.value === "pairs";
        const ids = parseIds(idsInput.value, pairs);
        const group = Number(groupInput.value);
        nav.go({
          view: "compare",
          runs: pairs ? [] : ids,
          pairs: pairs ? ids : [],
          channels: pairs ? [] : channelsInput.value.split(/[\s,]+/).filter((c) => c !== ""),
          response: pairs ? responseInput.value.trim() || undefined : undefined,
          group: Number.isInteger(group) && group >= 0 ? group : 0,
          norm: pairs && normSelect.value === "amplitude" ? "amplitude" : "none",
        });
      },
    },
    h("label", { for: "compare-mode" }, "Compare"),
    modeSelect,
    h("label", { for: "compare-ids" }, mode === "pairs" ? "Batch ids" : "Run ids"),
    idsInput,
    h("span", { class: "runs-only" }, h("label", { for: "compare-channels" }, "Channels"), channelsInput),
    h(
      "span",
      { class: "pairs-only" },
      h("label", { for: "compare-response" }, "Response"),
      responseInput,
      h("label", { for: "compare-group", title: "the group of every batch id given without :G (4:2 is group 2 of batch 4)" }, "Group"),
      groupInput,
      h("label", { for: "compare-norm" }, "Scale"),
      normSelect,
    ),
    h("button", { type: "submit" }, "Compare"),
  );
  const syncMode = () => {
    const pairs = modeSelect.value === "pairs";
    form.querySelector<HTMLElement>(".runs-only")!.hidden = pairs;
    form.querySelector<HTMLElement>(".pairs-only")!.hidden = !pairs;
    form.querySelector<HTMLLabelElement>("label[for=compare-ids]")!.textContent = pairs ? "Batch ids" : "Run ids";
  };
  modeSelect.addEventListener("change", syncMode);
  syncMode();

  const problem = h("div", { class: "messages" });
  const tools = h("div", { class: "page-tools" });
  const plots = h("div", { class: "plots", id: "compare-plots" });
  const metrics = h("section", { class: "metrics" });
  root.append(h("h1", { id: "compare-title" }, "Compare"), form, problem, tools, plots, metrics);

  const axis = new TimeAxis({ from: state.from, to: state.to });
  let view: CompareView = { ...state };
  axis.onChange((w) => {
    view = { ...view, from: w.from, to: w.to };
    nav.replace(view);
  });
  // title: what the PNG shows, drawn above it (the runs or batches and their cases).
  const addTools = (name: string, title: string) =>
    tools.replaceChildren(
      h("button", { type: "button", onclick: () => downloadAll(res.charts, name, axis.current) }, "CSV of all plots"),
      h("button", { type: "button", onclick: () => void downloadFigure(res.charts, name, title) }, "PNG of the figure"),
    );

  const compareRunsView = async () => {
    const runs = await Promise.all(state.runs.map((id) => getRun(id)));
    const notDone = runs.filter((r) => r.state !== "RUN_STATE_SUCCEEDED");
    if (notDone.length) {
      problem.replaceChildren(
        notice("warning", `only finished runs have series: ${notDone.map((r) => `run ${r.id} is ${r.state.replace("RUN_STATE_", "")}`).join(", ")}`),
      );
    }
    const done = runs.filter((r) => r.state === "RUN_STATE_SUCCEEDED");
    if (done.length === 0) return;
    const channelLists = await Promise.all(done.map((r) => listChannels(r.id)));
    const shared = channelLists
      .map((l) => l.map((c) => c.name))
      .reduce((a, b) => a.filter((c) => b.includes(c)));
    let channels = state.channels.filter((c) => shared.includes(c));
    const missing = state.channels.filter((c) => !shared.includes(c));
    if (missing.length) problem.append(notice("warning", `not in every run: ${missing.join(", ")}`));
    if (channels.length === 0) channels = defaultRunChannels(shared);
    if (channels.length === 0) {
      problem.append(notice("error", "the runs share no channel"));
      return;
    }
    channelsInput.value = channels.join(", ");
    const series = await Promise.all(done.map((r) => runSeries(r.id, channels)));
    for (const c of channels) {
      const isLast = c === channels[channels.length - 1];
      const items: LabelledSeries[] = [];
      done.forEach((r, i) => {
        const s = series[i]!.find((x) => x.channel === c);
        if (s) items.push({ label: `run ${r.id} ${r.caseName} ${c}`, series: s });
      });
      const unit = unitOf(c);
      res.chart(
        createChart(plots, {
          title: c,
          yLabel: unit ? `${c} [${unit}]` : c,
          table: joinSeries(items),
          colors: PALETTE,
          axis,
          height: isLast ? 190 : 170,
          xAxisTitle: isLast,
          csvName: `compare_runs_${done.map((r) => r.id).join("-")}_${c}`,
        }),
      );
    }
    addTools(
      `compare_runs_${done.map((r) => r.id).join("-")}`,
      `Runs ${done.map((r) => `${r.id} (${r.caseName})`).join(" vs ")} (BasinTwin)`,
    );
    if (done.length === 2) {
      // The server's metrics over what the plots show; a zoom asks again.
      let asked = 0;
      const ask = async () => {
        const mine = ++asked;
        const window = axis.current;
        try {
          const rows = await compareRuns(done[0]!.id, done[1]!.id, channels, window);
          if (mine === asked) metrics.replaceChildren(h("h2", {}, "Metrics"), metricsTable(rows, done[0]!, done[1]!, window));
        } catch (e) {
          const why = e instanceof ApiError && e.status === 404 ? "this server has no compare endpoint" : (e as Error).message;
          if (mine === asked) metrics.replaceChildren(notice("info", `comparison metrics are not available: ${why}`));
        }
      };
      let timer: ReturnType<typeof setTimeout> | undefined;
      axis.onChange(() => {
        clearTimeout(timer);
        timer = setTimeout(() => void ask(), 250);
      });
      res.onDestroy(() => clearTimeout(timer));
      await ask();
    }
  };

  const comparePairsView = async () => {
    // Each item its own group: "4:0, 4:2" overlays F11 and m2F11 of one paper-matrix batch.
    const items = state.pairs.map((p) => pairItem(p, state.group));
    const batches: Batch[] = await Promise.all(items.map((item) => getBatch(item.batch)));
    const beyond = items.filter((item, i) => item.group >= batches[i]!.groupCount);
    if (beyond.length) {
      problem.replaceChildren(
        notice(
          "error",
          beyond.map((item) => `batch ${item.batch} has no group ${item.group} (groups 0 to ${batches[items.indexOf(item)]!.groupCount - 1})`).join("; "),
        ),
      );
      return;
    }
    const singles = batches.filter((b) => b.kind === "BATCH_KIND_SINGLE");
    if (singles.length) {
      problem.replaceChildren(notice("error", `not pairs: ${singles.map((b) => `batch ${b.id}`).join(", ")} (compare them as runs)`));
      return;
    }
    const decompositions = await Promise.all(batches.map((b, i) => getDecomposition(b.id, items[i]!.group)));
    const members = await Promise.all(batches.map((b) => listRuns({ batch: b.id })));
    const partLists = decompositions.map((d) => d.parts.map((p) => p.name));
    const shared = partLists.reduce((a, b) => a.filter((c) => b.includes(c)));
    const responses = responsesOf(shared);
    const response = state.response && responses.includes(state.response) ? state.response : defaultResponse(responses);
    if (!response) {
      problem.replaceChildren(notice("error", "the pairs share no decomposed channel"));
      return;
    }
    if (state.response && state.response !== response) {
      problem.append(notice("warning", `response = ${state.response}: not decomposed in every pair; one of ${responses.join(", ")}`));
    }
    responseInput.value = response;
    const gauge = defaultGauge(gaugesOf(responses));
    const crest = members.map((rs, i) => rs.filter((r) => r.groupIndex === items[i]!.group).sort((a, b) => a.phaseDeg - b.phaseDeg)[0]);
    const amplitudes = crest.map((r) => (r ? focusAmplitude(r.specJson) : undefined));
    const normalise = state.norm === "amplitude";
    if (normalise && amplitudes.some((a) => a === undefined)) {
      problem.append(
        notice(
          "warning",
          `no focus amplitude A in the spec of ${batches.filter((_, i) => amplitudes[i] === undefined).map((b) => `batch ${b.id}`).join(", ")}: shown as recorded`,
        ),
      );
    }
    // Only the parts every decomposition has (an analyzer may give odd and even alone).
    const rows = pairRows(response, gauge, false).filter((r) => r.kind !== "part" || shared.includes(r.channel));
    const partNames = rows.filter((r) => r.kind === "part").map((r) => r.channel);
    const [parts, totals] = await Promise.all([
      Promise.all(batches.map((b, i) => decompositionSeries(b.id, items[i]!.group, partNames))),
      Promise.all(crest.map((r) => (r ? runSeries(r.id, [gauge, response].filter((c): c is string => !!c)) : Promise.resolve([] as Series[])))),
    ]);
    const label = (i: number) => {
      const a = amplitudes[i];
      const g = batches[i]!.groupCount > 1 ? ` group ${items[i]!.group}` : "";
      return `batch ${batches[i]!.id}${g} ${crest[i]?.caseName ?? ""}${a !== undefined ? ` (A = ${formatValue(a)} m)` : ""}`;
    };
    const last = rows[rows.length - 1];
    for (const row of rows) {
      const power = amplitudePower(row.kind, row.part);
      const items: LabelledSeries[] = [];
      batches.forEach((_, i) => {
        const source = row.kind === "part" ? parts[i]! : totals[i]!;
        const s = source.find((x) => x.channel === row.channel);
        const a = amplitudes[i];
        if (s) items.push({ label: label(i), series: s, scale: normalise && a !== undefined ? 1 / a ** power : 1 });
      });
      const unit = unitOf(row.channel);
      const scaled = normalise && amplitudes.every((a) => a !== undefined);
      const yUnit = scaled ? (power === 1 ? `${unit}/m` : `${unit}/m²`) : unit;
      const rowTitle = row.kind === "elevation" ? `${row.channel} crest` : row.kind === "total" ? `${row.channel} total (crest)` : row.title;
      res.chart(
        createChart(plots, {
          title: scaled ? `${rowTitle} / A${power === 2 ? "²" : ""}` : rowTitle,
          yLabel: `${row.kind === "elevation" ? "η" : row.kind === "part" && row.part ? PART_SHORT[row.part] : response} [${yUnit}]`,
          table: joinSeries(items),
          colors: PALETTE,
          axis,
          height: row === last ? 170 : 150,
          xAxisTitle: row === last,
          csvName: `compare_pairs_${state.pairs.join("-").replace(/:/g, "g")}_${row.channel}${scaled ? "_scaled" : ""}`,
        }),
      );
    }
    if (batches.length === 2) {
      // Two pairs: the server's comparison of their parts (the second against the first,
      // the reference: put the measured pair first), the difference B - A of each part of
      // the response as recorded, and the metrics of every part of the response.
      const names = [label(0), label(1)];
      try {
        const compared = await compareDecompositions(
          { batch: batches[0]!.id, group: items[0]!.group },
          { batch: batches[1]!.id, group: items[1]!.group },
          partNames,
          { series: true },
        );
        const differences: LabelledSeries[] = compared.map((p) => ({
          label: `${p.kind} B - A`,
          series: { channel: `${p.part}.difference`, startTimeS: p.startTimeS, dtS: p.dtS, values: p.difference },
        }));
        const unit = unitOf(response);
        res.chart(
          createChart(plots, {
            title: `${response} parts: ${names[1]} - ${names[0]}`,
            yLabel: `B - A [${unit}]`,
            table: joinSeries(differences),
            colors: PALETTE,
            axis,
            height: 170,
            xAxisTitle: true,
            csvName: `compare_pairs_${state.pairs.join("-").replace(/:/g, "g")}_${response}_difference`,
          }),
        );
        metrics.replaceChildren(h("h2", {}, "Metrics, part by part"), partMetricsTable(compared, `A = ${names[0]}`, `B = ${names[1]}`));
      } catch (e) {
        metrics.replaceChildren(notice("info", `part-by-part metrics are not available: ${(e as Error).message}`));
      }
    }
    addTools(
      `compare_pairs_${state.pairs.join("-").replace(/:/g, "g")}_${response}`,
      `${response}: ${batches.map((b, i) => `batch ${b.id}${b.groupCount > 1 ? ` group ${items[i]!.group}` : ""} (${crest[i]?.caseName ?? b.label})`).join(" vs ")} (BasinTwin)`,
    );
  };

  if (mode === "runs" && state.runs.length < 2) {
    problem.append(notice("info", "Give two or more run ids (or switch to pairs and give batch ids)."));
    if (state.runs.length === 1) idsInput.value = `${state.runs[0]}, `;
  } else {
    (mode === "pairs" ? comparePairsView() : compareRunsView())
      .then(() => (root.dataset.drawn = "true"))
      .catch((e: Error) => problem.append(notice("error", e.message)));
  }

  return { element: root, destroy: () => res.destroy() };
}
