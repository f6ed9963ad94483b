// Merging a listed snapshot of runs or batches with the live events of /api/v1/events.
// The server sends no snapshot on the all-changes stream, so a page subscribes first,
// then lists, then applies the events: those that arrived before the list came back are
// held and applied only where they are newer than the listed record (the list may already
// include them, or be older than them).

import type { Batch, Run, RunState } from "./api";

export interface Record {
  id: string;
  state: RunState;
  progress: number;
  finishedAtUnixMs: string;
  // A run's stored version (docs/server.md, "Writes return the record"); batches have none.
  version?: string;
}

// Order of a record's life: queued < running (by progress) < final. Events of one record
// only move forward along it, so "newer" is "further along".
const STATE_RANK: { [S in RunState]: number } = {
  RUN_STATE_UNSPECIFIED: 0,
  RUN_STATE_QUEUED: 1,
  RUN_STATE_RUNNING: 2,
  RUN_STATE_SUCCEEDED: 3,
  RUN_STATE_FAILED: 3,
  RUN_STATE_CANCELLED: 3,
};

// Which of two records of one run or batch is the later. Runs carry their stored version,
// which orders them exactly (a retried run goes back from RUNNING to QUEUED, and its progress
// back to 0, with a larger version); without versions on both (batches, older servers) the
// order of a record's life below.
export function isNewer(candidate: Record, current: Record): boolean {
  const va = Number(candidate.version ?? 0);
  const vb = Number(current.version ?? 0);
  if (va > 0 && vb > 0) return va > vb;
  const a = STATE_RANK[candidate.state] ?? 0;
  const b = STATE_RANK[current.state] ?? 0;
  if (a !== b) return a > b;
  if (candidate.progress !== current.progress) return candidate.progress > current.progress;
  return Number(candidate.finishedAtUnixMs || 0) > Number(current.finishedAtUnixMs || 0);
}

export interface RunFilter {
  state?: RunState | undefined;
  batch?: string | undefined;
  caseName?: string | undefined;
}

export function runMatches(run: Run, filter: RunFilter): boolean {
  if (filter.state && run.state !== filter.state) return false;
  if (filter.batch && run.batchId !== filter.batch) return false;
  if (filter.caseName && run.caseName !== filter.caseName) return false;
  return true;
}

export interface BatchFilter {
  state?: RunState | undefined;
}

export function batchMatches(batch: Batch, filter: BatchFilter): boolean {
  return !filter.state || batch.state === filter.state;
}

// An event held until the list arrives: a record, or the ids a deletion removed.
type Held<T> = { record: T } | { deleted: string[] };

// The records a list shows, keyed by id, newest id first.
export class LiveCollection<T extends Record> {
  private readonly items = new Map<string, T>();
  private pending: Held<T>[] | undefined = [];

  constructor(private readonly matches: (item: T) => boolean) {}

  // Forget everything and hold events until the next snapshot (a (re)connection).
  reset(): void {
    this.items.clear();
    this.pending = [];
  }

  // The list came back: it replaces the items, then the held events are applied.
  setSnapshot(items: T[]): void {
    this.items.clear();
    for (const item of items) if (this.matches(item)) this.items.set(item.id, item);
    const held = this.pending ?? [];
    this.pending = undefined;
    for (const event of held) {
      if ("record" in event) this.apply(event.record);
      else this.remove(event.deleted);
    }
  }

  // One event. Returns whether the shown items changed.
  apply(event: T): boolean {
    if (this.pending) {
      this.pending.push({ record: event });
      return false;
    }
    // The server's rule (docs/server.md, Events): the later state is current, and the
    // event when the two are level.
    const current = this.items.get(event.id);
    if (current && isNewer(current, event)) return false;
    if (!this.matches(event)) {
      // It left the filter (e.g. it finished while the list shows RUNNING runs).
      return this.items.delete(event.id);
    }
    this.items.set(event.id, event);
    return true;
  }

  // A deletion (the server's "deleted" event): the records with these ids go. Held, like
  // records, until the list arrives (a list read before the deletion still has them).
  // Returns whether the shown items changed.
  remove(ids: string[]): boolean {
    if (this.pending) {
      this.pending.push({ deleted: [...ids] });
      return false;
    }
    let changed = false;
    for (const id of ids) changed = this.items.delete(id) || changed;
    return changed;
  }

  get snapshotTaken(): boolean {
    return this.pending === undefined;
  }

  get(id: string): T | undefined {
    return this.items.get(id);
  }

  // Newest (highest id) first; ids are decimal int64 strings.
  list(): T[] {
    return [...this.items.values()].sort((a, b) => compareIds(b.id, a.id));
  }
}

export function compareIds(a: string, b: string): number {
  if (a.length !== b.length) return a.length - b.length;
  return a < b ? -1 : a > b ? 1 : 0;
}
