import { describe, expect, it } from "vitest";
import { SseParser } from "../src/sse";

describe("the text/event-stream parser", () => {
  it("reads the server's events", () => {
    const p = new SseParser();
    expect(p.push('event: run\ndata: {"id":"1"}\n\nevent: batch\ndata: {"id":"2"}\n\n')).toEqual([
      { type: "run", data: '{"id":"1"}' },
      { type: "batch", data: '{"id":"2"}' },
    ]);
  });

  it("joins pieces cut anywhere, including between CR and LF", () => {
    const text = 'event: run\r\ndata: {"a":1}\r\n\r\n: keep-alive\r\n\r\ndata: x\r\ndata:y\r\n\r\n';
    for (let cut = 0; cut <= text.length; ++cut) {
      const p = new SseParser();
      const events = [...p.push(text.slice(0, cut)), ...p.push(text.slice(cut))];
      expect(events, `cut at ${cut}`).toEqual([
        { type: "run", data: '{"a":1}' },
        { type: "message", data: "x\ny" },
      ]);
    }
  });

  it("ignores comments, unknown fields and blank lines without data", () => {
    const p = new SseParser();
    expect(p.push(":hello\n\nid: 4\nretry: 10\nevent: run\n\nevent: batch\ndata\n\n")).toEqual([{ type: "batch", data: "" }]);
  });

  it("completes no event before its blank line", () => {
    const p = new SseParser();
    expect(p.push("event: run\ndata: 1\n")).toEqual([]);
    expect(p.push("\n")).toEqual([{ type: "run", data: "1" }]);
  });
});
