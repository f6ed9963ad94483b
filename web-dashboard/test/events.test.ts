import { describe, expect, it } from "vitest";
import type { Run, RunState } from "../src/api";
import { LiveCollection, compareIds, isNewer, runMatches } from "../src/events";

function run(id: string, state: RunState, progress = 0, extra: Partial<Run> = {}): Run {
  return {
    id,
    batchId: "1",
    groupIndex: 0,
    caseName: "F11",
    phaseDeg: 0,
    source: "RUN_SOURCE_SIMULATED",
    specJson: "{}",
    specHash: "",
    engineVersion: "test",
    state,
    progress,
    error: "",
    createdAtUnixMs: "1000",
    startedAtUnixMs: "0",
    finishedAtUnixMs: "0",
    reusedFromRunId: "0",
    ...extra,
  };
}

describe("merging the list with live events", () => {
  it("orders a record's life: queued, running by progress, final", () => {
    expect(isNewer(run("1", "RUN_STATE_RUNNING", 0.1), run("1", "RUN_STATE_QUEUED"))).toBe(true);
    expect(isNewer(run("1", "RUN_STATE_RUNNING", 0.5), run("1", "RUN_STATE_RUNNING", 0.4))).toBe(true);
    expect(isNewer(run("1", "RUN_STATE_RUNNING", 0.4), run("1", "RUN_STATE_RUNNING", 0.5))).toBe(false);
    expect(isNewer(run("1", "RUN_STATE_SUCCEEDED", 1), run("1", "RUN_STATE_RUNNING", 0.99))).toBe(true);
    expect(isNewer(run("1", "RUN_STATE_RUNNING", 1), run("1", "RUN_STATE_SUCCEEDED", 1))).toBe(false);
    expect(isNewer(run("1", "RUN_STATE_QUEUED"), run("1", "RUN_STATE_QUEUED"))).toBe(false);
  });

  it("orders a run's records by their stored version where it has one", () => {
    // A retried run (an expired worker lease): RUNNING at 0.8, QUEUED again, RUNNING at 0.1;
    // the life-order rule alone would keep the first.
    const first = run("1", "RUN_STATE_RUNNING", 0.8, { version: "5" });
    const requeued = run("1", "RUN_STATE_QUEUED", 0, { version: "6" });
    const again = run("1", "RUN_STATE_RUNNING", 0.1, { version: "7" });
    expect(isNewer(requeued, first)).toBe(true);
    expect(isNewer(again, requeued)).toBe(true);
    expect(isNewer(first, again)).toBe(false);
    expect(isNewer(again, again)).toBe(false); // the same record
    const c = new LiveCollection<Run>(() => true);
    c.setSnapshot([first]);
    expect(c.apply(requeued)).toBe(true);
    expect(c.apply(again)).toBe(true);
    expect(c.apply(run("1", "RUN_STATE_RUNNING", 0.9, { version: "5" }))).toBe(false); // late
    expect(c.get("1")!.progress).toBe(0.1);
    // Versions well past 2^31 compare as numbers, not as text.
    expect(isNewer(run("1", "RUN_STATE_QUEUED", 0, { version: "10000000000" }),
                   run("1", "RUN_STATE_RUNNING", 0.5, { version: "9999999999" }))).toBe(true);
    // Without a version on both (an older server), the life order decides.
    expect(isNewer(run("1", "RUN_STATE_QUEUED", 0, { version: "9" }), run("1", "RUN_STATE_RUNNING", 0.5))).toBe(false);
  });

  it("holds events until the list arrives and applies only those newer than it", () => {
    const c = new LiveCollection<Run>(() => true);
    // Subscribed: events arrive before the list does.
    expect(c.apply(run("1", "RUN_STATE_RUNNING", 0.5))).toBe(false);
    expect(c.apply(run("2", "RUN_STATE_RUNNING", 0.2))).toBe(false);
    expect(c.apply(run("3", "RUN_STATE_QUEUED"))).toBe(false); // submitted after the list was read
    expect(c.list()).toEqual([]);
    // The list was read after run 1 finished and before run 2 moved on.
    c.setSnapshot([run("1", "RUN_STATE_SUCCEEDED", 1), run("2", "RUN_STATE_RUNNING", 0.1)]);
    expect(c.get("1")!.state).toBe("RUN_STATE_SUCCEEDED"); // the older event did not undo it
    expect(c.get("2")!.progress).toBe(0.2);
    expect(c.list().map((r) => r.id)).toEqual(["3", "2", "1"]); // newest first
    // Live from now on.
    expect(c.apply(run("2", "RUN_STATE_SUCCEEDED", 1, { finishedAtUnixMs: "5000" }))).toBe(true);
    // Level with the shown record: the event is current (the server's rule).
    expect(c.apply(run("2", "RUN_STATE_SUCCEEDED", 1, { finishedAtUnixMs: "5000", error: "x" }))).toBe(true);
    expect(c.get("2")!.error).toBe("x");
    // A late event of an earlier state never undoes a later one.
    expect(c.apply(run("2", "RUN_STATE_RUNNING", 0.9))).toBe(false);
    expect(c.get("2")!.state).toBe("RUN_STATE_SUCCEEDED");
  });

  it("removes deleted records, holding a deletion until the list arrives", () => {
    const c = new LiveCollection<Run>(() => true);
    expect(c.remove(["1"])).toBe(false); // held: the list may have been read before it
    c.setSnapshot([run("1", "RUN_STATE_SUCCEEDED", 1), run("2", "RUN_STATE_SUCCEEDED", 1)]);
    expect(c.list().map((r) => r.id)).toEqual(["2"]);
    expect(c.remove(["2", "7"])).toBe(true);
    expect(c.list()).toEqual([]);
    expect(c.remove(["7"])).toBe(false); // nothing shown changed
  });

  it("drops a record that leaves the filter and adds one that enters it", () => {
    const c = new LiveCollection<Run>((r) => runMatches(r, { state: "RUN_STATE_RUNNING" }));
    c.setSnapshot([run("1", "RUN_STATE_RUNNING", 0.3), run("2", "RUN_STATE_SUCCEEDED", 1)]);
    expect(c.list().map((r) => r.id)).toEqual(["1"]);
    expect(c.apply(run("1", "RUN_STATE_SUCCEEDED", 1))).toBe(true);
    expect(c.list()).toEqual([]);
    expect(c.apply(run("5", "RUN_STATE_RUNNING", 0.1))).toBe(true);
    expect(c.list().map((r) => r.id)).toEqual(["5"]);
  });

  it("filters by batch and case", () => {
    const r = run("1", "RUN_STATE_QUEUED", 0, { batchId: "4", caseName: "F14" });
    expect(runMatches(r, { batch: "4", caseName: "F14" })).toBe(true);
    expect(runMatches(r, { batch: "40" })).toBe(false);
    expect(runMatches(r, { caseName: "F14i" })).toBe(false);
  });

  it("starts over on a reconnection", () => {
    const c = new LiveCollection<Run>(() => true);
    c.setSnapshot([run("1", "RUN_STATE_RUNNING", 0.3)]);
    c.reset();
    expect(c.snapshotTaken).toBe(false);
    c.apply(run("1", "RUN_STATE_QUEUED")); // the server restarted and queued it again
    c.setSnapshot([run("1", "RUN_STATE_QUEUED")]);
    expect(c.get("1")!.state).toBe("RUN_STATE_QUEUED");
  });

  it("compares int64 ids as numbers", () => {
    expect(compareIds("9", "10")).toBeLessThan(0);
    expect(compareIds("9223372036854775807", "9223372036854775806")).toBeGreaterThan(0);
    expect(compareIds("12", "12")).toBe(0);
  });
});
