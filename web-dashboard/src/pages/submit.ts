// Submit: a catalogue case (or any spec) as one run, a crest/trough pair or a four-phase
// set. The form edits the spec's main fields; the JSON editor below holds the whole spec
// (docs/cases.md) and is what is sent. The server validates; its message is shown at the
// input of the field it names.

import {
  ApiError,
  getCase,
  listCases,
  submitPair,
  submitRun,
  validateSpec,
  type CaseSummary,
  type SubmitResponse,
} from "../api";
import { h, notice } from "../dom";
import { errorField, inputFor } from "../fielderror";
import type { Navigator, Page } from "../page";
import type { SubmitView } from "../url";
import { uploadSection } from "./upload";

type Json = { [key: string]: unknown };

interface FieldDef {
  path: string; // spec field, e.g. "wave.focus_amplitude"
  label: string;
  unit?: string;
  kind: "number" | "text" | "select";
  options?: string[];
  waveTypes?: string[]; // shown only for these wave types
  modes?: SubmitView["mode"][]; // shown only in these modes
  help?: string;
}

const FIELDS: FieldDef[] = [
  { path: "name", label: "Case name", kind: "text", help: "1-64 of letters, digits, _ . -" },
  { path: "duration", label: "Duration", unit: "s", kind: "number" },
  { path: "output_rate_hz", label: "Output rate", unit: "Hz", kind: "number" },
  { path: "wave.hs", label: "Hs", unit: "m", kind: "number", waveTypes: ["focused"] },
  { path: "wave.tp", label: "Tp", unit: "s", kind: "number", waveTypes: ["focused"] },
  { path: "wave.focus_amplitude", label: "Focus amplitude A", unit: "m", kind: "number", waveTypes: ["focused"] },
  { path: "wave.focus_time", label: "Focus time t0", unit: "s", kind: "number", waveTypes: ["focused"] },
  { path: "wave.spreading_deg", label: "Spreading σθ", unit: "deg", kind: "number", waveTypes: ["focused"] },
  { path: "wave.height", label: "Height H", unit: "m", kind: "number", waveTypes: ["regular"] },
  { path: "wave.period", label: "Period T", unit: "s", kind: "number", waveTypes: ["regular"] },
  {
    path: "wave.generation",
    label: "Generation",
    kind: "select",
    options: ["", "flap", "flap2", "ideal"],
    waveTypes: ["focused", "regular"],
    help: "flap: first-order paddle (spurious free waves, as the basin ran); flap2: second-order correction; ideal: no paddle",
  },
  { path: "wave.phase_deg", label: "Phase ψ", unit: "deg", kind: "number", modes: ["single"] },
  {
    path: "floater",
    label: "Floater",
    kind: "select",
    options: ["", "tetrasub-1to40", "oc4-deepcwind-1to50"],
    help: "none: a wave-only run",
  },
];

function getPath(spec: Json, path: string): unknown {
  let v: unknown = spec;
  for (const key of path.split(".")) {
    if (v === null || typeof v !== "object") return undefined;
    v = (v as Json)[key];
  }
  return v;
}

function setPath(spec: Json, path: string, value: unknown): void {
  const keys = path.split(".");
  let v: Json = spec;
  for (const key of keys.slice(0, -1)) {
    if (v[key] === null || typeof v[key] !== "object") v[key] = {};
    v = v[key] as Json;
  }
  const last = keys[keys.length - 1]!;
  if (value === undefined) delete v[last];
  else v[last] = value;
}

const PHASES: { [mode in SubmitView["mode"]]: number[] } = { single: [], pair: [0, 180], four: [0, 90, 180, 270] };

