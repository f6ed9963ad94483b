// What every page is given and gives back.

import type { Chart } from "./charts";
import type { ViewState } from "./url";

export interface Navigator {
  // Show another view (a new history entry).
  go(state: ViewState): void;
  // Record a change of the current view in the URL without re-rendering (zoom, a
  // selection the page already shows), so a reload or a shared link restores it.
  replace(state: ViewState): void;
  // A link's href for a view.
  href(state: ViewState): string;
}

export interface Page {
  element: HTMLElement;
  // Stop streams and timers, destroy charts.
  destroy(): void;
}

// Charts and cleanups a page collects as it renders, released together.
export class Resources {
  private readonly cleanups: (() => void)[] = [];
  readonly charts: Chart[] = [];

  chart(c: Chart): Chart {
    this.charts.push(c);
    return c;
  }

  onDestroy(f: () => void): void {
    this.cleanups.push(f);
  }

  // Destroy the charts only (a page re-rendering its plots).
  clearCharts(): void {
    for (const c of this.charts.splice(0)) c.destroy();
  }

  destroy(): void {
    this.clearCharts();
    for (const f of this.cleanups.splice(0)) {
      try {
        f();
      } catch {
        // a cleanup must not stop the others
      }
    }
  }
}
