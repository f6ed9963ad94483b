// One run: its record (live while it runs), its error if it failed, its spec, and plots
// of any of its channels on one shared time axis with zoom and a cursor.

import { cancelRun, getRun, isFinal, listChannels, runSeries, type ChannelInfo, type Run } from "../api";
import { TimeAxis, createChart, type Chart } from "../charts";
import { unitOf } from "../channels";
import { facts, h, notice } from "../dom";
import { formatPhase, formatTime, runDuration } from "../format";
import { Resources, type Navigator, type Page } from "../page";
import { EventStream } from "../sse";
import { joinSeries } from "../table";
import { shortState, type RunView } from "../url";
import { downloadAll } from "./common";
import { progressBar, stateBadge } from "./runs";

// Shown when the URL names no channels: the paper's main probe and the two motions it
// discusses, when the run has them.
export function defaultRunChannels(names: string[]): string[] {
  const wanted = ["eta.WG9", "surge", "pitch"].filter((c) => names.includes(c));
  return wanted.length ? wanted : names.slice(0, 3);
}

function channelGroups(channels: ChannelInfo[]): [string, string[]][] {
  const groups = new Map<string, string[]>();
  for (const c of channels) {
    const n = c.name;
    const g = n.startsWith("eta.")
      ? "wave gauges"
      : n.startsWith("tension.")
        ? "line tensions"
        : n.startsWith("force.")
          ? "loads"
          : ["surge", "sway", "heave", "roll", "pitch", "yaw"].includes(n)
            ? "motions"
            : "other";
    if (!groups.has(g)) groups.set(g, []);
    groups.get(g)!.push(n);
  }
  return [...groups.entries()];
}

