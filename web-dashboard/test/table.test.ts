import { describe, expect, it } from "vitest";
import { fileName, joinSeries, joinTables, toCsv } from "../src/table";

const series = (channel: string, startTimeS: number, dtS: number, values: number[]) => ({ channel, startTimeS, dtS, values });

describe("aligned tables and their CSV", () => {
  it("zips series on one grid", () => {
    const t = joinSeries([
      { label: "a", series: series("a", 0, 0.5, [1, 2, 3]) },
      { label: "b", series: series("b", 0, 0.5, [4, 5, NaN]), scale: 2 },
    ]);
    expect(t.time).toEqual([0, 0.5, 1]);
    expect(t.columns).toEqual([
      { label: "a", values: [1, 2, 3] },
      { label: "b", values: [8, 10, null] }, // NaN has no sample: an empty cell, never "NaN"
    ]);
  });

  it("places series that start later or sample differently on the union of times", () => {
    // A part trimmed to the members' common span starts later than the member.
    const t = joinSeries([
      { label: "member", series: series("m", 0, 0.005, [0, 1, 2, 3, 4]) },
      { label: "part", series: series("p", 0.01, 0.005, [20, 30]) },
      { label: "slow", series: series("s", 0, 0.01, [7, 8, 9]) },
    ]);
    expect(t.time).toHaveLength(5);
    t.time.forEach((v, i) => expect(v).toBeCloseTo(i * 0.005, 12));
    expect(t.columns[0]!.values).toEqual([0, 1, 2, 3, 4]);
    expect(t.columns[1]!.values).toEqual([null, null, 20, 30, null]);
    expect(t.columns[2]!.values).toEqual([7, null, 8, null, 9]);
  });

  it("writes the project's CSV layout, only inside a window when given", () => {
    const t = joinSeries([
      { label: "surge", series: series("surge", 1, 1, [0.25, -0.5, 1e-7]) },
      { label: 'odd, "quoted"', series: series("x", 1, 1, [1, 2, 3]) },
    ]);
    expect(toCsv(t)).toBe('time,surge,"odd, ""quoted"""\n1,0.25,1\n2,-0.5,2\n3,1e-7,3\n');
    expect(toCsv(t, { from: 1.5, to: 3 })).toBe('time,surge,"odd, ""quoted"""\n2,-0.5,2\n3,1e-7,3\n');
    // A spectrum's x column says what it is.
    expect(toCsv(t, {}, "frequency [Hz]").split("\n")[0]).toBe('frequency [Hz],surge,"odd, ""quoted"""');
  });

  it("keeps every float64 exactly", () => {
    const values = [0.1 + 0.2, Math.PI, -1 / 3, 123456789.123456789, 5e-324];
    const csv = toCsv(joinSeries([{ label: "v", series: series("v", 0, 1, values) }]));
    const read = csv
      .trim()
      .split("\n")
      .slice(1)
      .map((line) => Number(line.split(",")[1]));
    expect(read).toEqual(values);
  });

  it("joins several charts' tables, naming repeated labels by chart", () => {
    const a = joinSeries([{ label: "x", series: series("x", 0, 1, [1, 2]) }]);
    const b = joinSeries([{ label: "x", series: series("x", 1, 1, [3, 4]) }]);
    const t = joinTables([
      { title: "odd", table: a },
      { title: "even", table: b },
    ]);
    expect(t.time).toEqual([0, 1, 2]);
    expect(t.columns).toEqual([
      { label: "odd: x", values: [1, 2, null] },
      { label: "even: x", values: [null, 3, 4] },
    ]);
  });

  it("makes safe file names", () => {
    expect(fileName("batch3", "F14[steepness_scale=1.5]", "surge.odd")).toBe("batch3_F14-steepness_scale-1.5-_surge.odd");
  });
});
