import { describe, expect, it } from "vitest";
import { formatDuration, formatPercent, formatValue, runDuration, tickLabels } from "../src/format";

describe("formats", () => {
  it("writes durations a reader takes in at a glance", () => {
    expect(formatDuration(850)).toBe("850 ms");
    expect(formatDuration(2400)).toBe("2.4 s");
    expect(formatDuration(185_000)).toBe("3 min 05 s");
    expect(formatDuration(3_720_000)).toBe("1 h 02 min");
    expect(formatDuration(-1)).toBe("");
  });

  it("measures a run from its start, or to now while it runs", () => {
    expect(runDuration({ createdAtUnixMs: "1000", startedAtUnixMs: "2000", finishedAtUnixMs: "4500" }, 9999)).toBe("2.5 s");
    expect(runDuration({ createdAtUnixMs: "1000", startedAtUnixMs: "0", finishedAtUnixMs: "0" }, 1500)).toBe("500 ms");
    expect(runDuration({ createdAtUnixMs: "0", finishedAtUnixMs: "0" }, 1500)).toBe("");
  });

  it("writes ratios and values", () => {
    expect(formatPercent(0.516)).toBe("51.6 %");
    expect(formatPercent(0.046)).toBe("4.60 %");
    expect(formatPercent(null)).toBe("—");
    expect(formatValue(0.0123456, "m")).toBe("0.01235 m");
    expect(formatValue(NaN)).toBe("—");
  });

  it("labels ticks with the decimals their spacing needs", () => {
    expect(tickLabels([-0.0025, 0, 0.0025], 0.0025)).toEqual(["-0.0025", "0", "0.0025"]);
    expect(tickLabels([-5, -2.5, 0, 2.5], 2.5)).toEqual(["-5.0", "-2.5", "0", "2.5"]);
    expect(tickLabels([0, 10, 20], 10)).toEqual(["0", "10", "20"]);
    // Float noise at zero reads "0", not "-0.000" or 1e-17.
    expect(tickLabels([-0.1, 1e-17, 0.1], 0.1)).toEqual(["-0.1", "0", "0.1"]);
    expect(tickLabels([-2e-14, 0, 2e-14], 1e-14)).toEqual(["-2e-14", "0", "2e-14"]);
    expect(tickLabels([0, 5e5, 1e6], 5e5)).toEqual(["0", "5.0e+5", "1.0e+6"]);
    expect(tickLabels([null, 0.5, null], 0.5)).toEqual(["", "0.5", ""]);
  });
});
