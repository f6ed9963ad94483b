// The dashboard's entry: the URL is the state (url.ts); each view is a page module that
// builds its DOM, streams what it shows live and cleans up when the view changes.

import "./style.css";
import { clearToken, onUnauthorized, token } from "./auth";
import { clear, h } from "./dom";
import type { Navigator, Page } from "./page";
import { calibrationPage, calibrationsPage } from "./pages/calibrations";
import { comparePage } from "./pages/compare";
import { pairPage } from "./pages/pair";
import { runPage } from "./pages/run";
import { runsPage } from "./pages/runs";
import { signInPage } from "./pages/signin";
import { submitPage } from "./pages/submit";
import { formatView, parseView, type ViewState } from "./url";

const main = document.getElementById("main")!;
let current: Page | undefined;

const nav: Navigator = {
  go(state: ViewState) {
    history.pushState(null, "", formatView(state));
    render();
  },
  replace(state: ViewState) {
    history.replaceState(null, "", formatView(state));
  },
  href(state: ViewState) {
    return formatView(state);
  },
};

function pageFor(state: ViewState): Page {
  switch (state.view) {
    case "runs":
      return runsPage(state, nav);
    case "run":
      return runPage(state, nav);
    case "pair":
      return pairPage(state, nav);
    case "compare":
      return comparePage(state, nav);
    case "submit":
      return submitPage(state, nav);
    case "calibrations":
      return calibrationsPage(state, nav);
    case "calibration":
      return calibrationPage(state, nav);
  }
}

let signingIn = false;

// A "Sign out" button in the header while this tab keeps a token.
function showSignOut(): void {
  document.getElementById("signout")?.remove();
  if (token() === null) return;
  const button = h("button", { id: "signout", type: "button", class: "signout" }, "Sign out");
  button.addEventListener("click", () => {
    clearToken();
    render();
  });
  document.querySelector("header.top")!.append(button);
}

// The API refused a call (401): the view gives way to the sign-in form, and comes back
// (the same URL) once a token the server accepts is given.
onUnauthorized(() => {
  if (signingIn) return;
  signingIn = true;
  current?.destroy();
  clear(main);
  current = signInPage(() => {
    signingIn = false;
    render();
  });
  main.append(current.element);
});

function render(): void {
  signingIn = false;
  showSignOut();
  current?.destroy();
  clear(main);
  document.getElementById("live")!.textContent = "";
  const state = parseView(location.search);
  for (const link of document.querySelectorAll<HTMLAnchorElement>("nav a[data-view]")) {
    if (
      link.dataset.view === state.view ||
      (link.dataset.view === "runs" && ["run", "pair"].includes(state.view)) ||
      (link.dataset.view === "calibrations" && state.view === "calibration")
    ) {
      link.setAttribute("aria-current", "page");
    } else {
      link.removeAttribute("aria-current");
    }
  }
  current = pageFor(state);
  main.append(current.element);
}

// Links marked data-nav change the view without reloading the page; others (and
// modified clicks, to open a view in a new tab) behave as links do.
document.addEventListener("click", (event) => {
  const link = (event.target as Element | null)?.closest?.("a[data-nav]") as HTMLAnchorElement | null;
  if (!link || event.defaultPrevented || event.button !== 0) return;
  if (event.metaKey || event.ctrlKey || event.shiftKey || event.altKey) return;
  const url = new URL(link.href);
  if (url.origin !== location.origin) return;
  event.preventDefault();
  history.pushState(null, "", url.search || "?view=runs");
  render();
});

window.addEventListener("popstate", render);
render();
