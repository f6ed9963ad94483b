import { describe, expect, it } from "vitest";
import { errorField, inputFor, specFieldOf } from "../src/fielderror";

describe("which input an API error belongs to", () => {
  it("uses the error's field, without the request field that held the spec", () => {
    expect(errorField("wave.focus_amplitude", "anything")).toBe("wave.focus_amplitude");
    expect(specFieldOf("spec_json.wave.tp")).toBe("wave.tp");
    expect(specFieldOf("base_specs_json[0].wave.hs")).toBe("wave.hs");
    expect(specFieldOf("baseSpecsJson[2]: duration")).toBe("duration");
  });

  it("reads the field from the message when the body has none", () => {
    expect(
      errorField(undefined, "spec_json: wave.focus_amplitude = -0.2 is not allowed; the focus amplitude must be > 0"),
    ).toBe("wave.focus_amplitude");
    expect(errorField("", "base_specs_json[0]: floater.members[0].diameter = -0.3 is not allowed: ...")).toBe(
      "floater.members[0].diameter",
    );
    expect(errorField(undefined, "the queue is full: 10000 runs are QUEUED")).toBe("");
  });

  it("finds the nearest input for a nested field", () => {
    const inputs = new Set(["name", "wave.hs", "floater"]);
    expect(inputFor("wave.hs", inputs)).toBe("wave.hs");
    expect(inputFor("floater.members[0].diameter", inputs)).toBe("floater");
    expect(inputFor("gauges[3]", inputs)).toBeUndefined();
    expect(inputFor("wave.gamma", inputs)).toBeUndefined();
  });
});
