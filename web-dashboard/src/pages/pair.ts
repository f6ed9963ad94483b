// A pair (or four-phase set) in the reference paper's layout: one column of time plots on
// a shared time axis and cursor -- the crest and trough elevation at a gauge, the total
// response of both twins, then its odd, even subharmonic and even superharmonic parts --
// followed by the spectra of the parts and the summary table of peak ratios.

import {
  ApiError,
  decompositionSeries,
  decompositionSpectra,
  getBatch,
  getDecomposition,
  isFinal,
  listRuns,
  runSeries,
  summaryNumber,
  type Batch,
  type Decomposition,
  type DecompositionSummary,
  type Run,
  type Series,
} from "../api";
import { CREST_COLOR, PALETTE, TROUGH_COLOR, TimeAxis, createChart } from "../charts";
import {
  PART_SHORT,
  PART_TITLES,
  defaultGauge,
  defaultResponse,
  gaugesOf,
  pairRows,
  phaseLabel,
  responsesOf,
  splitPart,
  unitOf,
  type PartName,
} from "../channels";
import { facts, h, notice } from "../dom";
import { formatPercent, formatValue } from "../format";
import { Resources, type Navigator, type Page } from "../page";
import { EventStream } from "../sse";
import { joinSeries } from "../table";
import { shortState, type PairView } from "../url";
import { downloadAll, downloadFigure } from "./common";
import { progressBar, stateBadge } from "./runs";

const PART_COLOR = "#202020";
const DEFAULT_FMAX_HZ = 3;

export function phaseColor(deg: number, index: number): string {
  const d = Math.round(deg);
  if (d === 0) return CREST_COLOR;
  if (d === 180) return TROUGH_COLOR;
  return PALETTE[(index + 2) % PALETTE.length]!;
}

function summaryTable(summary: DecompositionSummary | undefined, highlight: string[]): HTMLElement {
  const channels = summary?.channels ?? [];
  const parts: PartName[] = summary?.fourPhase
    ? ["even", "even_sub", "even_super", "h0", "h1", "h2", "h3"]
    : ["even", "even_sub", "even_super"];
  const head = h(
    "tr",
    {},
    h("th", { scope: "col" }, "Channel"),
    h("th", { scope: "col" }, "Odd peak"),
    h("th", { scope: "col" }, "at [s]"),
    ...parts.map((p) => h("th", { scope: "col", title: `peak of the ${PART_TITLES[p]} part relative to the odd peak` }, `${PART_SHORT[p]} / odd`)),
    h("th", { scope: "col", title: "arrival of the free (spurious) superharmonic packet and its delay after the group" }, "Free super packet [s]"),
  );
  const rows = channels.map((c) => {
    const part = (name: string) => c.parts.find((p) => p.part === name && p.valid);
    const odd = part("odd");
    const unit = unitOf(c.channel);
    const packet = c.freeSuperharmonicPacket;
    return h(
      "tr",
      { class: highlight.includes(c.channel) ? "selected" : "", "data-channel": c.channel },
      h(
        "th",
        { scope: "row" },
        c.channel,
        c.complete ? null : h("span", { class: "warn", title: c.message ?? "" }, " (incomplete)"),
        c.negligible
          ? h("span", { class: "muted", title: "round-off beside the other channels of its unit: its ratios mean nothing" }, " (round-off)")
          : null,
      ),
      h("td", { class: "num" }, formatValue(summaryNumber(odd?.peak), unit)),
      h("td", { class: "num" }, formatValue(summaryNumber(odd?.timeS))),
      ...parts.map((p) => h("td", { class: "num" }, formatPercent(summaryNumber(part(p)?.ratioToOdd)))),
      h(
        "td",
        { class: "num" },
        packet?.found
          ? `${formatValue(summaryNumber(packet.arrivalTimeS))} (+${formatValue(summaryNumber(packet.delayAfterGroupS))})`
          : "—",
      ),
    );
  });
  const cut = summaryNumber(summary?.filter?.cutoffHz);
  const fp = summaryNumber(summary?.filter?.peakFrequencyHz);
  return h(
    "div",
    { class: "table-wrap" },
    h(
      "table",
      { class: "list summary", id: "summary" },
      h(
        "caption",
        {},
        "Peak of each part relative to the odd peak",
        cut !== undefined ? ` (sub/super cut-off ${formatValue(cut)} Hz${fp !== undefined ? `, fp ${formatValue(fp)} Hz` : ""})` : "",
      ),
      h("thead", {}, head),
      h("tbody", {}, ...rows),
    ),
  );
}

