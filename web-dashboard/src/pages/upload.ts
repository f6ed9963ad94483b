// Upload a measured record (the basin's CSV: time first, one column per channel) as a run
// of its own or as one twin of a pair: the server pairs and decomposes it like a
// simulation, so the pair page and compare show experiment against simulation. The
// server's messages appear at the input of the field they name.

import { ApiError, uploadCsv, type UploadResponse, type UploadTarget } from "../api";
import { h, notice } from "../dom";
import type { Navigator } from "../page";

// The request field an upload error names -> the id of its input.
const FIELD_INPUTS: { [field: string]: string } = {
  body: "upload-file",
  case_name: "upload-case",
  case: "upload-case",
  phase_deg: "upload-phase",
  phase: "upload-phase",
  batch_id: "upload-batch",
  batch: "upload-batch",
  group_index: "upload-group",
  group: "upload-group",
  new_batch_kind: "upload-into",
  kind: "upload-into",
};

export function uploadSection(nav: Navigator): HTMLElement {
  const file = h("input", { id: "upload-file", name: "file", type: "file", accept: ".csv,text/csv" });
  const caseInput = h("input", { id: "upload-case", name: "case", size: 24, placeholder: "e.g. F11-basin-run-42" });
  const phase = h("input", { id: "upload-phase", name: "phase", type: "number", step: "any", size: 6, value: 0 });
  const into = h(
    "select",
    { id: "upload-into", name: "into" },
    h("option", { value: "PAIR" }, "a new pair (this is one twin)"),
    h("option", { value: "FOUR_PHASE" }, "a new four-phase set"),
    h("option", { value: "SINGLE" }, "a single run"),
    h("option", { value: "join" }, "an existing batch"),
  );
  const batch = h("input", { id: "upload-batch", name: "batch", inputmode: "numeric", size: 6 });
  const group = h("input", { id: "upload-group", name: "group", type: "number", min: 0, step: 1, size: 3, value: 0 });
  const joinBox = h(
    "span",
    { class: "join", hidden: true },
    h("label", { for: "upload-batch" }, "Batch"),
    batch,
    h("label", { for: "upload-group" }, "Group"),
    group,
  );
  into.addEventListener("change", () => (joinBox.hidden = into.value !== "join"));
  const result = h("div", { class: "messages", id: "upload-result", "aria-live": "polite" });
  const button = h("button", { type: "submit" }, "Upload");

  const inputs = [file, caseInput, phase, into, batch, group];
  const errors = new Map<HTMLElement, HTMLElement>();
  const fields = inputs.map((input) => {
    const error = h("p", { class: "field-error", id: `${input.id}-error`, role: "alert", hidden: true });
    input.setAttribute("aria-describedby", error.id);
    errors.set(input, error);
    return error;
  });

  const clearErrors = () => {
    for (const [input, error] of errors) {
      error.hidden = true;
      error.textContent = "";
      input.removeAttribute("aria-invalid");
    }
  };

  const showError = (e: unknown) => {
    if (!(e instanceof ApiError)) {
      result.replaceChildren(notice("error", String(e)));
      return;
    }
    const id = e.field ? FIELD_INPUTS[e.field] : undefined;
    const input = id ? inputs.find((i) => i.id === id) : undefined;
    if (input) {
      const error = errors.get(input)!;
      error.textContent = e.message;
      error.hidden = false;
      input.setAttribute("aria-invalid", "true");
      input.focus();
    }
    result.replaceChildren(notice("error", `${e.code}: ${e.message}`));
  };

  const uploaded = (r: UploadResponse) => {
    const b = r.batch;
    const kind = b.kind === "BATCH_KIND_SINGLE" ? "" : `; batch ${b.id} has ${b.runIds.length} of ${b.phasesDeg.length} twins`;
    result.replaceChildren(
      h(
        "p",
        { class: "notice notice-info", role: "status" },
        `Uploaded run ${r.run.id} (${r.run.caseName}, ψ = ${r.run.phaseDeg}°) into batch ${b.id}${kind}. `,
        h("a", { href: nav.href({ view: "run", id: r.run.id, channels: [] }), "data-nav": true, id: "uploaded-run" }, `open run ${r.run.id}`),
        b.kind === "BATCH_KIND_SINGLE"
          ? null
          : h(
              "span",
              {},
              " · ",
              h("a", { href: nav.href({ view: "pair", batch: b.id, group: r.run.groupIndex }), "data-nav": true, id: "uploaded-pair" }, `open pair ${b.id}`),
            ),
      ),
    );
    // The next twin most likely joins this batch.
    if (b.kind !== "BATCH_KIND_SINGLE" && b.runIds.length < b.phasesDeg.length) {
      into.value = "join";
      joinBox.hidden = false;
      batch.value = b.id;
      group.value = String(r.run.groupIndex);
      const next = b.phasesDeg.find((p) => Math.abs(p - r.run.phaseDeg) > 1e-9 && p > r.run.phaseDeg) ?? b.phasesDeg[0];
      phase.value = String(next);
      file.value = "";
    }
  };

  const form = h(
    "form",
    {
      class: "upload-form",
      "aria-labelledby": "upload-title",
      novalidate: true,
      onsubmit: (event: Event) => {
        event.preventDefault();
        clearErrors();
        result.replaceChildren();
        const chosen = file.files?.[0];
        if (!chosen) {
          showError(new ApiError(0, "INVALID_ARGUMENT", "file: choose the CSV of a measured record", "body"));
          return;
        }
        const target: UploadTarget = {
          caseName: caseInput.value.trim(),
          phaseDeg: Number(phase.value),
          ...(into.value === "join"
            ? { batch: batch.value.trim(), group: Number(group.value) || 0 }
            : { kind: into.value as UploadTarget["kind"] }),
        };
        button.disabled = true;
        uploadCsv(target, chosen)
          .then(uploaded)
          .catch(showError)
          .finally(() => (button.disabled = false));
      },
    },
    h(
      "div",
      { class: "upload-fields" },
      h("div", { class: "field" }, h("label", { for: "upload-file" }, "CSV file (time [s] first, one column per channel)"), file, fields[0]),
      h("div", { class: "field" }, h("label", { for: "upload-case" }, "Case label"), caseInput, fields[1]),
      h("div", { class: "field" }, h("label", { for: "upload-phase" }, "Phase ψ [deg]"), phase, fields[2]),
      h("div", { class: "field" }, h("label", { for: "upload-into" }, "Into"), into, fields[3], joinBox, fields[4], fields[5]),
    ),
    h("p", { class: "actions" }, button),
    result,
  );
  return h(
    "section",
    { class: "upload", "aria-labelledby": "upload-title" },
    h("h2", { id: "upload-title" }, "Upload a measured record"),
    h(
      "p",
      { class: "help" },
      "A basin record pairs and decomposes like a simulation: upload the crest twin into a new pair, then the trough twin into that batch; then compare it with the simulated pair.",
    ),
    form,
  );
}
