// View state in the URL: every page is "/?view=NAME&..." so a view is a link that can be
// shared or reloaded (the server serves index.html for "/", whatever the query). Parsing
// is forgiving: a value that is not allowed is dropped (the page then uses its default),
// never an exception. docs/dashboard.md lists the parameters.

import type { RunState } from "./api";

export type ViewName = "runs" | "run" | "pair" | "compare" | "submit" | "calibrations" | "calibration";

export interface TimeWindow {
  from?: number | undefined; // [s]
  to?: number | undefined; // [s]
}

export interface RunsView {
  view: "runs";
  state?: RunState | undefined;
  batch?: string | undefined;
  caseName?: string | undefined;
}

export interface RunView extends TimeWindow {
  view: "run";
  id?: string | undefined;
  channels: string[];
}

export interface PairView extends TimeWindow {
  view: "pair";
  batch?: string | undefined;
  group: number;
  response?: string | undefined; // e.g. "surge"; default: surge, else the first channel
  gauge?: string | undefined; // e.g. "eta.WG9"
  fmax?: number | undefined; // spectra up to [Hz]
  specLog?: boolean | undefined; // spectra on a logarithmic amplitude axis
}

export type Normalisation = "none" | "amplitude";

export interface CompareView extends TimeWindow {
  view: "compare";
  runs: string[]; // runs overlaid channel by channel
  pairs: string[]; // pair batches overlaid part by part: "ID" or "ID:G" (group G of batch ID)
  channels: string[]; // for runs
  response?: string | undefined; // for pairs
  group: number;
  norm: Normalisation; // pairs: odd and total by A, even parts by A^2
}

export interface SubmitView {
  view: "submit";
  caseName?: string | undefined;
  mode: "single" | "pair" | "four";
}

// The calibrations list, and one calibration (docs/calibration.md, "The server job").
export interface CalibrationsView {
  view: "calibrations";
  state?: RunState | undefined;
}
export interface CalibrationView extends TimeWindow {
  view: "calibration";
  id?: string | undefined;
}

export type ViewState = RunsView | RunView | PairView | CompareView | SubmitView | CalibrationsView | CalibrationView;

const RUN_STATES: RunState[] = [
  "RUN_STATE_QUEUED",
  "RUN_STATE_RUNNING",
  "RUN_STATE_SUCCEEDED",
  "RUN_STATE_FAILED",
  "RUN_STATE_CANCELLED",
];

// "SUCCEEDED", "succeeded" or "RUN_STATE_SUCCEEDED"; undefined when none of them.
export function parseRunState(text: string | null): RunState | undefined {
  if (!text) return undefined;
  const upper = text.toUpperCase();
  const full = upper.startsWith("RUN_STATE_") ? upper : `RUN_STATE_${upper}`;
  return RUN_STATES.find((s) => s === full);
}

export function shortState(state: RunState): string {
  return state.replace(/^RUN_STATE_/, "");
}

const ID = /^[1-9][0-9]{0,18}$/;
const CHANNEL = /^[A-Za-z0-9_.\-[\]=,]+$/;
const CASE_NAME = /^[A-Za-z0-9_.\-[\]=,]{1,200}$/;

function id(text: string | null): string | undefined {
  return text && ID.test(text) ? text : undefined;
}

// Pair items of the compare view: "ID" (the view's group) or "ID:G" (group G of batch ID),
// so that groups of one multi-case batch (F11 and m2F11 of the paper matrix) can be
// overlaid. Duplicates and anything else are dropped.
function pairItems(text: string | null): string[] {
  if (!text) return [];
  const out: string[] = [];
  for (const part of text.split(",")) {
    const m = /^\s*([1-9][0-9]{0,17})(?::([0-9]{1,6}))?\s*$/.exec(part);
    if (!m) continue;
    const value = m[2] !== undefined ? `${m[1]}:${Number(m[2])}` : m[1]!;
    if (!out.includes(value)) out.push(value);
  }
  return out;
}

// "ID" or "ID:G" as the batch id and its group (`fallback` when the item names none).
export function pairItem(item: string, fallback: number): { batch: string; group: number } {
  const [batch, group] = item.split(":");
  return { batch: batch!, group: group !== undefined ? Number(group) : fallback };
}

function ids(text: string | null): string[] {
  if (!text) return [];
  const out: string[] = [];
  for (const part of text.split(",")) {
    const value = id(part.trim());
    if (value && !out.includes(value)) out.push(value);
  }
  return out;
}

function channelList(text: string | null): string[] {
  if (!text) return [];
  return text
    .split(",")
    .map((c) => c.trim())
    .filter((c) => c !== "" && CHANNEL.test(c));
}

