// Client of the server's HTTP/JSON API (docs/server.md). Messages are protobuf's JSON
// mapping of basintwin.v1 (proto/basintwin/v1): lowerCamelCase names, int64 as strings,
// enums by name. Every call goes to the page's own origin: the server serves the
// dashboard and the API together, so nothing leaves it. A server with an access token gets
// it on every call (auth.ts); a refusal (401) tells the app to ask for it.

import { authHeaders, reportUnauthorized } from "./auth";

export type RunState =
  | "RUN_STATE_UNSPECIFIED"
  | "RUN_STATE_QUEUED"
  | "RUN_STATE_RUNNING"
  | "RUN_STATE_SUCCEEDED"
  | "RUN_STATE_FAILED"
  | "RUN_STATE_CANCELLED";

export type BatchKind =
  | "BATCH_KIND_UNSPECIFIED"
  | "BATCH_KIND_SINGLE"
  | "BATCH_KIND_PAIR"
  | "BATCH_KIND_FOUR_PHASE"
  | "BATCH_KIND_SWEEP";

export interface Run {
  id: string;
  batchId: string;
  groupIndex: number;
  caseName: string;
  phaseDeg: number;
  source: string;
  specJson: string;
  specHash: string;
  engineVersion: string;
  state: RunState;
  progress: number;
  error: string;
  createdAtUnixMs: string;
  startedAtUnixMs: string;
  finishedAtUnixMs: string;
  reusedFromRunId: string;
  // Times started (> 1 after a lost worker lease), the worker holding or last holding its
  // lease, the run backend's job id (a Slurm job id); docs/workers.md.
  attempts?: number;
  worker?: string;
  executorJob?: string;
  // The stored record's version (int64 as a decimal string): 1 when stored, 1 more with every
  // change; absent from a server before it (and when 0).
  version?: string;
}

export interface Batch {
  id: string;
  kind: BatchKind;
  label: string;
  phasesDeg: number[];
  groupCount: number;
  state: RunState;
  progress: number;
  createdAtUnixMs: string;
  finishedAtUnixMs: string;
  runIds: string[];
  requestJson: string;
}

export interface ChannelInfo {
  name: string;
  startTimeS: number;
  dtS: number;
  sampleCount: string;
  checksum: string;
}

export interface SeriesChunk {
  channel: string;
  startTimeS: number;
  dtS: number;
  firstIndex: string;
  values: number[];
  last: boolean;
  totalSamples: string;
}

export interface Decomposition {
  batchId: string;
  groupIndex: number;
  state: string;
  runIds: string[];
  phasesDeg: number[];
  analyzerVersion: string;
  // Deprecated (runs.proto): the same summary as JSON text; read `summary`.
  summaryJson?: string;
  // The server's summary of the parts (runs.proto DecompositionSummary).
  summary?: DecompositionSummary;
  parts: ChannelInfo[];
  finishedAtUnixMs: string;
  // Why a decomposition FAILED (newer servers); absent or empty otherwise.
  error?: string;
}

// Numbers of the summary: protobuf's JSON mapping writes NaN as the string "NaN", and
// leaves out optional numbers that are absent (a ratio that means nothing).
export type SummaryNumber = number | string | null | undefined;

export interface PartPeak {
  part: string; // "odd", "even", "even_sub", "even_super", "h0" .. "h3"
  valid: boolean; // false: every sample NaN, no peak
  peak: SummaryNumber;
  reference: SummaryNumber;
  valueAtPeak: SummaryNumber;
  timeS: SummaryNumber;
  ratioToOdd?: SummaryNumber; // absent when the ratio means nothing
  nanCount: string;
}

export interface ChannelSummary {
  channel: string;
  unit: string;
  complete: boolean;
  message: string;
  baseline: SummaryNumber;
  // Round-off beside the other channels of its unit (engine/analysis summarize): no ratios.
  negligible: boolean;
  parts: PartPeak[];
  freeSuperharmonicPacket?: {
    found: boolean;
    arrivalTimeS?: SummaryNumber;
    envelopePeak?: SummaryNumber;
    delayAfterGroupS?: SummaryNumber;
    groupTimeS: SummaryNumber;
  };
}

