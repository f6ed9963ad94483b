// What the channel names mean (docs/conventions.md) and how a pair page is laid out: the
// reference paper's figures of surge, pitch and line tension (Aliyar et al. 2024, e.g. the
// F11 and F14 response figures): row 1 the crest- and trough-focused elevation, row 2 the
// total response, then the odd, even subharmonic and even superharmonic parts.

export const PART_SUFFIXES = ["odd", "even", "even_sub", "even_super", "h0", "h1", "h2", "h3"] as const;
export type PartName = (typeof PART_SUFFIXES)[number];

// "surge.even_sub" -> {base: "surge", part: "even_sub"}; a plain channel has no part.
export function splitPart(channel: string): { base: string; part: PartName | undefined } {
  // Whole suffixes after a dot: "x.even_sub" does not end with ".even", so no two match.
  for (const part of PART_SUFFIXES) {
    if (channel.endsWith(`.${part}`)) return { base: channel.slice(0, -(part.length + 1)), part };
  }
  return { base: channel, part: undefined };
}

// Unit of a channel (or of one of its parts) [SI, degrees for angles].
export function unitOf(channel: string): string {
  const { base } = splitPart(channel);
  if (base.startsWith("eta.") || base === "paddle.stroke") return "m";
  if (base === "surge" || base === "sway" || base === "heave") return "m";
  if (base === "roll" || base === "pitch" || base === "yaw") return "deg";
  if (base.startsWith("tension.")) return "N";
  if (base === "force.Fx" || base === "force.Fy" || base === "force.Fz") return "N";
  if (base === "force.Mx" || base === "force.My" || base === "force.Mz") return "N m";
  return "";
}

// Short names for axis labels and table headers.
export const PART_SHORT: { [P in PartName]: string } = {
  odd: "odd",
  even: "even",
  even_sub: "even sub",
  even_super: "even super",
  h0: "h0",
  h1: "h1",
  h2: "h2",
  h3: "h3",
};

export const PART_TITLES: { [P in PartName]: string } = {
  odd: "odd",
  even: "even",
  even_sub: "even sub",
  even_super: "even super",
  h0: "h0 (mean and difference)",
  h1: "h1 (first harmonic)",
  h2: "h2 (second harmonic)",
  h3: "h3 (third harmonic)",
};

// Order in which responses are offered: the paper's (surge, pitch, a line tension), then
// the other motions, loads and gauges.
function responseRank(base: string): number {
  const order = ["surge", "pitch", "heave", "sway", "roll", "yaw"];
  const i = order.indexOf(base);
  if (i >= 0) return i;
  if (base.startsWith("tension.")) return 10;
  if (base.startsWith("force.")) return 20;
  if (base.startsWith("eta.")) return 30;
  return 40;
}

function naturalCompare(a: string, b: string): number {
  return a.localeCompare(b, "en", { numeric: true });
}

// Base channels that have an odd part, in the order the pair page offers them.
export function responsesOf(partNames: string[]): string[] {
  const bases = new Set<string>();
  for (const name of partNames) {
    const { base, part } = splitPart(name);
    if (part === "odd") bases.add(base);
  }
  return [...bases].sort((a, b) => responseRank(a) - responseRank(b) || naturalCompare(a, b));
}

export function gaugesOf(channelNames: string[]): string[] {
  return channelNames.filter((c) => c.startsWith("eta.")).sort(naturalCompare);
}

// The default response of a pair page: surge when decomposed, else the first offered.
export function defaultResponse(responses: string[]): string | undefined {
  return responses.includes("surge") ? "surge" : responses[0];
}

// WG9 is the paper's main probe (laterally away from the model); else the first gauge.
export function defaultGauge(gauges: string[]): string | undefined {
  return gauges.includes("eta.WG9") ? "eta.WG9" : gauges[0];
}

export type RowKind = "elevation" | "total" | "part";

export interface PairRow {
  kind: RowKind;
  // For "elevation" and "total": the members' channel; for "part": "<response>.<part>".
  channel: string;
  part?: PartName | undefined;
  title: string;
}

// Rows of the pair page, top to bottom. Four-phase sets add their h1..h3 rows after the
// paper's five.
export function pairRows(response: string, gauge: string | undefined, fourPhase: boolean): PairRow[] {
  const rows: PairRow[] = [];
  if (gauge) rows.push({ kind: "elevation", channel: gauge, title: `elevation ${gauge}` });
  rows.push({ kind: "total", channel: response, title: `${response} total` });
  const parts: PartName[] = ["odd", "even_sub", "even_super"];
  if (fourPhase) parts.push("h1", "h2", "h3");
  for (const part of parts) {
    rows.push({ kind: "part", channel: `${response}.${part}`, part, title: `${response} ${PART_TITLES[part]}` });
  }
  return rows;
}

// Steepness normalisation (paper section 10, docs/analysis.md): the odd (linear) parts
// and the total scale with the focus amplitude A, the even (second-order) parts with A^2.
// Returns the power of A a row is divided by.
export function amplitudePower(kind: RowKind, part: PartName | undefined): 1 | 2 {
  if (kind !== "part") return 1;
  return part === "even" || part === "even_sub" || part === "even_super" || part === "h0" || part === "h2" ? 2 : 1;
}

// The focus amplitude A [m] of a run's spec: wave.focus_amplitude for focused groups,
// half the height for regular waves; undefined for still water or a measured record
// whose metadata does not carry one.
export function focusAmplitude(specJson: string): number | undefined {
  let spec: unknown;
  try {
    spec = JSON.parse(specJson);
  } catch {
    return undefined;
  }
  const wave = (spec as { wave?: { focus_amplitude?: unknown; height?: unknown } } | null)?.wave;
  const a = wave?.focus_amplitude;
  if (typeof a === "number" && a > 0) return a;
  const h = wave?.height;
  if (typeof h === "number" && h > 0) return h / 2;
  const meta = spec as { focus_amplitude?: unknown } | null;
  if (typeof meta?.focus_amplitude === "number" && meta.focus_amplitude > 0) return meta.focus_amplitude;
  return undefined;
}

export function phaseLabel(deg: number): string {
  const d = Math.round(deg * 1000) / 1000;
  if (d === 0) return "crest (ψ = 0°)";
  if (d === 180) return "trough (ψ = 180°)";
  return `ψ = ${d}°`;
}
