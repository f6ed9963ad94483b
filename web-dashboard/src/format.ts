// Text of the numbers a researcher reads: times of day, durations, ratios.

// Unix ms (an int64 string) as local "YYYY-MM-DD HH:MM:SS"; "" for 0 (not reached).
export function formatTime(unixMs: string | number): string {
  const ms = Number(unixMs);
  if (!Number.isFinite(ms) || ms <= 0) return "";
  const d = new Date(ms);
  const two = (n: number) => String(n).padStart(2, "0");
  return (
    `${d.getFullYear()}-${two(d.getMonth() + 1)}-${two(d.getDate())} ` +
    `${two(d.getHours())}:${two(d.getMinutes())}:${two(d.getSeconds())}`
  );
}

// A duration [ms] as "850 ms", "2.4 s", "3 min 05 s" or "1 h 02 min".
export function formatDuration(ms: number): string {
  if (!Number.isFinite(ms) || ms < 0) return "";
  if (ms < 1000) return `${Math.round(ms)} ms`;
  const s = ms / 1000;
  if (s < 60) return `${s.toFixed(1)} s`;
  const whole = Math.round(s);
  const h = Math.floor(whole / 3600);
  const m = Math.floor((whole % 3600) / 60);
  const sec = whole % 60;
  if (h > 0) return `${h} h ${String(m).padStart(2, "0")} min`;
  return `${m} min ${String(sec).padStart(2, "0")} s`;
}

// How long a record ran: start (or creation) to finish, or to `now` while it runs.
export function runDuration(
  record: { createdAtUnixMs: string; startedAtUnixMs?: string; finishedAtUnixMs: string },
  now: number,
): string {
  const start = Number(record.startedAtUnixMs || 0) || Number(record.createdAtUnixMs || 0);
  if (!start) return "";
  const end = Number(record.finishedAtUnixMs || 0) || now;
  return formatDuration(end - start);
}

// A ratio as a percentage with three significant digits: 0.516 -> "51.6 %".
export function formatPercent(ratio: number | null | undefined): string {
  if (ratio === null || ratio === undefined || !Number.isFinite(ratio)) return "—";
  const pct = ratio * 100;
  const digits = Math.abs(pct) >= 100 ? 0 : Math.abs(pct) >= 10 ? 1 : 2;
  return `${pct.toFixed(digits)} %`;
}

// A value with four significant digits (table cells).
export function formatValue(value: number | null | undefined, unit = ""): string {
  if (value === null || value === undefined || !Number.isFinite(value)) return "—";
  const text = Math.abs(value) >= 1e5 || (Math.abs(value) < 1e-3 && value !== 0) ? value.toExponential(3) : String(Number(value.toPrecision(4)));
  return unit ? `${text} ${unit}` : text;
}

export function formatPhase(deg: number): string {
  return `${Number(deg.toFixed(3))}°`;
}

// Axis tick labels with as many decimals as the tick spacing `incr` has (uPlot's default
// keeps three, so the ticks of a part of a few millimetres would all read "0.003"); very
// small or very large values in exponent form.
export function tickLabels(splits: (number | null)[], incr: number): string[] {
  // uPlot leaves a null where a tick gets no label.
  const label = (v: number | null, text: (v: number) => string) => (v == null ? "" : Math.abs(v) < incr / 1e6 ? "0" : text(v));
  const largest = Math.max(0, ...splits.map((v) => Math.abs(v ?? 0)));
  if (largest !== 0 && (largest < 1e-3 || largest >= 1e6)) {
    // Decimals of the spacing in units of the largest label's power of ten.
    const mantissa = String(Number((incr / 10 ** Math.floor(Math.log10(largest))).toPrecision(6)));
    const digits = mantissa.includes("e") ? 6 : Math.min(6, (mantissa.split(".")[1] ?? "").length);
    return splits.map((v) => label(v, (x) => x.toExponential(digits)));
  }
  const step = String(Number(incr.toPrecision(6)));
  const decimals = step.includes("e") ? 12 : Math.min(12, (step.split(".")[1] ?? "").length);
  return splits.map((v) => label(v, (x) => x.toFixed(decimals)));
}