export interface DecompositionSummary {
  fourPhase: boolean;
  dtS: SummaryNumber;
  samples: string;
  startTimeS: SummaryNumber;
  filter?: {
    cutoffHz: SummaryNumber;
    transitionWidthHz: SummaryNumber;
    peakFrequencyHz: SummaryNumber;
    peakFrequencySource: string;
    kind: string;
  };
  channels: ChannelSummary[];
  skippedChannels: string[];
}

// A finite number of the summary, or undefined ("NaN", null, absent).
export function summaryNumber(v: SummaryNumber): number | undefined {
  return typeof v === "number" && Number.isFinite(v) ? v : undefined;
}

export interface CaseSummary {
  name: string;
  family: string;
  waveType: string;
  hsM: number;
  etaPeakM: number;
  tpS: number;
  phaseDeg: number;
  spreadingDeg: number;
  kpDeepRadPerM: number;
  kpFiniteRadPerM: number;
  kpEtaPeak: number;
  kpH: number;
  steepness: number;
  depthM: number;
  focusTimeS: number;
}

export interface GetCaseResponse {
  summary: CaseSummary;
  specJson: string;
  // The catalogue's own fields only: the schema derives the rest, so they follow an edit.
  explicitSpecJson?: string;
}

export interface Spectrum {
  channel: string;
  dfHz: number;
  f0Hz: number;
  amplitude: number[];
  window: string;
}

// Run b against run a (the reference) on one channel (basintwin.v1.ChannelComparison).
export interface Comparison {
  channel: string;
  nrmse: number; // rms(b - a) / rms(a) [-]
  correlation: number; // at zero lag [-]
  peakRatio: number; // max|b| / max|a| [-]
  lagS: number; // of the best cross-correlation [s]; > 0 when b is late
  samples: string;
  correlationAtLag?: number;
  startTimeS?: number;
  endTimeS?: number;
  peakA?: number;
  peakB?: number;
  rmsDiff?: number;
  unit?: string; // "m", "deg", "N", "N m"; absent when the name has no known unit
  // Round-off in both runs beside the other compared channels of its unit (the sway of a
  // unidirectional case): its ratios mean nothing and are not shown.
  negligible?: boolean;
}

export interface SubmitResponse {
  batch: Batch;
  runs: Run[];
  reusedRuns: number;
}

// A series as the dashboard plots it: uniformly sampled from startTimeS at dtS.
export interface Series {
  channel: string;
  startTimeS: number;
  dtS: number;
  values: number[];
}

// An error answer of the API: {"code": "INVALID_ARGUMENT", "message": "...", "field": "..."}.
export class ApiError extends Error {
  constructor(
    readonly status: number,
    readonly code: string,
    message: string,
    readonly field: string | undefined,
  ) {
    super(message);
    this.name = "ApiError";
  }
}

export const FINAL_STATES: ReadonlySet<RunState> = new Set<RunState>([
  "RUN_STATE_SUCCEEDED",
  "RUN_STATE_FAILED",
  "RUN_STATE_CANCELLED",
]);

export function isFinal(state: RunState): boolean {
  return FINAL_STATES.has(state);
}

async function errorOf(response: Response): Promise<ApiError> {
  const text = await response.text();
  try {
    const body = JSON.parse(text) as { code?: string; message?: string; field?: string };
    return new ApiError(
      response.status,
      body.code ?? `HTTP_${response.status}`,
      body.message ?? text,
      body.field || undefined,
    );
  } catch {
    return new ApiError(response.status, `HTTP_${response.status}`, text || response.statusText, undefined);
  }
}

async function request<T>(method: "GET" | "POST", path: string, body?: unknown): Promise<T> {
  const init: RequestInit = { method, headers: { Accept: "application/json", ...authHeaders() } };
  if (body !== undefined) {
    init.body = typeof body === "string" ? body : JSON.stringify(body);
    (init.headers as Record<string, string>)["Content-Type"] = "application/json";
  }
  let response: Response;
  try {
    response = await fetch(path, init);
  } catch (e) {
    throw new ApiError(0, "UNAVAILABLE", `the server did not answer ${method} ${path}: ${String(e)}`, undefined);
  }
  if (response.status === 401) reportUnauthorized();
  if (!response.ok) throw await errorOf(response);
  return (await response.json()) as T;
}

