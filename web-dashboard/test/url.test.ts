import { describe, expect, it } from "vitest";
import { formatView, parseRunState, parseView, type ViewState } from "../src/url";

describe("view state in the URL", () => {
  const views: ViewState[] = [
    { view: "runs" },
    { view: "runs", state: "RUN_STATE_RUNNING", batch: "12", caseName: "F14[steepness_scale=1.5,tp_s=2.1]" },
    { view: "run", id: "7", channels: ["eta.WG9", "surge"], from: 25.5, to: 40.125 },
    { view: "run", id: "7", channels: [] },
    { view: "pair", batch: "3", group: 0, response: "pitch", gauge: "eta.WG3", fmax: 2.5, specLog: true, from: 20, to: 45 },
    { view: "pair", batch: "3", group: 2 },
    { view: "compare", runs: ["4", "9"], pairs: [], channels: ["surge"], group: 0, norm: "none" },
    { view: "compare", runs: [], pairs: ["3", "5", "7"], channels: [], response: "surge", group: 1, norm: "amplitude", from: 28, to: 38 },
    { view: "submit", caseName: "F11", mode: "pair" },
    { view: "submit", mode: "four" },
    { view: "calibrations" },
    { view: "calibrations", state: "RUN_STATE_SUCCEEDED" },
    { view: "calibration", id: "3" },
    { view: "calibration", id: "3", from: 2, to: 12.5 },
  ];

  it.each(views.map((v) => [formatView(v), v]))("reads back %s", (search, view) => {
    const parsed = parseView(search as string) as unknown as Record<string, unknown>;
    const expected = view as unknown as Record<string, unknown>;
    for (const [key, value] of Object.entries(expected)) expect(parsed[key], key).toEqual(value);
    // Nothing the view did not have appears (undefined keys are allowed).
    for (const [key, value] of Object.entries(parsed)) if (!(key in expected)) expect(value, key).toBeUndefined();
  });

  it("leaves defaults out of the link", () => {
    expect(formatView({ view: "pair", batch: "3", group: 0 })).toBe("?view=pair&batch=3");
    expect(formatView({ view: "submit", mode: "pair" })).toBe("?view=submit");
    expect(formatView({ view: "compare", runs: ["1", "2"], pairs: [], channels: [], group: 0, norm: "none" })).toBe(
      "?view=compare&runs=1,2",
    );
  });

  it("writes zoom windows as short decimals", () => {
    expect(formatView({ view: "run", id: "1", channels: [], from: 0.1 + 0.2, to: 30 })).toBe("?view=run&id=1&from=0.3&to=30");
  });

  it("drops values that are not allowed instead of failing", () => {
    expect(parseView("?view=run&id=abc&ch=surge,,<script>&from=x&to=5")).toEqual({
      view: "run",
      id: undefined,
      channels: ["surge"],
      from: undefined,
      to: 5,
    });
    // An empty or reversed window is no window.
    expect(parseView("?view=pair&batch=2&from=40&to=30")).toMatchObject({ from: undefined, to: undefined });
    expect(parseView("?view=pair&batch=2&group=-1&fmax=0")).toMatchObject({ group: 0, fmax: undefined });
    expect(parseView("?view=compare&pairs=3,x,3,0,5&norm=squared")).toMatchObject({ pairs: ["3", "5"], norm: "none" });
    // Groups per item: two groups of one batch overlaid; a bad group suffix is dropped.
    expect(parseView("?view=compare&pairs=4:0,4:2,4:2,7,4:x")).toMatchObject({ pairs: ["4:0", "4:2", "7"] });
    expect(parseView("?view=nonsense")).toEqual({ view: "runs", state: undefined, batch: undefined, caseName: undefined });
    expect(parseView("")).toMatchObject({ view: "runs" });
  });

  it("accepts run states the way the API does", () => {
    expect(parseRunState("succeeded")).toBe("RUN_STATE_SUCCEEDED");
    expect(parseRunState("RUN_STATE_FAILED")).toBe("RUN_STATE_FAILED");
    expect(parseRunState("done")).toBeUndefined();
    expect(parseRunState("UNSPECIFIED")).toBeUndefined();
  });
});
