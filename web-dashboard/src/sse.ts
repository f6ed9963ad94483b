// Server-sent events from /api/v1/events. The stream is read with fetch rather than
// EventSource so that a refused subscription shows the server's error (EventSource only
// says "error") and so that the parser below is a pure function the unit tests can drive.

import { authHeaders, reportUnauthorized } from "./auth";

export interface SseEvent {
  type: string; // "message" when the event names none
  data: string;
}

// Incremental parser of the text/event-stream format: feed it text as it arrives, in
// pieces cut anywhere; it returns the events completed by that piece.
export class SseParser {
  private buffer = "";
  private type = "";
  private data: string[] = [];

  push(text: string): SseEvent[] {
    this.buffer += text;
    const events: SseEvent[] = [];
    for (;;) {
      const match = /\r\n|\r|\n/.exec(this.buffer);
      if (!match) break;
      // A lone "\r" at the very end may be the first half of "\r\n": wait for more text.
      if (match[0] === "\r" && match.index === this.buffer.length - 1) break;
      const line = this.buffer.slice(0, match.index);
      this.buffer = this.buffer.slice(match.index + match[0].length);
      const event = this.line(line);
      if (event) events.push(event);
    }
    return events;
  }

  private line(line: string): SseEvent | undefined {
    if (line === "") {
      if (this.data.length === 0) {
        this.type = "";
        return undefined;
      }
      const event = { type: this.type || "message", data: this.data.join("\n") };
      this.type = "";
      this.data = [];
      return event;
    }
    if (line.startsWith(":")) return undefined; // a comment (keep-alive)
    const colon = line.indexOf(":");
    const field = colon < 0 ? line : line.slice(0, colon);
    let value = colon < 0 ? "" : line.slice(colon + 1);
    if (value.startsWith(" ")) value = value.slice(1);
    if (field === "event") this.type = value;
    else if (field === "data") this.data.push(value);
    // "id" and "retry" are not used by the server; other fields are ignored by the format.
    return undefined;
  }
}

export interface StreamHandlers {
  // Called once the server accepted the subscription (the 200 header arrived), on every
  // (re)connection: a page lists what it shows after this, then applies the events.
  onOpen(): void;
  onEvent(event: SseEvent): void;
  // The subscription failed or the stream ended; `retrying` says whether it reconnects.
  onProblem(message: string, retrying: boolean): void;
}

// One subscription, reconnected after a pause when the stream drops (a server restart).
// A refused subscription (HTTP 4xx) is not retried: the request itself is wrong.
export class EventStream {
  private controller: AbortController | undefined;
  private stopped = false;
  private timer: ReturnType<typeof setTimeout> | undefined;

  constructor(
    private readonly url: string,
    private readonly handlers: StreamHandlers,
    private readonly retryMs = 1500,
  ) {}

  start(): this {
    void this.connect();
    return this;
  }

  stop(): void {
    this.stopped = true;
    if (this.timer !== undefined) clearTimeout(this.timer);
    this.controller?.abort();
  }

  private retry(message: string): void {
    if (this.stopped) return;
    this.handlers.onProblem(message, true);
    this.timer = setTimeout(() => void this.connect(), this.retryMs);
  }

  private async connect(): Promise<void> {
    if (this.stopped) return;
    this.controller = new AbortController();
    let response: Response;
    try {
      response = await fetch(this.url, {
        headers: { Accept: "text/event-stream", ...authHeaders() },
        signal: this.controller.signal,
        cache: "no-store",
      });
    } catch (e) {
      if (!this.stopped) this.retry(`live updates lost (${String(e)}); reconnecting`);
      return;
    }
    if (!response.ok || !response.body) {
      let message = `${response.status} ${response.statusText}`;
      try {
        const body = (await response.json()) as { message?: string };
        if (body.message) message = body.message;
      } catch {
        // not JSON: keep the status line
      }
      if (response.status === 401) reportUnauthorized();
      if (response.status >= 400 && response.status < 500) {
        this.handlers.onProblem(`live updates refused: ${message}`, false);
      } else {
        this.retry(`live updates failed: ${message}; reconnecting`);
      }
      return;
    }
    this.handlers.onOpen();
    const parser = new SseParser();
    const reader = response.body.pipeThrough(new TextDecoderStream()).getReader();
    try {
      for (;;) {
        const { value, done } = await reader.read();
        if (done) break;
        for (const event of parser.push(value)) this.handlers.onEvent(event);
      }
    } catch (e) {
      if (this.stopped) return;
      this.retry(`live updates lost (${String(e)}); reconnecting`);
      return;
    }
    this.retry("live updates ended (the server closed the stream); reconnecting");
  }
}
