#include "engine/cases/explicit_fields.hpp"

#include <cctype>
#include <functional>
#include <set>

#include "engine/cases/derived.hpp"

namespace basintwin::cases {
namespace {

using nlohmann::json;

// The value the schema derives for a field of a parsed case; null when it derives none for
// this case (a field of focused groups in a regular wave).
using Derivation = std::function<json(const CaseSpec&)>;

struct Rule {
  DerivedField field;
  Derivation derive;
};

bool focused(const CaseSpec& c) { return c.wave.type == WaveType::kFocused; }

const std::vector<Rule>& rules() {
  static const std::vector<Rule> all{
      {{"wave.focus_x", {"basin"}},
       [](const CaseSpec& c) { return focused(c) ? json(c.basin.floater_x) : json(); }},
      {{"wave.focus_y", {"basin"}},
       [](const CaseSpec& c) { return focused(c) ? json(c.basin.floater_y) : json(); }},
      {{"wave.focus_time", {"duration"}},
       [](const CaseSpec& c) { return focused(c) ? json(0.5 * c.duration) : json(); }},
      {{"wave.n_directions", {"wave.spreading_deg"}},
       [](const CaseSpec& c) {
         return focused(c) ? json(default_direction_count(c.wave.spreading_deg)) : json();
       }},
      {{"wave.f_min_hz", {"wave.tp"}},
       [](const CaseSpec& c) { return focused(c) ? json(default_f_min_hz(c.wave.tp)) : json(); }},
      {{"wave.f_max_hz", {"wave.tp"}},
       [](const CaseSpec& c) { return focused(c) ? json(default_f_max_hz(c.wave.tp)) : json(); }},
      {{"wave.n_frequencies", {"wave.f_min_hz", "wave.f_max_hz", "duration"}},
       [](const CaseSpec& c) {
         return focused(c)
                    ? json(default_frequency_count(c.wave.f_min_hz, c.wave.f_max_hz, c.duration))
                    : json();
       }},
      {{"gauges", {"basin"}},
       [](const CaseSpec& c) {
         json names = json::array();
         for (const auto& g : c.basin.gauges) {
           if (g.present) names.push_back(g.name);
         }
         return names;
       }},
  };
  return all;
}

// Equal as the canonical text compares them: numbers by value (30 and 30.0 are one).
bool same_value(const json& a, const json& b) {
  if (a.is_number() && b.is_number()) return a.get<double>() == b.get<double>();
  return a == b;
}

std::string field_list(const std::vector<FieldOverride>& overrides) {
  std::string text;
  for (std::size_t i = 0; i < overrides.size(); ++i) {
    const auto& o = overrides[i];
    if (i > 0) text += i + 1 == overrides.size() ? " and " : ", ";
    text += o.field + " = " + o.value.dump();
    if (!o.origin.empty()) text += " (set by " + o.origin + ")";
  }
  return text;
}

}  // namespace

const std::vector<DerivedField>& derived_fields() {
  static const std::vector<DerivedField> fields = [] {
    std::vector<DerivedField> out;
    for (const auto& r : rules()) out.push_back(r.field);
    return out;
  }();
  return fields;
}

std::string json_pointer_of(const std::string& dotted_field) {
  std::string out = "/";
  for (std::size_t i = 0; i < dotted_field.size(); ++i) {
    const char c = dotted_field[i];
    if (c == '.') {
      out += '/';
    } else if (c == '[') {
      out += '/';
    } else if (c == ']') {
      // "[2]" ends an index; a following '.' starts the next key (written by the '.' itself).
    } else if (c == '~') {
      out += "~0";
    } else if (c == '/') {
      out += "~1";
    } else {
      out += c;
    }
  }
  return out;
}

namespace {

// The derived fields of `doc` to drop: those holding the schema's value for the document,
// or (given a catalogue case of the same name) the value the catalogue derived for it,
// unless that case's file fixes the field.
json without_derived(const json& doc, const BasinLookup& lookup, const FileReader& files,
                     const CaseSpec* catalogue_case, const json* catalogue_document) {
  json out = doc;
  const auto fixed_by_catalogue = [&](const json::json_pointer& where) {
    return catalogue_document != nullptr && catalogue_document->contains(where);
  };
  const auto drop = [&](const json::json_pointer& where) {
    out[where.parent_pointer()].erase(where.back());
  };
  // The catalogue's derived values first: an edited copy of a catalogue case may not parse
  // until they are gone (F14 with its duration raised keeps F14's count).
  if (catalogue_case != nullptr && out.is_object()) {
    const json catalogue_canonical = to_json(*catalogue_case);
    for (const auto& rule : rules()) {
      const json::json_pointer where(json_pointer_of(rule.field.field));
      if (!out.contains(where) || fixed_by_catalogue(where) || !catalogue_canonical.contains(where))
        continue;
      if (same_value(out.at(where), catalogue_canonical.at(where))) drop(where);
    }
  }
  const auto parsed = parse_case(out, lookup, files);
  if (!parsed.ok()) return out;
  for (const auto& rule : rules()) {
    const json::json_pointer where(json_pointer_of(rule.field.field));
    if (!out.contains(where) || fixed_by_catalogue(where)) continue;
    const json derived = rule.derive(*parsed.value);
    if (!derived.is_null() && same_value(out.at(where), derived)) drop(where);
  }
  return out;
}

}  // namespace

json explicit_fields(const json& doc, const BasinLookup& lookup, const FileReader& files) {
  return without_derived(doc, lookup, files, nullptr, nullptr);
}

json explicit_fields(const json& doc, const Catalog& catalog, const FileReader& files) {
  const BasinLookup lookup = [&catalog](const std::string& id) { return catalog.find_basin(id); };
  const CaseSpec* known = nullptr;
  const json* known_document = nullptr;
  if (doc.is_object() && doc.contains("name") && doc.at("name").is_string()) {
    known = catalog.find_case(doc.at("name").get<std::string>());
    known_document = known ? catalog.find_case_document(known->name) : nullptr;
  }
  return without_derived(doc, lookup, files, known, known_document);
}

ParseResult<CaseSpec> parse_with_overrides(const json& base,
                                           const std::vector<FieldOverride>& overrides,
                                           const Catalog& catalog, const FileReader& files,
                                           json* document) {
  const BasinLookup lookup = [&catalog](const std::string& id) { return catalog.find_basin(id); };
  const json fixed = explicit_fields(base, catalog, files);
  json doc = fixed;
  std::set<std::string> overridden;
  for (const auto& o : overrides) {
    overridden.insert(o.field);
    try {
      doc[json::json_pointer(json_pointer_of(o.field))] = o.value;
    } catch (const json::exception&) {
      ParseResult<CaseSpec> refused;
      refused.errors.push_back(
          {o.field, o.value.dump(),
           "a field the base spec can hold (" + o.origin + "): its parent is not an object"});
      return refused;
    }
  }
  if (document != nullptr) *document = doc;
  ParseResult<CaseSpec> result = parse_case(doc, lookup, files);
  if (result.errors.empty() || overrides.empty()) return result;
  // Fields the base alone already breaks are the base's problem, not a conflict.
  std::set<std::string> base_errors;
  for (const auto& e : parse_case(fixed, lookup, files).errors) base_errors.insert(e.field);
  // The edits that changed something (a phase twin at the base's own phase did not).
  std::vector<FieldOverride> changes;
  for (const auto& o : overrides) {
    const json::json_pointer where(json_pointer_of(o.field));
    if (!fixed.contains(where) || !same_value(fixed.at(where), o.value)) changes.push_back(o);
  }
  if (changes.empty()) return result;
  for (auto& e : result.errors) {
    if (overridden.count(e.field) != 0 || base_errors.count(e.field) != 0) continue;
    const json::json_pointer where(json_pointer_of(e.field));
    if (!fixed.contains(where)) continue;
    e.allowed += "; the base spec fixes " + e.field + " = " + fixed.at(where).dump() +
                 ", which conflicts with " + field_list(changes) + ": change " + e.field +
                 " or leave it out so that it follows";
  }
  return result;
}

}  // namespace basintwin::cases
