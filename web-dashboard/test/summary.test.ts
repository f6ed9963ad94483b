import { describe, expect, it } from "vitest";
import { summaryNumber } from "../src/api";

// The typed decomposition summary over HTTP is protobuf's JSON mapping (runs.proto
// DecompositionSummary): NaN arrives as the string "NaN", an absent optional number (a ratio
// that means nothing) is left out. The pair page shows only finite numbers.
describe("numbers of the decomposition summary", () => {
  it("keeps finite numbers", () => {
    expect(summaryNumber(0.25)).toBe(0.25);
    expect(summaryNumber(0)).toBe(0);
    expect(summaryNumber(-1e-17)).toBe(-1e-17);
  });

  it("drops what the JSON mapping writes for NaN, infinities and absent fields", () => {
    expect(summaryNumber("NaN")).toBeUndefined();
    expect(summaryNumber("Infinity")).toBeUndefined();
    expect(summaryNumber(undefined)).toBeUndefined();
    expect(summaryNumber(null)).toBeUndefined();
    expect(summaryNumber(Number.NaN)).toBeUndefined();
  });
});