function query(params: Record<string, string | number | undefined>): string {
  const parts: string[] = [];
  for (const [key, value] of Object.entries(params)) {
    if (value === undefined || value === "") continue;
    parts.push(`${encodeURIComponent(key)}=${encodeURIComponent(String(value))}`);
  }
  return parts.length ? `?${parts.join("&")}` : "";
}

// One cheap authenticated call (a page of one run): does the server accept our token?
export async function checkAccess(): Promise<void> {
  await request<unknown>("GET", "/api/v1/runs?page_size=1");
}

export interface RunFilter {
  state?: string;
  batch?: string;
  caseName?: string;
}

// Pages of runs in id order until the last page or `limit` runs.
export async function listRuns(filter: RunFilter, limit = 5000): Promise<Run[]> {
  const out: Run[] = [];
  let token = "";
  do {
    const page = await request<{ runs: Run[]; nextPageToken: string }>(
      "GET",
      `/api/v1/runs${query({
        state: filter.state,
        batch: filter.batch,
        case: filter.caseName,
        page_size: 1000,
        page_token: token,
      })}`,
    );
    out.push(...page.runs);
    token = page.nextPageToken;
  } while (token && out.length < limit);
  return out;
}

// One page of a list, newest first, from the server's paging (order=newest_first with the
// page token of the previous page): the list never fetches more than it shows.
export interface Page<T> {
  items: T[];
  // Empty on the last (oldest) page.
  nextPageToken: string;
}

export async function listRunsPage(filter: RunFilter, pageSize: number, pageToken = ""): Promise<Page<Run>> {
  const page = await request<{ runs: Run[]; nextPageToken: string }>(
    "GET",
    `/api/v1/runs${query({
      state: filter.state,
      batch: filter.batch,
      case: filter.caseName,
      order: "newest_first",
      page_size: pageSize,
      page_token: pageToken,
    })}`,
  );
  return { items: page.runs, nextPageToken: page.nextPageToken };
}

export async function listBatchesPage(
  filter: { state?: string; kind?: string },
  pageSize: number,
  pageToken = "",
): Promise<Page<Batch>> {
  const page = await request<{ batches: Batch[]; nextPageToken: string }>(
    "GET",
    `/api/v1/batches${query({
      state: filter.state,
      kind: filter.kind,
      order: "newest_first",
      page_size: pageSize,
      page_token: pageToken,
    })}`,
  );
  return { items: page.batches, nextPageToken: page.nextPageToken };
}

export async function listBatches(filter: { state?: string; kind?: string }, limit = 5000): Promise<Batch[]> {
  const out: Batch[] = [];
  let token = "";
  do {
    const page = await request<{ batches: Batch[]; nextPageToken: string }>(
      "GET",
      `/api/v1/batches${query({ state: filter.state, kind: filter.kind, page_size: 1000, page_token: token })}`,
    );
    out.push(...page.batches);
    token = page.nextPageToken;
  } while (token && out.length < limit);
  return out;
}

export const getRun = (id: string) => request<Run>("GET", `/api/v1/runs/${encodeURIComponent(id)}`);
export const getBatch = (id: string) => request<Batch>("GET", `/api/v1/batches/${encodeURIComponent(id)}`);
export const cancelRun = (id: string) => request<Run>("POST", `/api/v1/runs/${encodeURIComponent(id)}:cancel`, "{}");
export const cancelBatch = (id: string) =>
  request<Batch>("POST", `/api/v1/batches/${encodeURIComponent(id)}:cancel`, "{}");

export async function listChannels(runId: string): Promise<ChannelInfo[]> {
  const r = await request<{ channels: ChannelInfo[] }>("GET", `/api/v1/runs/${encodeURIComponent(runId)}/channels`);
  return r.channels;
}

function seriesOf(chunks: SeriesChunk[]): Series[] {
  // The HTTP API sends one chunk per channel with all its samples; join any split anyway.
  const byName = new Map<string, Series>();
  for (const c of chunks) {
    const s = byName.get(c.channel);
    if (s) s.values.push(...c.values);
    else byName.set(c.channel, { channel: c.channel, startTimeS: c.startTimeS, dtS: c.dtS, values: [...c.values] });
  }
  return [...byName.values()];
}

export interface Window {
  from?: number;
  to?: number;
  decimation?: number;
}