function channelName(text: string | null): string | undefined {
  return text && CHANNEL.test(text) && !text.includes(",") ? text : undefined;
}

function number(text: string | null): number | undefined {
  if (text === null || text.trim() === "") return undefined;
  const value = Number(text);
  return Number.isFinite(value) ? value : undefined;
}

function nonNegativeInt(text: string | null, fallback: number): number {
  const value = number(text);
  return value !== undefined && Number.isInteger(value) && value >= 0 && value < 1e6 ? value : fallback;
}

function window(params: URLSearchParams): TimeWindow {
  const from = number(params.get("from"));
  const to = number(params.get("to"));
  if (from !== undefined && to !== undefined && !(to > from)) return { from: undefined, to: undefined };
  return { from, to };
}

export function parseView(search: string): ViewState {
  const params = new URLSearchParams(search);
  switch (params.get("view")) {
    case "run":
      return { view: "run", id: id(params.get("id")), channels: channelList(params.get("ch")), ...window(params) };
    case "pair": {
      const fmax = number(params.get("fmax"));
      return {
        view: "pair",
        batch: id(params.get("batch")),
        group: nonNegativeInt(params.get("group"), 0),
        response: channelName(params.get("response")),
        gauge: channelName(params.get("gauge")),
        fmax: fmax !== undefined && fmax > 0 && fmax <= 1000 ? fmax : undefined,
        specLog: params.get("slog") === "1" ? true : undefined,
        ...window(params),
      };
    }
    case "compare":
      return {
        view: "compare",
        runs: ids(params.get("runs")),
        pairs: pairItems(params.get("pairs")),
        channels: channelList(params.get("ch")),
        response: channelName(params.get("response")),
        group: nonNegativeInt(params.get("group"), 0),
        norm: params.get("norm") === "amplitude" ? "amplitude" : "none",
        ...window(params),
      };
    case "calibrations":
      return { view: "calibrations", state: parseRunState(params.get("state")) };
    case "calibration":
      return { view: "calibration", id: id(params.get("id")), ...window(params) };
    case "submit": {
      const mode = params.get("mode");
      const caseName = params.get("case");
      return {
        view: "submit",
        caseName: caseName && CASE_NAME.test(caseName) ? caseName : undefined,
        mode: mode === "single" || mode === "four" ? mode : "pair",
      };
    }
    default: {
      const caseName = params.get("case");
      return {
        view: "runs",
        state: parseRunState(params.get("state")),
        batch: id(params.get("batch")),
        caseName: caseName && CASE_NAME.test(caseName) ? caseName : undefined,
      };
    }
  }
}

// Shortest decimal that reads back as the same number (zoom windows stay readable).
function formatNumber(value: number): string {
  return String(Number(value.toPrecision(12)));
}

// The query string of a view, starting with "?". Defaults are left out, so a plain view
// is a short link; parseView(formatView(v)) gives v back.
export function formatView(state: ViewState): string {
  const params = new URLSearchParams();
  params.set("view", state.view);
  const put = (key: string, value: string | number | undefined) => {
    if (value === undefined || value === "") return;
    params.set(key, typeof value === "number" ? formatNumber(value) : value);
  };
  const putWindow = (w: TimeWindow) => {
    put("from", w.from);
    put("to", w.to);
  };
  switch (state.view) {
    case "runs":
      put("state", state.state ? shortState(state.state) : undefined);
      put("batch", state.batch);
      put("case", state.caseName);
      break;
    case "run":
      put("id", state.id);
      put("ch", state.channels.join(","));
      putWindow(state);
      break;
    case "pair":
      put("batch", state.batch);
      if (state.group !== 0) put("group", state.group);
      put("response", state.response);
      put("gauge", state.gauge);
      put("fmax", state.fmax);
      if (state.specLog) put("slog", "1");
      putWindow(state);
      break;
    case "compare":
      put("runs", state.runs.join(","));
      put("pairs", state.pairs.join(","));
      put("ch", state.channels.join(","));
      put("response", state.response);
      if (state.group !== 0) put("group", state.group);
      if (state.norm !== "none") put("norm", state.norm);
      putWindow(state);
      break;
    case "submit":
      put("case", state.caseName);
      if (state.mode !== "pair") put("mode", state.mode);
      break;
    case "calibrations":
      put("state", state.state ? shortState(state.state) : undefined);
      break;
    case "calibration":
      put("id", state.id);
      putWindow(state);
      break;
  }
  // URLSearchParams writes "," as %2C; commas are safe in a query and easier to read.
  return `?${params.toString().replace(/%2C/g, ",")}`;
}
