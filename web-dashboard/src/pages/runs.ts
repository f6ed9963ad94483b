// Runs and batches: a live list. It subscribes to every change (/api/v1/events with no
// ids), then lists, then applies the events newer than the list (events.ts); the rows
// update in place as runs progress and finish, with no reload.

import {
  cancelBatch,
  cancelRun,
  isFinal,
  listBatchesPage,
  listRunsPage,
  type Batch,
  type Run,
  type RunState,
} from "../api";
import { clear, h, notice } from "../dom";
import { batchMatches, compareIds, LiveCollection, runMatches } from "../events";
import { formatPhase, formatTime, runDuration } from "../format";
import type { Navigator, Page } from "../page";
import { EventStream } from "../sse";
import { shortState, type RunsView, type ViewState } from "../url";

const STATES: RunState[] = [
  "RUN_STATE_QUEUED",
  "RUN_STATE_RUNNING",
  "RUN_STATE_SUCCEEDED",
  "RUN_STATE_FAILED",
  "RUN_STATE_CANCELLED",
];

const KIND_NAMES: { [k: string]: string } = {
  BATCH_KIND_SINGLE: "single",
  BATCH_KIND_PAIR: "pair",
  BATCH_KIND_FOUR_PHASE: "four-phase",
  BATCH_KIND_SWEEP: "sweep",
};

export function stateBadge(state: RunState): HTMLElement {
  const s = shortState(state);
  return h("span", { class: `state state-${s.toLowerCase()}` }, s);
}

export function progressBar(progress: number, label: string): HTMLElement {
  const pct = Math.round(Math.max(0, Math.min(1, progress)) * 100);
  return h(
    "span",
    { class: "progress" },
    h("progress", { max: 100, value: pct, "aria-label": label }),
    h("span", { class: "progress-text" }, `${pct} %`),
  );
}

// The page of a batch: its pair page when it has decomposed groups, else its runs.
export function batchView(batch: Batch): ViewState {
  return batch.kind === "BATCH_KIND_SINGLE" ? { view: "runs", batch: batch.id } : { view: "pair", batch: batch.id, group: 0 };
}

// Rows per page of the run and batch lists.
export const LIST_PAGE = 50;