export async function runSeries(runId: string, channels: string[], window: Window = {}): Promise<Series[]> {
  const r = await request<{ series: SeriesChunk[] }>(
    "GET",
    `/api/v1/runs/${encodeURIComponent(runId)}/series${query({
      channels: channels.join(","),
      from: window.from,
      to: window.to,
      decimation: window.decimation,
    })}`,
  );
  return seriesOf(r.series);
}

export const getDecomposition = (batchId: string, group: number) =>
  request<Decomposition>("GET", `/api/v1/batches/${encodeURIComponent(batchId)}/decomposition${query({ group })}`);

export async function decompositionSeries(
  batchId: string,
  group: number,
  channels: string[],
  window: Window = {},
): Promise<Series[]> {
  const r = await request<{ series: SeriesChunk[] }>(
    "GET",
    `/api/v1/batches/${encodeURIComponent(batchId)}/decomposition/series${query({
      group,
      channels: channels.join(","),
      from: window.from,
      to: window.to,
      decimation: window.decimation,
    })}`,
  );
  return seriesOf(r.series);
}

export async function decompositionSpectra(
  batchId: string,
  group: number,
  channels: string[],
  fmaxHz?: number,
): Promise<Spectrum[]> {
  const r = await request<{ spectra: Spectrum[] }>(
    "GET",
    `/api/v1/batches/${encodeURIComponent(batchId)}/decomposition/spectra${query({
      group,
      channels: channels.join(","),
      fmax: fmaxHz,
    })}`,
  );
  return r.spectra;
}

export async function runSpectra(runId: string, channels: string[], fmaxHz?: number): Promise<Spectrum[]> {
  const r = await request<{ spectra: Spectrum[] }>(
    "GET",
    `/api/v1/runs/${encodeURIComponent(runId)}/spectra${query({ channels: channels.join(","), fmax: fmaxHz })}`,
  );
  return r.spectra;
}

export async function compareRuns(a: string, b: string, channels: string[], window: Window = {}): Promise<Comparison[]> {
  const r = await request<{ comparisons: Comparison[] }>(
    "GET",
    `/api/v1/compare${query({ a, b, channels: channels.join(","), from: window.from, to: window.to })}`,
  );
  return r.comparisons;
}

// One part of decomposition b against the same part of a (CompareDecompositions): the
// metrics, and the two series and b - a on a's time base.
export interface PartComparison {
  part: string; // "surge.odd"
  channel: string; // "surge"
  kind: string; // "odd", "even", "even_sub", "even_super", "h0" .. "h3"
  comparison: Comparison;
  startTimeS: number;
  dtS: number;
  a: number[];
  b: number[];
  difference: number[];
}

export async function compareDecompositions(
  a: { batch: string; group: number },
  b: { batch: string; group: number },
  parts: string[],
  options: { series?: boolean; decimation?: number } = {},
): Promise<PartComparison[]> {
  const r = await request<{ parts: PartComparison[] }>(
    "GET",
    `/api/v1/compare/decompositions${query({
      a: a.batch,
      a_group: a.group,
      b: b.batch,
      b_group: b.group,
      parts: parts.join(","),
      series: options.series ? "true" : undefined,
      decimation: options.decimation,
    })}`,
  );
  return r.parts;
}

export async function listCases(): Promise<CaseSummary[]> {
  const r = await request<{ cases: CaseSummary[] }>("GET", "/api/v1/cases");
  return r.cases;
}

export const getCase = (name: string) => request<GetCaseResponse>("GET", `/api/v1/cases/${encodeURIComponent(name)}`);

export interface ValidateCaseResponse {
  canonicalSpecJson: string;
  caseName: string;
  summary?: CaseSummary;
}

export const validateSpec = (specJson: string) =>
  request<ValidateCaseResponse>("POST", "/api/v1/cases:validate", { specJson });

export const submitRun = (specJson: string, options: { fresh: boolean; label: string }) =>
  request<SubmitResponse>("POST", "/api/v1/runs", { specJson, fresh: options.fresh, label: options.label });

export interface UploadResponse {
  run: Run;
  batch: Batch;
}

export interface UploadTarget {
  caseName: string; // label of the measured case
  phaseDeg: number; // [deg], in [0, 360)
  batch?: string | undefined; // join this batch ...
  group?: number | undefined; // ... at this group
  kind?: "SINGLE" | "PAIR" | "FOUR_PHASE" | undefined; // else start a batch of this kind
}

