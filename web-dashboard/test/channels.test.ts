import { describe, expect, it } from "vitest";
import {
  amplitudePower,
  defaultGauge,
  defaultResponse,
  focusAmplitude,
  gaugesOf,
  pairRows,
  responsesOf,
  splitPart,
  unitOf,
} from "../src/channels";

describe("channel names and the pair layout", () => {
  it("splits parts off channel names", () => {
    expect(splitPart("surge.even_sub")).toEqual({ base: "surge", part: "even_sub" });
    expect(splitPart("surge.even")).toEqual({ base: "surge", part: "even" });
    expect(splitPart("tension.ML1.odd")).toEqual({ base: "tension.ML1", part: "odd" });
    expect(splitPart("eta.WG9")).toEqual({ base: "eta.WG9", part: undefined });
  });

  it("knows the units of docs/conventions.md", () => {
    expect(unitOf("eta.WG11.odd")).toBe("m");
    expect(unitOf("pitch.even_super")).toBe("deg");
    expect(unitOf("tension.ML3")).toBe("N");
    expect(unitOf("force.My")).toBe("N m");
    expect(unitOf("force.Fz")).toBe("N");
  });

  it("offers the paper's responses first", () => {
    const parts = ["eta.WG9", "eta.WG10", "tension.ML3", "tension.ML1", "pitch", "surge", "heave", "force.Fx"].flatMap((c) =>
      ["odd", "even", "even_sub", "even_super"].map((p) => `${c}.${p}`),
    );
    expect(responsesOf(parts)).toEqual(["surge", "pitch", "heave", "tension.ML1", "tension.ML3", "force.Fx", "eta.WG9", "eta.WG10"]);
    expect(defaultResponse(responsesOf(parts))).toBe("surge");
    expect(defaultResponse(["eta.WG1"])).toBe("eta.WG1");
    expect(gaugesOf(["surge", "eta.WG10", "eta.WG9", "eta.WG1"])).toEqual(["eta.WG1", "eta.WG9", "eta.WG10"]);
    expect(defaultGauge(["eta.WG1", "eta.WG9"])).toBe("eta.WG9");
    expect(defaultGauge(["eta.WG1"])).toBe("eta.WG1");
  });

  it("lays a pair out as the paper's figure: elevation, total, odd, even sub, even super", () => {
    expect(pairRows("pitch", "eta.WG9", false).map((r) => [r.kind, r.channel])).toEqual([
      ["elevation", "eta.WG9"],
      ["total", "pitch"],
      ["part", "pitch.odd"],
      ["part", "pitch.even_sub"],
      ["part", "pitch.even_super"],
    ]);
    expect(pairRows("surge", undefined, true).map((r) => r.channel)).toEqual([
      "surge",
      "surge.odd",
      "surge.even_sub",
      "surge.even_super",
      "surge.h1",
      "surge.h2",
      "surge.h3",
    ]);
  });

  it("scales odd parts by A and even parts by A^2", () => {
    expect(amplitudePower("total", undefined)).toBe(1);
    expect(amplitudePower("elevation", undefined)).toBe(1);
    expect(amplitudePower("part", "odd")).toBe(1);
    expect(amplitudePower("part", "h3")).toBe(1);
    expect(amplitudePower("part", "even_sub")).toBe(2);
    expect(amplitudePower("part", "even_super")).toBe(2);
    expect(amplitudePower("part", "h2")).toBe(2);
  });

  it("reads the focus amplitude from a spec", () => {
    expect(focusAmplitude('{"name":"F11","wave":{"type":"focused","focus_amplitude":0.196}}')).toBe(0.196);
    expect(focusAmplitude('{"wave":{"type":"regular","height":0.218,"period":2.245}}')).toBe(0.109);
    expect(focusAmplitude('{"wave":{"type":"still"}}')).toBeUndefined();
    expect(focusAmplitude("not json")).toBeUndefined();
  });
});