export function runsPage(state: RunsView, nav: Navigator): Page {
  const root = h("section", { class: "page page-runs", "aria-labelledby": "runs-title" });
  const live = document.getElementById("live")!;
  // Each list shows one page the server returned (newest first, LIST_PAGE rows), and the
  // live events of the records in that page's id range: on the newest page, records newer
  // than its oldest row too (new submissions appear at the top).
  const bounds = { runs: { low: "", high: "" }, batches: { low: "", high: "" } };
  const inPage = (which: "runs" | "batches", id: string) => {
    const { low, high } = bounds[which];
    return (!low || compareIds(id, low) >= 0) && (!high || compareIds(id, high) <= 0);
  };
  const runs = new LiveCollection<Run>((r) => runMatches(r, state) && inPage("runs", r.id));
  const batches = new LiveCollection<Batch>(
    (b) => batchMatches(b, state) && (!state.batch || b.id === state.batch) && inPage("batches", b.id),
  );

  // Filters: each change is a new view (and URL), so a filtered list is a link.
  const stateSelect = h(
    "select",
    { id: "filter-state", name: "state" },
    h("option", { value: "" }, "any"),
    ...STATES.map((s) => h("option", { value: shortState(s), selected: state.state === s }, shortState(s).toLowerCase())),
  );
  const batchInput = h("input", {
    id: "filter-batch",
    name: "batch",
    inputmode: "numeric",
    placeholder: "id",
    size: 6,
    value: state.batch ?? "",
  });
  const caseInput = h("input", {
    id: "filter-case",
    name: "case",
    list: "case-names",
    placeholder: "e.g. F14",
    size: 12,
    value: state.caseName ?? "",
  });
  const caseNames = h("datalist", { id: "case-names" });
  const apply = () => {
    const batch = batchInput.value.trim();
    nav.go({
      view: "runs",
      state: STATES.find((s) => shortState(s) === stateSelect.value),
      batch: /^[1-9][0-9]*$/.test(batch) ? batch : undefined,
      caseName: caseInput.value.trim() || undefined,
    });
  };
  stateSelect.addEventListener("change", apply);
  const filters = h(
    "form",
    {
      class: "filters",
      role: "search",
      "aria-label": "filter runs",
      onsubmit: (e: Event) => {
        e.preventDefault();
        apply();
      },
    },
    h("label", { for: "filter-state" }, "State"),
    stateSelect,
    h("label", { for: "filter-batch" }, "Batch"),
    batchInput,
    h("label", { for: "filter-case" }, "Case"),
    caseInput,
    caseNames,
    h("button", { type: "submit" }, "Filter"),
    state.state || state.batch || state.caseName
      ? h("a", { href: nav.href({ view: "runs" }), "data-nav": true, class: "clear-filter" }, "clear filters")
      : null,
  );

  const message = h("div", { class: "messages" });
  const batchBody = h("tbody");
  const runBody = h("tbody");
  const batchCount = h("span", { class: "count" });
  const runCount = h("span", { class: "count" });
  // Both lists newest first, LIST_PAGE rows at a time (294 batches made a 16,000 px page),
  // paged by the server: tokens[k] is the page token of page k, next the one after the page
  // shown ("" on the oldest page).
  const paging = {
    runs: { tokens: [""], next: "" },
    batches: { tokens: [""], next: "" },
  };
  const pager = (which: "runs" | "batches") => {
    const info = h("span", { class: "pager-info", id: `${which}-pager-info` });
    const newer = h("button", { type: "button", class: "small", id: `${which}-newer` }, "newer");
    const older = h("button", { type: "button", class: "small", id: `${which}-older` }, "older");
    newer.addEventListener("click", () => {
      if (paging[which].tokens.length > 1) paging[which].tokens.pop();
      list();
    });
    older.addEventListener("click", () => {
      if (!paging[which].next) return;
      paging[which].tokens.push(paging[which].next);
      list();
    });
    return { element: h("div", { class: "pager", "aria-label": `pages of ${which}` }, newer, info, older), info, newer, older };
  };
  const runPager = pager("runs");
  const batchPager = pager("batches");
  // The rows shown (the newest page may have grown by live events: its first LIST_PAGE) and
  // the pager's text.
  const pageOf = <T>(items: T[], which: "runs" | "batches", p: ReturnType<typeof pager>): T[] => {
    const page = paging[which].tokens.length - 1;
    const first = page * LIST_PAGE;
    const shown = items.slice(0, LIST_PAGE);
    p.info.textContent = shown.length ? `${first + 1} to ${first + shown.length}, newest first` : "";
    p.newer.disabled = page === 0;
    p.older.disabled = !paging[which].next;
    p.element.hidden = page === 0 && !paging[which].next;
    return shown;
  };
  root.append(
    h("h1", { id: "runs-title" }, "Runs and batches"),
    filters,
    message,
    h(
      "section",
      { "aria-labelledby": "batches-title" },
      h("h2", { id: "batches-title" }, "Batches ", batchCount),
      h(
        "div",
        { class: "table-wrap" },
        h(
          "table",
          { class: "list", id: "batches" },
          h(
            "thead",
            {},
            h(
              "tr",
              {},
              ...["Batch", "Kind", "Label", "Groups", "State", "Progress", "Created", "Finished", "Duration", ""].map((t) =>
                h("th", { scope: "col" }, t),
              ),
            ),
          ),
          batchBody,
        ),
      ),
      batchPager.element,
    ),
    h(
      "section",
      { "aria-labelledby": "runs-list-title" },
      h("h2", { id: "runs-list-title" }, "Runs ", runCount),
      h(
        "div",
        { class: "table-wrap" },
        h(
          "table",
          { class: "list", id: "runs" },
          h(
            "thead",
            {},
            h(
              "tr",
              {},
              ...["Run", "Batch", "Case", "Phase", "Source", "State", "Progress", "Created", "Finished", "Duration", ""].map(
                (t) => h("th", { scope: "col" }, t),
              ),
            ),
          ),
          runBody,
        ),
      ),
      runPager.element,
    ),
  );

  const cancelButton = (label: string, action: () => Promise<unknown>) =>
    h(
      "button",
      {
        type: "button",
        class: "small",
        "aria-label": label,
        onclick: (e: Event) => {
          const b = e.currentTarget as HTMLButtonElement;
          b.disabled = true;
          action().catch((err: Error) => {
            message.replaceChildren(notice("error", err.message));
            b.disabled = false;
          });
        },
      },
      "cancel",
    );

  const runRow = (r: Run, now: number) =>
    h(
      "tr",
      { "data-run-id": r.id, "data-state": shortState(r.state) },
      h("td", {}, h("a", { href: nav.href({ view: "run", id: r.id, channels: [] }), "data-nav": true }, r.id)),
      h("td", {}, h("a", { href: nav.href({ view: "runs", batch: r.batchId }), "data-nav": true }, r.batchId)),
      h("td", {}, r.caseName),
      h("td", { class: "num" }, formatPhase(r.phaseDeg)),
      h(
        "td",
        {},
        r.source === "RUN_SOURCE_MEASURED" ? "measured" : "simulated",
        r.reusedFromRunId && r.reusedFromRunId !== "0" ? h("span", { class: "reused", title: `answered from run ${r.reusedFromRunId}` }, " (reused)") : null,
      ),
      h("td", {}, stateBadge(r.state)),
      h("td", {}, progressBar(r.progress, `progress of run ${r.id}`)),
      h("td", { class: "time" }, formatTime(r.createdAtUnixMs)),
      h("td", { class: "time" }, formatTime(r.finishedAtUnixMs)),
      h("td", { class: "num" }, runDuration(r, now)),
      h("td", {}, isFinal(r.state) ? null : cancelButton(`cancel run ${r.id}`, () => cancelRun(r.id))),
    );

  const batchRow = (b: Batch, now: number) =>
    h(
      "tr",
      { "data-batch-id": b.id, "data-state": shortState(b.state) },
      h("td", {}, h("a", { href: nav.href(batchView(b)), "data-nav": true }, b.id)),
      h("td", {}, KIND_NAMES[b.kind] ?? b.kind),
      h("td", {}, b.label),
      h("td", { class: "num" }, b.groupCount),
      h("td", {}, stateBadge(b.state)),
      h("td", {}, progressBar(b.progress, `progress of batch ${b.id}`)),
      h("td", { class: "time" }, formatTime(b.createdAtUnixMs)),
      h("td", { class: "time" }, formatTime(b.finishedAtUnixMs)),
      h("td", { class: "num" }, runDuration(b, now)),
      h("td", {}, isFinal(b.state) ? null : cancelButton(`cancel batch ${b.id}`, () => cancelBatch(b.id))),
    );

  let frame = 0;
  const render = () => {
    frame = 0;
    if (!runs.snapshotTaken) return;
    const now = Date.now();
    const rs = runs.list();
    const bs = batches.list();
    runBody.replaceChildren(
      ...(rs.length
        ? pageOf(rs, "runs", runPager).map((r) => runRow(r, now))
        : [h("tr", {}, h("td", { colspan: 11, class: "empty" }, "no runs"))]),
    );
    batchBody.replaceChildren(
      ...(bs.length
        ? pageOf(bs, "batches", batchPager).map((b) => batchRow(b, now))
        : [h("tr", {}, h("td", { colspan: 10, class: "empty" }, "no batches"))]),
    );
    // A count only when the one page is the whole list (the server gives no total).
    const whole = (which: "runs" | "batches") => paging[which].tokens.length === 1 && !paging[which].next;
    runCount.textContent = whole("runs") ? `(${rs.length})` : "";
    batchCount.textContent = whole("batches") ? `(${bs.length})` : "";
    const names = [...new Set(rs.map((r) => r.caseName))].sort();
    clear(caseNames);
    for (const n of names) caseNames.append(h("option", { value: n }));
  };
  const schedule = () => {
    if (!frame) frame = requestAnimationFrame(render);
  };

  let generation = 0;
  // The id range of a listed page: on the newest page no upper bound (new records join it);
  // a full page with older ones after it has its oldest row as the lower bound.
  const setBounds = (which: "runs" | "batches", items: { id: string }[], next: string) => {
    const newest = paging[which].tokens.length === 1;
    bounds[which] = {
      low: next && items.length ? items[items.length - 1].id : "",
      high: newest || !items.length ? "" : items[0].id,
    };
  };
  const list = () => {
    runs.reset();
    batches.reset();
    const mine = ++generation;
    const runTokens = paging.runs.tokens;
    const batchTokens = paging.batches.tokens;
    Promise.all([
      listRunsPage({ state: state.state, batch: state.batch, caseName: state.caseName }, LIST_PAGE, runTokens[runTokens.length - 1]),
      listBatchesPage({ state: state.state }, LIST_PAGE, batchTokens[batchTokens.length - 1]),
    ])
      .then(([rs, bs]) => {
        if (mine !== generation) return;
        paging.runs.next = rs.nextPageToken;
        paging.batches.next = bs.nextPageToken;
        setBounds("runs", rs.items, rs.nextPageToken);
        setBounds("batches", bs.items, bs.nextPageToken);
        // A batch filter names one batch: its runs are one short page, and the batch list
        // shows that batch only.
        runs.setSnapshot(rs.items);
        batches.setSnapshot(bs.items);
        schedule();
      })
      .catch((err: Error) => message.append(notice("error", `could not list runs: ${err.message}`)));
  };
  const stream = new EventStream("/api/v1/events", {
    onOpen() {
      live.textContent = "live";
      live.className = "live live-on";
      message.replaceChildren();
      list();
    },
    onEvent(event) {
      try {
        if (event.type === "run") {
          if (runs.apply(JSON.parse(event.data) as Run)) schedule();
        } else if (event.type === "batch") {
          if (batches.apply(JSON.parse(event.data) as Batch)) schedule();
        } else if (event.type === "deleted") {
          // Batches deleted (here or by another client): their rows go without a reload.
          const deleted = JSON.parse(event.data) as { batchIds: string[]; runIds: string[] };
          const changedRuns = runs.remove(deleted.runIds);
          if (batches.remove(deleted.batchIds) || changedRuns) schedule();
        }
      } catch {
        // a malformed event: ignore it, the next one carries the full record
      }
    },
    onProblem(text, retrying) {
      live.textContent = retrying ? "reconnecting" : "not live";
      live.className = "live live-off";
      // Refused (a server without the all-changes stream): the list as it is now, with
      // the reason it will not update.
      message.replaceChildren(notice(retrying ? "warning" : "error", retrying ? text : `${text} (reload to refresh)`));
      if (!retrying) list();
    },
  }).start();

  // Durations of running records grow: refresh them every second.
  const tick = setInterval(() => {
    if (runs.list().some((r) => !isFinal(r.state)) || batches.list().some((b) => !isFinal(b.state))) schedule();
  }, 1000);

  return {
    element: root,
    destroy() {
      stream.stop();
      clearInterval(tick);
      if (frame) cancelAnimationFrame(frame);
    },
  };
}
