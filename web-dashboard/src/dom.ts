// A few helpers to build the DOM without a framework.

type Child = Node | string | number | null | undefined | false;
type Attrs = { [name: string]: string | number | boolean | EventListener | undefined | null };

// h("a", {href: "?view=runs", class: "nav"}, "Runs"): attributes named "on..." are event
// listeners, booleans set or drop the attribute, everything else is a string attribute.
export function h<K extends keyof HTMLElementTagNameMap>(
  tag: K,
  attrs: Attrs = {},
  ...children: Child[]
): HTMLElementTagNameMap[K] {
  const el = document.createElement(tag);
  for (const [name, value] of Object.entries(attrs)) {
    if (value === undefined || value === null || value === false) continue;
    if (name.startsWith("on") && typeof value === "function") {
      el.addEventListener(name.slice(2), value);
    } else if (value === true) {
      el.setAttribute(name, "");
    } else {
      el.setAttribute(name, String(value));
    }
  }
  append(el, ...children);
  return el;
}

export function append(el: Element, ...children: Child[]): void {
  for (const child of children) {
    if (child === null || child === undefined || child === false) continue;
    el.append(typeof child === "number" ? String(child) : child);
  }
}

export function clear(el: Element): void {
  while (el.firstChild) el.removeChild(el.firstChild);
}

// A record's facts as label/value pairs that wrap along the line.
export function facts(items: [string, ...Child[]][]): HTMLElement {
  return h("dl", { class: "facts" }, ...items.map(([label, ...value]) => h("div", { class: "fact" }, h("dt", {}, label), h("dd", {}, ...value))));
}

// A message box: role "alert" for errors so screen readers announce them.
export function notice(kind: "error" | "info" | "warning", text: string): HTMLElement {
  return h("p", { class: `notice notice-${kind}`, role: kind === "error" ? "alert" : "status" }, text);
}

export function download(name: string, blob: Blob): void {
  const url = URL.createObjectURL(blob);
  const a = h("a", { href: url, download: name });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10_000);
}

let nextId = 0;
export function uniqueId(prefix: string): string {
  nextId += 1;
  return `${prefix}-${nextId}`;
}
