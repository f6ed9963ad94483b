// The engine's one JSON reader for the schemas users write (cases, basins, floaters; see
// docs/cases.md "Errors"). Every problem is a FieldError naming the field by its JSON path
// ("wave.tp", "floater.members[2].diameter"), the value as written and what is allowed.
// Problems are collected, never thrown, and all problems of a document are reported
// together: a field that fails to read is remembered, so that later rules which need it
// stay silent instead of adding a second, derived error (errors_touch below).
//
// It lives in engine/io beside the CSV format because both the case and the floater schema
// use it and cases include floaters: the reader must sit below both. It knows JSON and paths,
// nothing of waves or floaters.
#pragma once

#include <nlohmann/json.hpp>

#include <functional>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace basintwin::io {

struct FieldError {
  enum class Kind {
    kValue,         // a value that is missing (value empty) or not allowed
    kUnknownField,  // a field the schema does not have
    kRule,          // a rule over an object as a whole; `allowed` is the whole sentence
  };
  std::string field;    // JSON path, e.g. "wave.spreading_deg"; "(document)" for the text itself
  std::string value;    // the offending value as written (JSON text), empty when missing
  std::string allowed;  // what is allowed, e.g. "0 <= spreading_deg < 90"
  Kind kind = Kind::kValue;

  // "wave.tp = -1 is not allowed: 0 < tp <= 30 s", "wave.hs is missing: required: hs > 0 m",
  // "wave.colour = \"red\" is not allowed: unknown field; known fields here: ...",
  // "floater.mass: body.inertia must be finite and symmetric [kg m^2]" (a rule).
  std::string message() const;
};

// All messages, one per line.
std::string messages(const std::vector<FieldError>& errors);

// True when one of the errors (other than an unknown field) is on `field`, on a field inside
// it ("wave" and "wave.tp") or on an object that holds it ("wave.tp" and "wave"): the field's
// value is not known, so a rule that reads it must not add an error of its own.
bool errors_touch(const std::vector<FieldError>& errors, std::string_view field);

template <typename T>
struct ParseResult {
  std::optional<T> value;          // set when errors is empty
  std::vector<FieldError> errors;  // every problem found

  bool ok() const { return errors.empty() && value.has_value(); }
  std::string message() const { return messages(errors); }  // all errors, one per line
};

// JSON text read into a document. Numbers that JSON cannot hold but programs write (NaN,
// Infinity, -Infinity, nan, inf, and literals beyond the double range such as 1e400, which
// nlohmann refuses) are errors on their field, read as null, and the rest of the text is still
// read. Any other syntax error is one error on `document_field` with the parser's position.
struct JsonText {
  nlohmann::json doc;              // null when the text is not JSON
  std::vector<FieldError> errors;  // non-finite numbers and syntax errors
  bool syntax_ok = false;          // the text is JSON apart from non-finite numbers
};
JsonText parse_json_text(std::string_view text, const std::string& document_field = "(document)");

// One name per value of an enum, as users write it; the first name is the one written back.
template <typename Enum>
using NameTable = std::span<const std::pair<std::string_view, Enum>>;

// "one of \"a\" \"b\" \"c\""
template <typename Enum>
std::string one_of(NameTable<Enum> names) {
  std::string out = "one of";
  for (const auto& [n, e] : names) {
    out += " \"";
    out += n;
    out += "\"";
  }
  return out;
}
template <typename Enum>
std::optional<Enum> enum_from_name(NameTable<Enum> names, std::string_view name) {
  for (const auto& [n, e] : names) {
    if (n == name) return e;
  }
  return std::nullopt;
}
template <typename Enum>
std::string_view enum_name(NameTable<Enum> names, Enum value) {
  for (const auto& [n, e] : names) {
    if (e == value) return n;
  }
  return "?";
}

// Shortest text that reads back to v with 10 significant digits ("-1", "0.25", "1e-05").
std::string format_number(double v);

// Reads the fields of one JSON object into typed values and records which fields were asked
// for; finish() reports the others as unknown. Getters return std::nullopt when the field is
// missing without a fallback, has the wrong type, or fails its range (each with an error),
// and also, silently, when an error on the field is already recorded (a NaN in the text).
// A JSON null is a missing field. If the JSON is not an object, getters see no fields;
// require_object reports that.
class ObjectReader {
 public:
  using Range = std::function<bool(double)>;

  // `path` is the object's JSON path ("" for the document itself); `errors` collects.
  ObjectReader(const nlohmann::json& obj, std::string path, std::vector<FieldError>& errors);

  // Reports {path, value, allowed} unless the JSON is an object; returns whether it is.
  bool require_object(const std::string& allowed);

  const std::string& path() const { return path_; }
  std::string field(std::string_view key) const;  // path + "." + key
  bool has(std::string_view key) const;           // present and not null
  // The field's JSON (marks it known); nullptr when absent or null.
  const nlohmann::json* raw(std::string_view key);
  // Marks fields as known without reading them (free text such as "note").
  void allow(std::string_view key) { used_.emplace(key); }

  // A finite number; `fallback` when absent (none: required). `range` (optional) is checked
  // with `allowed` as its message. Type errors say "a number: <allowed>" ("must be a number
  // > 0 m" when allowed reads "must be > 0 m").
  std::optional<double> number(std::string_view key, std::optional<double> fallback,
                               const std::string& allowed, const Range& range = {});
  // An integer in [lo, hi].
  std::optional<int> integer(std::string_view key, std::optional<int> fallback,
                             const std::string& allowed, long long lo = -1'000'000'000LL,
                             long long hi = 1'000'000'000LL);
  std::optional<std::string> string(std::string_view key, std::optional<std::string> fallback,
                                    const std::string& allowed);
  std::optional<bool> boolean(std::string_view key, std::optional<bool> fallback);
  // A name from the enum's table; unknown names list the table.
  template <typename Enum>
  std::optional<Enum> enumeration(std::string_view key, std::optional<Enum> fallback,
                                  NameTable<Enum> names);

  // Records {field(key), value, allowed} (kValue); format_number for doubles.
  void error(std::string_view key, const std::string& value, const std::string& allowed);
  // A range rule checked after reading: records an error unless ok, and stays silent when the
  // field already has one.
  void check(bool ok, std::string_view key, double value, const std::string& allowed);

  // Reports every field that no getter asked for, listing the known ones.
  void finish();

  std::vector<FieldError>& errors() { return errors_; }

 private:
  bool already_bad(const std::string& field) const;
  void missing(std::string_view key, const std::string& allowed);
  void wrong_type(std::string_view key, const nlohmann::json& v, const char* kind,
                  const std::string& allowed);

  const nlohmann::json& obj_;
  std::string path_;
  std::vector<FieldError>& errors_;
  std::set<std::string, std::less<>> used_;
};

template <typename Enum>
std::optional<Enum> ObjectReader::enumeration(std::string_view key, std::optional<Enum> fallback,
                                              NameTable<Enum> names) {
  const nlohmann::json* v = raw(key);
  if (v == nullptr) {
    if (already_bad(field(key))) return std::nullopt;
    if (!fallback) missing(key, one_of(names));
    return fallback;
  }
  if (v->is_string()) {
    if (auto e = enum_from_name(names, v->get<std::string>())) return e;
  }
  error(key, v->dump(), one_of(names));
  return std::nullopt;
}

}  // namespace basintwin::io
