// The server's access token, when it has one (basintwin-server serve --auth-token-file).
// Kept in sessionStorage: for this browser tab only, gone when it closes; sent as the
// Authorization: Bearer header of every API call and the event stream; never put in a URL
// (where it would reach history, logs and shared links).

const KEY = "basintwin.token";

export function token(): string | null {
  try {
    return sessionStorage.getItem(KEY);
  } catch {
    return null; // storage disabled: no token
  }
}

export function setToken(value: string): void {
  sessionStorage.setItem(KEY, value.trim());
}

export function clearToken(): void {
  sessionStorage.removeItem(KEY);
}

// Headers to add to a request to /api/: the bearer token when one is kept.
export function authHeaders(): Record<string, string> {
  const t = token();
  return t ? { Authorization: `Bearer ${t}` } : {};
}

// Called once per refusal (HTTP 401): the app shows its sign-in form.
let unauthorized: (() => void) | undefined;

export function onUnauthorized(handler: () => void): void {
  unauthorized = handler;
}

export function reportUnauthorized(): void {
  unauthorized?.();
}