export function submitPage(state: SubmitView, nav: Navigator): Page {
  const root = h("section", { class: "page page-submit", "aria-labelledby": "submit-title" });
  let view = { ...state };
  let spec: Json = {};

  const caseSelect = h("select", { id: "submit-case", name: "case" }, h("option", { value: "" }, "loading the catalogue…"));
  const modeSelect = h(
    "select",
    { id: "submit-mode", name: "mode" },
    h("option", { value: "pair", selected: view.mode === "pair" }, "crest/trough pair (ψ = 0°, 180°)"),
    h("option", { value: "four", selected: view.mode === "four" }, "four-phase set (ψ = 0°, 90°, 180°, 270°)"),
    h("option", { value: "single", selected: view.mode === "single" }, "single run"),
  );
  const labelInput = h("input", { id: "submit-label", name: "label", size: 24, placeholder: "default: the case name" });
  const freshBox = h("input", { id: "submit-fresh", name: "fresh", type: "checkbox" });
  const caseInfo = h("p", { class: "case-info" });

  const fieldBox = h("fieldset", { class: "spec-fields" }, h("legend", {}, "Spec"));
  const inputs = new Map<string, HTMLInputElement | HTMLSelectElement>();
  const errors = new Map<string, HTMLElement>();
  for (const f of FIELDS) {
    const id = `field-${f.path.replace(/\./g, "-")}`;
    const input =
      f.kind === "select"
        ? h("select", { id, name: f.path, "data-field": f.path }, ...f.options!.map((o) => h("option", { value: o }, o || (f.path === "floater" ? "none" : "default"))))
        : h("input", {
            id,
            name: f.path,
            "data-field": f.path,
            type: f.kind === "number" ? "number" : "text",
            step: f.kind === "number" ? "any" : undefined,
            size: f.kind === "number" ? 10 : 20,
          });
    const error = h("p", { class: "field-error", id: `${id}-error`, role: "alert", hidden: true });
    const help = f.help ? h("span", { class: "help", id: `${id}-help` }, f.help) : null;
    input.setAttribute("aria-describedby", [help ? `${id}-help` : "", `${id}-error`].filter(Boolean).join(" "));
    inputs.set(f.path, input);
    errors.set(f.path, error);
    fieldBox.append(
      h(
        "div",
        { class: "field", "data-for": f.path },
        h("label", { for: id }, f.label, f.unit ? ` [${f.unit}]` : ""),
        input,
        help,
        error,
      ),
    );
  }
  const jsonArea = h("textarea", {
    id: "submit-json",
    name: "spec",
    rows: 16,
    cols: 80,
    spellcheck: "false",
    "aria-describedby": "submit-json-error",
  });
  const jsonError = h("p", { class: "field-error", id: "submit-json-error", role: "alert", hidden: true });
  const result = h("div", { class: "messages", id: "submit-result", "aria-live": "polite" });
  const validateButton = h("button", { type: "button" }, "Validate");
  const submitButton = h("button", { type: "submit", class: "primary" }, "Submit");

  const form = h(
    "form",
    { class: "submit-form", "aria-labelledby": "submit-title", novalidate: true },
    h(
      "div",
      { class: "controls" },
      h("label", { for: "submit-case" }, "Catalogue case"),
      caseSelect,
      h("label", { for: "submit-mode" }, "Submit as"),
      modeSelect,
      h("label", { for: "submit-label" }, "Label"),
      labelInput,
      h("span", { class: "check" }, freshBox, h("label", { for: "submit-fresh" }, "run again even if stored")),
    ),
    caseInfo,
    fieldBox,
    h(
      "details",
      { class: "json-editor", open: true },
      h("summary", {}, h("label", { for: "submit-json" }, "Spec JSON (what is sent; docs/cases.md has every field)")),
      jsonArea,
      jsonError,
    ),
    h("p", { class: "actions" }, validateButton, submitButton),
    result,
  );
  root.append(h("h1", { id: "submit-title" }, "Submit"), form, uploadSection(nav));

  const clearErrors = () => {
    for (const [path, el] of errors) {
      el.hidden = true;
      el.textContent = "";
      inputs.get(path)!.removeAttribute("aria-invalid");
    }
    jsonError.hidden = true;
    jsonError.textContent = "";
    jsonArea.removeAttribute("aria-invalid");
  };

  const showFields = () => {
    const waveType = String(getPath(spec, "wave.type") ?? "");
    for (const f of FIELDS) {
      const box = fieldBox.querySelector<HTMLElement>(`[data-for="${f.path}"]`)!;
      const shown = (!f.waveTypes || f.waveTypes.includes(waveType)) && (!f.modes || f.modes.includes(view.mode));
      box.hidden = !shown;
      const input = inputs.get(f.path)!;
      const value = getPath(spec, f.path);
      if (f.path === "floater" && value !== undefined && typeof value !== "string") {
        // An inline floater: edited in the JSON only.
        if (!input.querySelector("option[value=custom]")) input.append(h("option", { value: "custom" }, "inline (in the JSON)"));
        input.value = "custom";
      } else if (document.activeElement !== input) {
        input.value = value === undefined || value === null ? "" : String(value);
      }
    }
  };

  const writeJson = () => {
    jsonArea.value = JSON.stringify(spec, null, 2);
  };

  for (const f of FIELDS) {
    const input = inputs.get(f.path)!;
    input.addEventListener(f.kind === "select" ? "change" : "input", () => {
      const text = input.value.trim();
      if (f.path === "floater" && text === "custom") return;
      let value: unknown;
      if (text === "") value = undefined;
      else if (f.kind === "number") value = Number(text);
      else value = text;
      setPath(spec, f.path, value);
      writeJson();
    });
  }
  jsonArea.addEventListener("input", () => {
    try {
      const parsed = JSON.parse(jsonArea.value) as unknown;
      if (parsed === null || typeof parsed !== "object" || Array.isArray(parsed)) throw new Error("the spec must be a JSON object");
      spec = parsed as Json;
      jsonError.hidden = true;
      jsonArea.removeAttribute("aria-invalid");
      showFields();
    } catch (e) {
      jsonError.textContent = `spec: ${(e as Error).message}`;
      jsonError.hidden = false;
      jsonArea.setAttribute("aria-invalid", "true");
    }
  });

  const showError = (e: unknown) => {
    if (!(e instanceof ApiError)) {
      result.replaceChildren(notice("error", String(e)));
      return;
    }
    const field = errorField(e.field, e.message);
    const shownFields = new Set([...inputs.keys()].filter((p) => !fieldBox.querySelector<HTMLElement>(`[data-for="${p}"]`)!.hidden));
    const target = field ? inputFor(field, shownFields) : undefined;
    if (target) {
      const el = errors.get(target)!;
      el.textContent = e.message;
      el.hidden = false;
      const input = inputs.get(target)!;
      input.setAttribute("aria-invalid", "true");
      input.focus();
    } else if (field) {
      jsonError.textContent = e.message;
      jsonError.hidden = false;
      jsonArea.setAttribute("aria-invalid", "true");
    }
    result.replaceChildren(notice("error", `${e.code}: ${e.message}`));
  };

  const specText = (): string | undefined => {
    try {
      const parsed = JSON.parse(jsonArea.value) as unknown;
      if (parsed === null || typeof parsed !== "object" || Array.isArray(parsed)) throw new Error("the spec must be a JSON object");
      return JSON.stringify(parsed);
    } catch (e) {
      jsonError.textContent = `spec: ${(e as Error).message}`;
      jsonError.hidden = false;
      jsonArea.setAttribute("aria-invalid", "true");
      jsonArea.focus();
      return undefined;
    }
  };

  const submitted = (r: SubmitResponse) => {
    const b = r.batch;
    const link =
      b.kind === "BATCH_KIND_SINGLE"
        ? h("a", { href: nav.href({ view: "run", id: r.runs[0]?.id, channels: [] }), "data-nav": true, id: "submitted-link" }, `open run ${r.runs[0]?.id ?? ""}`)
        : h("a", { href: nav.href({ view: "pair", batch: b.id, group: 0 }), "data-nav": true, id: "submitted-link" }, `open pair ${b.id}`);
    result.replaceChildren(
      h(
        "p",
        { class: "notice notice-info", role: "status" },
        `Submitted batch ${b.id} with ${r.runs.length} run${r.runs.length === 1 ? "" : "s"} (${r.runs.map((x) => x.id).join(", ")})`,
        r.reusedRuns ? `, ${r.reusedRuns} answered from stored results` : "",
        ". ",
        link,
        " · ",
        h("a", { href: nav.href({ view: "runs" }), "data-nav": true }, "all runs"),
      ),
    );
  };

  validateButton.addEventListener("click", () => {
    clearErrors();
    const text = specText();
    if (text === undefined) return;
    validateSpec(text)
      .then((v) => {
        const c = v.summary;
        const derived =
          c && c.waveType !== "still"
            ? `: ${c.waveType}, kp·A ${c.kpEtaPeak.toFixed(3)}, kp·h ${c.kpH.toFixed(3)}, Hs/Lp ${(c.steepness * 100).toFixed(2)} %`
            : "";
        result.replaceChildren(notice("info", `The spec is valid (${v.caseName || "unnamed"}${derived}).`));
      })
      .catch((e: unknown) => {
        if (e instanceof ApiError && e.status === 404 && e.code === "NOT_FOUND" && !e.field) {
          result.replaceChildren(notice("warning", "this server cannot validate without submitting; submit to check the spec"));
        } else {
          showError(e);
        }
      });
  });

  form.addEventListener("submit", (event) => {
    event.preventDefault();
    clearErrors();
    const text = specText();
    if (text === undefined) return;
    submitButton.disabled = true;
    const options = { fresh: freshBox.checked, label: labelInput.value.trim() };
    (view.mode === "single" ? submitRun(text, options) : submitPair(text, PHASES[view.mode], options))
      .then(submitted)
      .catch(showError)
      .finally(() => (submitButton.disabled = false));
  });

  modeSelect.addEventListener("change", () => {
    view = { ...view, mode: modeSelect.value as SubmitView["mode"] };
    nav.replace(view);
    showFields();
  });

  const loadCase = (name: string) => {
    clearErrors();
    result.replaceChildren();
    getCase(name)
      .then((c) => {
        // The catalogue's own fields: an edited duration or Tp brings its derived fields along.
        spec = JSON.parse(c.explicitSpecJson || c.specJson) as Json;
        const s = c.summary;
        caseInfo.textContent = `${s.name} (${s.family}): ${s.waveType}, Hs ${s.hsM} m, A ${s.etaPeakM} m, Tp ${s.tpS} s, σθ ${s.spreadingDeg}°, kp·A ${s.kpEtaPeak.toFixed(3)}, depth ${s.depthM} m`;
        writeJson();
        showFields();
      })
      .catch((e: Error) => result.replaceChildren(notice("error", `could not load case ${name}: ${e.message}`)));
  };

  caseSelect.addEventListener("change", () => {
    view = { ...view, caseName: caseSelect.value || undefined };
    nav.replace(view);
    if (caseSelect.value) loadCase(caseSelect.value);
  });

  listCases()
    .then((cases: CaseSummary[]) => {
      caseSelect.replaceChildren(
        h("option", { value: "" }, "choose a case"),
        ...cases.map((c) =>
          h(
            "option",
            { value: c.name, selected: c.name === view.caseName },
            `${c.name} — ${c.waveType}${c.waveType === "focused" ? `, A ${c.etaPeakM} m, Tp ${c.tpS} s${c.spreadingDeg ? `, σθ ${c.spreadingDeg}°` : ""}` : ""}${c.phaseDeg ? `, ψ ${c.phaseDeg}°` : ""}`,
          ),
        ),
      );
      const initial = view.caseName && cases.some((c) => c.name === view.caseName) ? view.caseName : cases[0]?.name;
      if (initial) {
        caseSelect.value = initial;
        loadCase(initial);
      }
    })
    .catch((e: Error) => {
      caseSelect.replaceChildren(h("option", { value: "" }, "catalogue unavailable"));
      result.replaceChildren(notice("warning", `the catalogue is not available (${e.message}); write the spec JSON by hand`));
      spec = { name: "my-case", wave: { type: "focused" } };
      writeJson();
      showFields();
    });

  showFields();
  return { element: root, destroy() {} };
}