export function runPage(state: RunView, nav: Navigator): Page {
  const root = h("section", { class: "page page-run", "aria-labelledby": "run-title" });
  const res = new Resources();
  if (!state.id) {
    root.append(h("h1", { id: "run-title" }, "Run"), notice("error", "the link names no run: ?view=run&id=RUN_ID"));
    return { element: root, destroy: () => res.destroy() };
  }
  const id = state.id;
  const title = h("h1", { id: "run-title" }, `Run ${id}`);
  const header = h("div", { class: "record" });
  const problem = h("div", { class: "messages" });
  const specBox = h("details", { class: "spec" });
  const channelBox = h("fieldset", { class: "channel-picker" });
  const plots = h("div", { class: "plots", id: "run-plots" });
  const tools = h("div", { class: "page-tools" });
  root.append(title, header, problem, specBox, channelBox, tools, plots);

  let run: Run | undefined;
  let loadedPlots = false;
  let selected = [...state.channels];
  const axis = new TimeAxis({ from: state.from, to: state.to });
  axis.onChange((w) => nav.replace({ ...state, channels: selected, from: w.from, to: w.to }));

  const showRecord = (r: Run) => {
    run = r;
    title.textContent = `Run ${r.id}: ${r.caseName}`;
    header.replaceChildren(
      facts([
        ["State", h("span", { "data-state": shortState(r.state) }, stateBadge(r.state))],
        ["Progress", progressBar(r.progress, `progress of run ${r.id}`)],
        ["Batch", h("a", { href: nav.href({ view: "runs", batch: r.batchId }), "data-nav": true }, r.batchId), ` group ${r.groupIndex}`],
        ["Phase", formatPhase(r.phaseDeg)],
        ["Source", r.source === "RUN_SOURCE_MEASURED" ? "measured (upload)" : `simulated, ${r.engineVersion}`],
        ["Created", formatTime(r.createdAtUnixMs)],
        ["Finished", formatTime(r.finishedAtUnixMs) || "—"],
        ["Duration", runDuration(r, Date.now()) || "—"],
        ...(r.worker ? [["Worker", r.worker] as [string, ...(Node | string)[]]] : []),
        ...((r.attempts ?? 0) > 1 ? [["Attempts", String(r.attempts)] as [string, ...(Node | string)[]]] : []),
        ...(r.executorJob ? [["Job", r.executorJob] as [string, ...(Node | string)[]]] : []),
        ...(r.reusedFromRunId && r.reusedFromRunId !== "0"
          ? [
              [
                "Reused",
                "answered from run ",
                h("a", { href: nav.href({ view: "run", id: r.reusedFromRunId, channels: [] }), "data-nav": true }, r.reusedFromRunId),
              ] as [string, ...(Node | string)[]],
            ]
          : []),
      ]),
      h(
        "p",
        { class: "actions" },
        isFinal(r.state)
          ? null
          : h(
              "button",
              {
                type: "button",
                onclick: () => cancelRun(r.id).catch((e: Error) => problem.replaceChildren(notice("error", e.message))),
              },
              "Cancel run",
            ),
        h("a", { href: nav.href({ view: "compare", runs: [r.id], pairs: [], channels: selected, group: 0, norm: "none" }), "data-nav": true }, "Compare with another run"),
      ),
    );
    if (r.state === "RUN_STATE_FAILED") {
      problem.replaceChildren(h("div", { class: "notice notice-error", role: "alert" }, h("strong", {}, "The run failed: "), r.error || "(no message)"));
    } else if (r.state === "RUN_STATE_CANCELLED") {
      problem.replaceChildren(notice("warning", "The run was cancelled; it has no channels."));
    }
    if (!specBox.firstChild) {
      let pretty = r.specJson;
      try {
        pretty = JSON.stringify(JSON.parse(r.specJson), null, 2);
      } catch {
        // show it as stored
      }
      specBox.append(h("summary", {}, "Spec (canonical JSON)"), h("pre", { class: "json" }, pretty));
    }
    if (r.state === "RUN_STATE_SUCCEEDED" && !loadedPlots) {
      loadedPlots = true;
      void loadChannels(r);
    }
  };

  const drawPlots = async (r: Run) => {
    res.clearCharts();
    plots.replaceChildren(h("p", { class: "loading" }, "loading series…"));
    if (selected.length === 0) {
      plots.replaceChildren(notice("info", "Choose channels to plot."));
      return;
    }
    try {
      const series = await runSeries(r.id, selected);
      plots.replaceChildren();
      for (const s of series) {
        const unit = unitOf(s.channel);
        const isLast = s === series[series.length - 1];
        res.chart(
          createChart(plots, {
            title: s.channel,
            yLabel: unit ? `${s.channel} [${unit}]` : s.channel,
            table: joinSeries([{ label: s.channel, series: s }]),
            axis,
            height: isLast ? 190 : 170,
            xAxisTitle: isLast,
            csvName: `run${r.id}_${s.channel}`,
          }),
        );
      }
    } catch (e) {
      plots.replaceChildren(notice("error", `could not load the series: ${(e as Error).message}`));
    }
  };

  const loadChannels = async (r: Run) => {
    let channels: ChannelInfo[];
    try {
      channels = await listChannels(r.id);
    } catch (e) {
      channelBox.replaceChildren(notice("error", `could not list the channels: ${(e as Error).message}`));
      return;
    }
    const names = channels.map((c) => c.name);
    selected = selected.filter((c) => names.includes(c));
    if (selected.length === 0) selected = defaultRunChannels(names);
    channelBox.replaceChildren(h("legend", {}, `Channels (${channels.length}; ${channels[0] ? `${(1 / channels[0].dtS).toFixed(0)} Hz, ${channels[0].sampleCount} samples` : ""})`));
    for (const [group, members] of channelGroups(channels)) {
      const row = h("div", { class: "channel-group" }, h("span", { class: "group-name" }, group));
      for (const n of members) {
        const box = h("input", { type: "checkbox", id: `ch-${n}`, value: n, checked: selected.includes(n) });
        box.addEventListener("change", () => {
          selected = [...channelBox.querySelectorAll<HTMLInputElement>("input[type=checkbox]:checked")].map((b) => b.value);
          nav.replace({ ...state, channels: selected, ...axis.current });
          void drawPlots(r);
        });
        row.append(h("span", { class: "check" }, box, h("label", { for: `ch-${n}` }, n)));
      }
      channelBox.append(row);
    }
    tools.replaceChildren(
      h(
        "button",
        { type: "button", onclick: () => downloadAll(res.charts as Chart[], `run${r.id}`, axis.current) },
        "CSV of all plotted channels",
      ),
    );
    await drawPlots(r);
  };

  getRun(id)
    .then(showRecord)
    .catch((e: Error) => problem.replaceChildren(notice("error", e.message)));

  // Live record while the page is open (the stream sends the current record first).
  const stream = new EventStream(`/api/v1/events?run=${encodeURIComponent(id)}`, {
    onOpen() {},
    onEvent(event) {
      if (event.type !== "run") return;
      try {
        const r = JSON.parse(event.data) as Run;
        if (r.id === id && (!run || r.state !== run.state || r.progress !== run.progress || isFinal(r.state))) showRecord(r);
      } catch {
        // ignore a malformed event
      }
    },
    onProblem(text, retrying) {
      if (!retrying) problem.append(notice("warning", text));
    },
  }).start();
  res.onDestroy(() => stream.stop());

  return { element: root, destroy: () => res.destroy() };
}