// A measured record in the project's CSV format (time first, one column per channel).
export async function uploadCsv(target: UploadTarget, csv: Blob | string): Promise<UploadResponse> {
  const path = `/api/v1/uploads${query({
    case: target.caseName,
    phase: target.phaseDeg,
    batch: target.batch,
    group: target.batch ? target.group : undefined,
    kind: target.batch ? undefined : target.kind,
  })}`;
  let response: Response;
  try {
    response = await fetch(path, {
      method: "POST",
      headers: { "Content-Type": "text/csv", Accept: "application/json", ...authHeaders() },
      body: csv,
    });
  } catch (e) {
    throw new ApiError(0, "UNAVAILABLE", `the server did not answer POST ${path}: ${String(e)}`, undefined);
  }
  if (response.status === 401) reportUnauthorized();
  if (!response.ok) throw await errorOf(response);
  return (await response.json()) as UploadResponse;
}

export const submitPair = (specJson: string, phasesDeg: number[], options: { fresh: boolean; label: string }) =>
  request<SubmitResponse>("POST", "/api/v1/pairs", {
    baseSpecsJson: [specJson],
    phasesDeg,
    fresh: options.fresh,
    label: options.label,
  });

// --- Calibrations (docs/calibration.md, "The server job") ---------------------------------

export interface CalibrationProgress {
  stage: string; // "initial", "iterating", "done"; "" while queued
  iteration: number;
  maxIterations: number;
  cost: number;
  initialCost: number;
  gradientMaxNorm: number;
  stepNorm: number;
  trustRegionRadius: number;
  stepAccepted: boolean;
  engineRuns: string;
  engineRunsPerIteration: string;
  engineRunsPlanned: string;
  elapsedS: number;
  threads: number;
  termination: string;
}

export interface Calibration {
  id: string;
  name: string;
  label: string;
  state: RunState;
  error: string;
  attempts: number;
  baseFloater: string;
  calibratedFloater: string;
  progress?: CalibrationProgress;
  createdAtUnixMs: string;
  startedAtUnixMs: string;
  finishedAtUnixMs: string;
  specJson: string;
  // With details, once the fit ended with a result (JSON texts).
  resultJson: string;
  historyJson: string;
  floaterJson: string;
  curvesJson: string;
}

// The result value (the offline command's result.json).
export interface CalibrationParameter {
  path: string;
  tied: string[];
  initial: number;
  final: number;
  std_dev: number | null;
  lower: number;
  upper: number;
  scale: number;
  identifiable: boolean;
  at_bound: boolean;
}
export interface CalibrationTarget {
  name: string;
  type: string;
  residuals: number;
  cost_before: number;
  cost_after: number;
  rms_before: number;
  rms_after: number;
  measured?: number | null;
  before?: number | null;
  after?: number | null;
}
export interface CalibrationResult {
  initial_cost: number;
  final_cost: number;
  iterations: number;
  termination: string;
  message: string;
  parameters: CalibrationParameter[];
  not_identifiable: string[];
  warnings: string[];
  targets: CalibrationTarget[];
  engine_runs: number;
  threads: number;
  wall_seconds: number;
}
export interface CalibrationHistoryRow {
  iteration: number;
  cost: number;
  trust_region_radius: number;
  step_accepted: boolean;
  engine_runs: number;
  wall_s: number;
}
export interface CalibrationCurve {
  target: string;
  series: string;
  t0: number;
  dt: number;
  decimation: number;
  samples: number;
  measured: number[];
  before: number[];
  after: number[];
}

export async function listCalibrations(limit = 5000): Promise<Calibration[]> {
  const out: Calibration[] = [];
  let token = "";
  for (;;) {
    const page = await request<{ calibrations?: Calibration[]; nextPageToken?: string }>(
      "GET",
      `/api/v1/calibrations${query({ page_size: 1000, page_token: token })}`,
    );
    out.push(...(page.calibrations ?? []));
    token = page.nextPageToken ?? "";
    if (!token || out.length >= limit) return out;
  }
}
export const getCalibration = (id: string, details = false) =>
  request<Calibration>("GET", `/api/v1/calibrations/${encodeURIComponent(id)}${details ? "?details=true" : ""}`);
export const cancelCalibration = (id: string) =>
  request<Calibration>("POST", `/api/v1/calibrations/${encodeURIComponent(id)}:cancel`, "{}");
