// Which input of the submit form an API validation error belongs to. The server names
// the offending spec field in the error body's "field" (e.g. "wave.focus_amplitude");
// older servers only in the message ("spec_json: wave.focus_amplitude = -0.2 is not
// allowed; ..."), so the message is read the same way when "field" is absent.

// Request fields that hold the spec itself: a field path under them is a spec field.
const SPEC_CONTAINERS = /^(?:spec_?json|specJson|base_?specs?_?json|baseSpecs?Json)(?:\[\d+\])?(?:[.:]\s*|$)/;

// A spec field path as the form names it: "wave.focus_amplitude", "gauges[2]".
export function specFieldOf(field: string): string {
  return field.trim().replace(SPEC_CONTAINERS, "");
}

// The field an error names: its "field", else the "path = value" at the start of the
// message (after the request field that held the spec). "" when it names none.
export function errorField(field: string | undefined, message: string): string {
  if (field && field.trim() !== "") return specFieldOf(field);
  const text = message.trim().replace(/^(?:spec_?json|base_?specs?_?json)(?:\[\d+\])?:\s*/, "");
  const match = /^([A-Za-z_][A-Za-z0-9_]*(?:\[\d+\])*(?:\.[A-Za-z_][A-Za-z0-9_]*(?:\[\d+\])*)*)\s*=/.exec(text);
  return match ? match[1]! : "";
}

// The form input for a field: the field itself, else its nearest enclosing field that has
// an input ("floater.members[0].diameter" -> "floater"), else undefined (the JSON editor).
export function inputFor(field: string, inputs: ReadonlySet<string>): string | undefined {
  let f = field;
  while (f !== "") {
    if (inputs.has(f)) return f;
    const cut = Math.max(f.lastIndexOf("."), f.lastIndexOf("["));
    if (cut <= 0) break;
    f = f.slice(0, cut);
  }
  return undefined;
}