export function pairPage(state: PairView, nav: Navigator): Page {
  const root = h("section", { class: "page page-pair", "aria-labelledby": "pair-title" });
  const res = new Resources();
  if (!state.batch) {
    root.append(h("h1", { id: "pair-title" }, "Pair"), notice("error", "the link names no batch: ?view=pair&batch=BATCH_ID"));
    return { element: root, destroy: () => res.destroy() };
  }
  const batchId = state.batch;
  const title = h("h1", { id: "pair-title" }, `Batch ${batchId}`);
  const status = h("div", { class: "record" });
  const problem = h("div", { class: "messages" });
  const controls = h("form", { class: "controls", "aria-label": "what to plot" });
  const tools = h("div", { class: "page-tools" });
  const plots = h("div", { class: "plots pair-plots", id: "pair-plots" });
  const spectraBox = h("section", { class: "spectra", "aria-labelledby": "spectra-title" });
  const summaryBox = h("section", { class: "summary-box", "aria-labelledby": "summary-title" });
  root.append(title, status, problem, controls, tools, plots, spectraBox, summaryBox);

  let view: PairView = { ...state };
  const axis = new TimeAxis({ from: state.from, to: state.to });
  axis.onChange((w) => {
    view = { ...view, from: w.from, to: w.to };
    nav.replace(view);
  });

  let batch: Batch | undefined;
  let members: Run[] = [];
  let decomposition: Decomposition | undefined;
  let drawn = false;

  // The PNG's title: what a figure pasted into a report must say by itself.
  const figureTitle = () => {
    const caseName = members.find((r) => r.groupIndex === view.group)?.caseName ?? batch?.label ?? "";
    const groups = batch && batch.groupCount > 1 ? ` of ${batch.groupCount}` : "";
    return `${caseName}: batch ${batchId}, group ${view.group}${groups}, ${view.response ?? ""} (BasinTwin)`;
  };

  const showStatus = (b: Batch) => {
    batch = b;
    const group = members.filter((r) => r.groupIndex === view.group).sort((a, c) => a.phaseDeg - c.phaseDeg);
    title.textContent = `${b.kind === "BATCH_KIND_FOUR_PHASE" ? "Four-phase set" : "Pair"} ${b.id}: ${group[0]?.caseName ?? b.label}`;
    status.replaceChildren(
      facts([
        ["State", h("span", { "data-state": shortState(b.state) }, stateBadge(b.state))],
        ["Progress", progressBar(b.progress, `progress of batch ${b.id}`)],
        ["Label", b.label],
        [
          "Members",
          ...group.flatMap((r, i) => [
            i ? " · " : "",
            h("a", { href: nav.href({ view: "run", id: r.id, channels: [] }), "data-nav": true }, `run ${r.id}`),
            ` ${phaseLabel(r.phaseDeg)} `,
            stateBadge(r.state),
          ]),
        ],
      ]),
    );
  };

  const buildControls = (responses: string[], gauges: string[]) => {
    const response = view.response && responses.includes(view.response) ? view.response : defaultResponse(responses);
    const gauge = view.gauge && gauges.includes(view.gauge) ? view.gauge : defaultGauge(gauges);
    view = { ...view, response, gauge };
    const groupSelect =
      batch && batch.groupCount > 1
        ? h(
            "select",
            { id: "pair-group", name: "group" },
            ...Array.from({ length: batch.groupCount }, (_, g) => {
              const name = members.find((r) => r.groupIndex === g)?.caseName ?? `group ${g}`;
              return h("option", { value: g, selected: g === view.group }, `${g}: ${name}`);
            }),
          )
        : null;
    const responseSelect = h(
      "select",
      { id: "pair-response", name: "response" },
      ...responses.map((r) => h("option", { value: r, selected: r === response }, r)),
    );
    const gaugeSelect = h(
      "select",
      { id: "pair-gauge", name: "gauge" },
      ...gauges.map((g) => h("option", { value: g, selected: g === gauge }, g)),
    );
    const fmaxInput = h("input", {
      id: "pair-fmax",
      name: "fmax",
      type: "number",
      min: 0.1,
      max: 100,
      step: 0.1,
      value: view.fmax ?? DEFAULT_FMAX_HZ,
    });
    const logBox = h("input", { id: "pair-slog", name: "slog", type: "checkbox", checked: !!view.specLog });
    const changed = () => {
      const fmax = Number(fmaxInput.value);
      const next: PairView = {
        ...view,
        group: groupSelect ? Number((groupSelect as HTMLSelectElement).value) : view.group,
        response: responseSelect.value,
        gauge: gaugeSelect.value,
        fmax: Number.isFinite(fmax) && fmax > 0 && fmax !== DEFAULT_FMAX_HZ ? fmax : undefined,
        specLog: logBox.checked || undefined,
        ...axis.current,
      };
      if (next.group !== view.group) {
        nav.go({ ...next, response: undefined, gauge: undefined });
        return;
      }
      view = next;
      nav.replace(view);
      void draw();
    };
    for (const el of [groupSelect, responseSelect, gaugeSelect, fmaxInput, logBox]) el?.addEventListener("change", changed);
    controls.replaceChildren(
      ...(groupSelect ? [h("label", { for: "pair-group" }, "Group"), groupSelect] : []),
      h("label", { for: "pair-response" }, "Response"),
      responseSelect,
      h("label", { for: "pair-gauge" }, "Gauge"),
      gaugeSelect,
      h("label", { for: "pair-fmax" }, "Spectra up to [Hz]"),
      fmaxInput,
      h("span", { class: "check" }, logBox, h("label", { for: "pair-slog" }, "log amplitude")),
    );
    tools.replaceChildren(
      h("button", { type: "button", onclick: () => downloadAll(res.charts, `batch${batchId}_g${view.group}_${view.response ?? ""}`, axis.current) }, "CSV of all rows"),
      h(
        "button",
        {
          type: "button",
          onclick: () => void downloadFigure(res.charts, `batch${batchId}_g${view.group}_${view.response ?? ""}`, figureTitle()),
        },
        "PNG of the figure",
      ),
      h(
        "a",
        {
          href: nav.href({ view: "compare", runs: [], pairs: [batchId], channels: [], response: view.response, group: view.group, norm: "none" }),
          "data-nav": true,
        },
        "Compare with other pairs",
      ),
    );
  };

  const drawSpectra = async (d: Decomposition, response: string) => {
    const parts = ["odd", "even_sub", "even_super"].map((p) => `${response}.${p}`).filter((p) => d.parts.some((c) => c.name === p));
    spectraBox.replaceChildren(h("h2", { id: "spectra-title" }, `Spectra of the ${response} parts`));
    try {
      const spectra = await decompositionSpectra(batchId, view.group, parts, view.fmax ?? DEFAULT_FMAX_HZ);
      const series: Series[] = spectra.map((s) => ({ channel: s.channel, startTimeS: s.f0Hz, dtS: s.dfHz, values: s.amplitude }));
      const unit = unitOf(response);
      res.chart(
        createChart(spectraBox, {
          title: `${response} amplitude spectra (${spectra[0]?.window ?? ""} window)`,
          yLabel: unit ? `amplitude [${unit}]` : "amplitude",
          xLabel: "frequency [Hz]",
          table: joinSeries(series.map((s) => ({ label: s.channel, series: s }))),
          colors: ["#202020", "#1d5bbf", "#c8361d"],
          height: 200,
          yLog: !!view.specLog,
          csvName: `batch${batchId}_g${view.group}_${response}_spectra`,
        }),
      );
    } catch (e) {
      spectraBox.append(notice("warning", `spectra are not available: ${(e as Error).message}`));
    }
  };

  const draw = async () => {
    const d = decomposition;
    if (!d || !view.response) return;
    const response = view.response;
    const gauge = view.gauge;
    const group = members.filter((r) => r.groupIndex === view.group).sort((a, c) => a.phaseDeg - c.phaseDeg);
    const fourPhase = d.phasesDeg.length === 4;
    const rows = pairRows(response, gauge, fourPhase).filter((r) => r.kind !== "part" || d.parts.some((p) => p.name === r.channel));
    res.clearCharts();
    plots.replaceChildren(h("p", { class: "loading" }, "loading series…"));
    try {
      const memberChannels = [gauge, response].filter((c): c is string => !!c);
      const [memberSeries, partSeries] = await Promise.all([
        Promise.all(group.map((r) => runSeries(r.id, memberChannels))),
        decompositionSeries(
          batchId,
          view.group,
          rows.filter((r) => r.kind === "part").map((r) => r.channel),
        ),
      ]);
      plots.replaceChildren();
      const last = rows[rows.length - 1];
      for (const row of rows) {
        const unit = unitOf(row.channel);
        const base = splitPart(row.channel).base;
        if (row.kind === "part") {
          const s = partSeries.find((p) => p.channel === row.channel);
          if (!s) continue;
          res.chart(
            createChart(plots, {
              title: row.title,
              yLabel: `${row.part ? PART_SHORT[row.part] : base} [${unit}]`,
              table: joinSeries([{ label: row.channel, series: s }]),
              colors: [PART_COLOR],
              axis,
              height: row === last ? 170 : 150,
              xAxisTitle: row === last,
              csvName: `batch${batchId}_g${view.group}_${row.channel}`,
            }),
          );
        } else {
          const items = group.flatMap((r, i) => {
            const s = memberSeries[i]!.find((m) => m.channel === row.channel);
            return s ? [{ label: `${row.channel} ${phaseLabel(r.phaseDeg)} run ${r.id}`, series: s, color: phaseColor(r.phaseDeg, i) }] : [];
          });
          res.chart(
            createChart(plots, {
              title: row.kind === "elevation" ? `elevation at ${row.channel.replace(/^eta\./, "")}` : row.title,
              yLabel: row.kind === "elevation" ? `η [${unit}]` : `${base} [${unit}]`,
              table: joinSeries(items),
              colors: items.map((i) => i.color),
              axis,
              height: 150,
              xAxisTitle: false,
              csvName: `batch${batchId}_g${view.group}_${row.channel}_members`,
            }),
          );
        }
      }
      drawn = true;
      root.dataset.drawn = "true";
    } catch (e) {
      plots.replaceChildren(notice("error", `could not load the series: ${(e as Error).message}`));
    }
    summaryBox.replaceChildren(
      h("h2", { id: "summary-title" }, "Summary"),
      summaryTable(d.summary, [response, gauge ?? ""]),
    );
    await drawSpectra(d, response);
  };

  // One request at a time; a finish reported meanwhile asks again afterwards.
  let asking = false;
  let again = false;
  const tryDecomposition = async (): Promise<void> => {
    if (drawn || !batch) return;
    if (asking) {
      again = true;
      return;
    }
    asking = true;
    try {
      const d = await getDecomposition(batchId, view.group);
      if (d.state === "DECOMPOSITION_STATE_FAILED") {
        problem.replaceChildren(
          h("div", { class: "notice notice-error", role: "alert" }, h("strong", {}, "The decomposition failed: "), d.error || "(no message)"),
        );
        return;
      }
      if (d.state !== "DECOMPOSITION_STATE_SUCCEEDED") {
        problem.replaceChildren(notice("info", "The decomposition is being computed."));
        return;
      }
      problem.replaceChildren();
      decomposition = d;
      const partNames = d.parts.map((p) => p.name);
      const gauges = gaugesOf(responsesOf(partNames));
      buildControls(responsesOf(partNames), gauges);
      await draw();
    } catch (e) {
      if (e instanceof ApiError && e.code === "FAILED_PRECONDITION") {
        // A member that failed or was cancelled never completes the group: say why.
        if (!showMemberFailures()) problem.replaceChildren(notice("info", `Waiting for the members: ${e.message}`));
      } else {
        problem.replaceChildren(notice("error", (e as Error).message));
      }
    } finally {
      asking = false;
      if (again && !drawn) {
        again = false;
        void tryDecomposition();
      }
    }
  };

  // The group's failed and cancelled members, as alerts; whether there were any.
  const showMemberFailures = (): boolean => {
    const ended = members.filter(
      (r) => r.groupIndex === view.group && (r.state === "RUN_STATE_FAILED" || r.state === "RUN_STATE_CANCELLED"),
    );
    if (ended.length === 0) return false;
    problem.replaceChildren(
      ...ended.map((r) =>
        r.state === "RUN_STATE_FAILED"
          ? h("div", { class: "notice notice-error", role: "alert" }, h("strong", {}, `Run ${r.id} failed: `), r.error || "(no message)")
          : h("div", { class: "notice notice-warning", role: "status" }, `Run ${r.id} was cancelled: the group has no decomposition.`),
      ),
    );
    return true;
  };

  const refreshMembers = async () => {
    members = await listRuns({ batch: batchId });
    if (batch) showStatus(batch);
    showMemberFailures();
  };

  Promise.all([getBatch(batchId), listRuns({ batch: batchId })])
    .then(async ([b, rs]) => {
      members = rs;
      showStatus(b);
      if (b.kind === "BATCH_KIND_SINGLE") {
        problem.replaceChildren(
          notice("info", "This batch is a single run: it has no decomposition."),
          h("p", {}, h("a", { href: nav.href({ view: "run", id: rs[0]?.id, channels: [] }), "data-nav": true }, `open run ${rs[0]?.id ?? ""}`)),
        );
        return;
      }
      if (view.group >= b.groupCount) {
        problem.replaceChildren(notice("error", `group = ${view.group}: batch ${b.id} has groups 0 to ${b.groupCount - 1}`));
        return;
      }
      await tryDecomposition();
    })
    .catch((e: Error) => problem.replaceChildren(notice("error", e.message)));

  // Live status; when the batch (or the group's members) finish, the figure is drawn.
  const stream = new EventStream(`/api/v1/events?batch=${encodeURIComponent(batchId)}`, {
    onOpen() {},
    onEvent(event) {
      if (event.type !== "batch") return;
      let b: Batch;
      try {
        b = JSON.parse(event.data) as Batch;
      } catch {
        return;
      }
      const stateChanged = !batch || batch.state !== b.state;
      batch = b;
      showStatus(b);
      if (stateChanged) {
        void refreshMembers().then(() => (isFinal(b.state) ? tryDecomposition() : undefined));
      }
    },
    onProblem(text, retrying) {
      if (!retrying) problem.append(notice("warning", text));
    },
  }).start();
  res.onDestroy(() => stream.stop());

  return { element: root, destroy: () => res.destroy() };
}
