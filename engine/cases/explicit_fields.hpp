// Which fields of a case a writer fixed and which the schema derives, and edits (sweep
// values, overrides) that let the derived fields follow them (docs/cases.md, "Derived
// fields and edits").
//
// The schema fills in a field a case leaves out from the case's other fields: the component
// band from Tp, the component count from the band and the duration, the number of
// directions from the spreading, the focus time from the duration, the focus point and the
// recorded gauges from the basin. A canonical spec writes every field out, so a spec taken
// from the catalogue (or from a stored run) cannot say which of its fields were given and
// which were filled in. The rule here: a derived field that holds exactly the value the
// schema derives for the document is taken as derived, any other value as fixed by the
// writer. An edit of such a document starts from its fixed fields only, so that what was
// derived is derived again from the edited values.
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "engine/cases/case_parser.hpp"
#include "engine/cases/catalog.hpp"

namespace basintwin::cases {

// A field the schema derives when a case leaves it out, and the fields it follows.
struct DerivedField {
  std::string field;                 // dotted path, e.g. "wave.n_frequencies"
  std::vector<std::string> follows;  // e.g. {"wave.f_min_hz", "wave.f_max_hz", "duration"}
};

// Every derived field of the schema, in the order the schema derives them.
const std::vector<DerivedField>& derived_fields();

// The document with every derived field removed that holds the value the schema derives
// for it (numbers compared exactly, as the canonical text writes them). What remains is what
// the writer fixed; parse_case of the result gives the same spec as parse_case of `doc`. A
// document that does not parse is returned unchanged: its errors come out when it is parsed.
nlohmann::json explicit_fields(const nlohmann::json& doc, const BasinLookup& lookup,
                               const FileReader& files = {});

// The same against a catalogue. A document named like a catalogue case keeps every derived
// field that the catalogue's file fixes for that case (the paper's focus time of 30 s stays
// at 30 s when the duration changes), and also drops a derived field that holds the value
// the catalogue derived for the case: a copy of the canonical F14 with its duration edited
// carries F14's derived count, which then follows the new duration. (So for such a copy the
// result is the edited case as the schema would fill it in, not the copy's literal values.)
nlohmann::json explicit_fields(const nlohmann::json& doc, const Catalog& catalog,
                               const FileReader& files = {});

// One edit of a case document: a sweep value, an override.
struct FieldOverride {
  std::string field;     // dotted path, e.g. "wave.tp", "duration"
  nlohmann::json value;  // the new value
  std::string origin;    // what asked for it, for messages: "tp_s[1]", "--set duration"
};

// Parses the explicit fields of `base` with the overrides applied: derived fields follow the
// edited values. When the edited case breaks a rule on a field that the base fixed (and the
// base alone did not break it), the error also names the overrides, e.g.
//   wave.n_directions = 5 is not allowed: 1 when spreading_deg = 0 (long-crested); the base
//   spec fixes wave.n_directions = 5, which conflicts with wave.spreading_deg = 0 (set by
//   spreading_deg[0]): change wave.n_directions or leave it out so that it follows
// `document`, when given, receives the document that was parsed.
ParseResult<CaseSpec> parse_with_overrides(const nlohmann::json& base,
                                           const std::vector<FieldOverride>& overrides,
                                           const Catalog& catalog, const FileReader& files = {},
                                           nlohmann::json* document = nullptr);

// "wave.components[2].omega" -> "/wave/components/2/omega".
std::string json_pointer_of(const std::string& dotted_field);

}  // namespace basintwin::cases
