// The sign-in form of a server with an access token: shown when the API refuses a call
// (HTTP 401). The token is checked against the server (a page of one run) before it is
// kept; it lives in this tab's sessionStorage only and never enters the URL.

import { ApiError, checkAccess } from "../api";
import { clearToken, setToken, token } from "../auth";
import { h, notice } from "../dom";
import type { Page } from "../page";

export function signInPage(onSignedIn: () => void): Page {
  const hadToken = token() !== null;
  const input = h("input", {
    id: "signin-token",
    type: "password",
    autocomplete: "current-password",
    required: true,
    "aria-describedby": "signin-help",
  });
  const problem = h("div", { id: "signin-problem" });
  const button = h("button", { type: "submit" }, "Sign in");
  const form = h(
    "form",
    { class: "signin", "aria-labelledby": "signin-title" },
    h("label", { for: "signin-token" }, "Access token"),
    input,
    button,
  );
  form.addEventListener("submit", (event) => {
    event.preventDefault();
    const value = input.value.trim();
    if (!value) return;
    button.disabled = true;
    setToken(value);
    checkAccess()
      .then(() => onSignedIn())
      .catch((e: unknown) => {
        clearToken();
        button.disabled = false;
        const refused = e instanceof ApiError && e.status === 401;
        problem.replaceChildren(
          notice("error", refused ? "The server refused this token: check it and try again." : `Sign-in failed: ${(e as Error).message}`),
        );
        input.select();
      });
  });
  const element = h(
    "section",
    { class: "page page-signin", "aria-labelledby": "signin-title" },
    h("h1", { id: "signin-title" }, "Sign in"),
    h(
      "p",
      { id: "signin-help" },
      "This server needs its access token (the first line of the file given to basintwin-server serve --auth-token-file). " +
        "It is kept for this browser tab only and sent as the Authorization: Bearer header; it never goes into a link.",
    ),
    ...(hadToken ? [notice("warning", "The server refused the token this tab had: sign in again.")] : []),
    form,
    problem,
  );
  queueMicrotask(() => input.focus());
  return { element, destroy() {} };
}
