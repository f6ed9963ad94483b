#include "engine/io/json_reader.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace basintwin::io {

using nlohmann::json;

std::string FieldError::message() const {
  if (kind == Kind::kRule) {
    // A rule's sentence may already start with the field's path: do not say it twice.
    if (allowed.rfind(field, 0) == 0) return allowed;
    return field + ": " + allowed;
  }
  if (value.empty()) return field + " is missing: " + allowed;
  return field + " = " + value + " is not allowed: " + allowed;
}

std::string messages(const std::vector<FieldError>& errors) {
  std::string out;
  for (const auto& e : errors) {
    if (!out.empty()) out += "\n";
    out += e.message();
  }
  return out;
}

namespace {

// a is b, or an object or array that holds b ("wave" holds "wave.tp" and "wave[0]").
bool holds(std::string_view a, std::string_view b) {
  if (b.size() < a.size() || b.substr(0, a.size()) != a) return false;
  if (b.size() == a.size()) return true;
  if (a.empty()) return true;
  return b[a.size()] == '.' || b[a.size()] == '[';
}

}  // namespace

bool errors_touch(const std::vector<FieldError>& errors, std::string_view field) {
  return std::any_of(errors.begin(), errors.end(), [&](const FieldError& e) {
    return e.kind != FieldError::Kind::kUnknownField &&
           (e.field == "(document)" || holds(e.field, field) || holds(field, e.field));
  });
}

std::string format_number(double v) {
  std::ostringstream out;
  out.precision(10);
  out << v;
  return out.str();
}

// ---------------------------------------------------------------------------------------
// JSON text with non-finite numbers.

namespace {

// Tracks the JSON path of the value being read, for the parser's error callback. Builds
// nothing: the document is parsed again (with nlohmann's own DOM parser) once the text is
// clean.
class PathTracker final : public nlohmann::json_sax<json> {
 public:
  struct Failure {
    std::size_t position = 0;  // characters read when the parser stopped
    std::string token;         // the parser's last token
    std::string what;          // the parser's message
    std::string path;          // JSON path of the value being read ("" at the root)
    bool in_value = false;     // the parser wanted a value there (not a key, comma or bracket)
    bool overflow = false;     // a number literal beyond the double range
  };

  bool null() override { return value(); }
  bool boolean(bool) override { return value(); }
  bool number_integer(number_integer_t) override { return value(); }
  bool number_unsigned(number_unsigned_t) override { return value(); }
  bool number_float(number_float_t, const string_t&) override { return value(); }
  bool string(string_t&) override { return value(); }
  bool binary(binary_t&) override { return value(); }
  bool start_object(std::size_t) override {
    frames_.push_back({false, {}, 0});
    return true;
  }
  bool key(string_t& k) override {
    frames_.back().key = k;
    return true;
  }
  bool end_object() override {
    frames_.pop_back();
    return value();
  }
  bool start_array(std::size_t) override {
    frames_.push_back({true, {}, 0});
    return true;
  }
  bool end_array() override {
    frames_.pop_back();
    return value();
  }
  bool parse_error(std::size_t position, const std::string& last_token,
                   const nlohmann::detail::exception& ex) override {
    failure_.position = position;
    failure_.token = last_token;
    failure_.what = ex.what();
    failure_.path = path();
    failure_.overflow = ex.id == 406;
    // Where the parser wanted a value (not a key, a comma or a bracket).
    failure_.in_value =
        failure_.overflow || failure_.what.find("while parsing value") != std::string::npos;
    return false;
  }

  const Failure& failure() const { return failure_; }

 private:
  struct Frame {
    bool array;
    std::string key;
    std::size_t index;
  };

  bool value() {
    if (!frames_.empty() && frames_.back().array) ++frames_.back().index;
    return true;
  }

  std::string path() const {
    std::string out;
    for (const Frame& f : frames_) {
      if (f.array) {
        out.append("[");
        out.append(std::to_string(f.index));
        out.append("]");
      } else {
        if (!out.empty()) out += ".";
        out += f.key;
      }
    }
    return out;
  }

  std::vector<Frame> frames_;
  Failure failure_;
};

bool literal_char(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '+' || c == '-' || c == '.';
}

// NaN, Infinity, -Infinity, nan, inf, +inf ... (what other writers emit for non-finite doubles).
bool non_finite_name(std::string_view s) {
  if (!s.empty() && (s.front() == '-' || s.front() == '+')) s.remove_prefix(1);
  std::string lower(s);
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return lower == "nan" || lower == "inf" || lower == "infinity";
}

constexpr int kMaxNonFinite = 100;  // beyond this, the text is not worth reading on

}  // namespace

JsonText parse_json_text(std::string_view text, const std::string& document_field) {
  JsonText out;
  std::string clean(text);
  for (int round = 0;; ++round) {
    PathTracker tracker;
    if (json::sax_parse(clean, &tracker)) {
      out.doc = json::parse(clean);
      out.syntax_ok = true;
      return out;
    }
    const PathTracker::Failure& f = tracker.failure();
    // The literal around the position where the parser stopped.
    std::size_t at = std::min(f.position, clean.size());
    if (at > 0) --at;
    std::size_t begin = at, end = at;
    if (at < clean.size() && literal_char(clean[at])) {
      while (begin > 0 && literal_char(clean[begin - 1])) --begin;
      while (end < clean.size() && literal_char(clean[end])) ++end;
    }
    const std::string literal = clean.substr(begin, end - begin);
    const bool non_finite = f.in_value && !literal.empty() && round < kMaxNonFinite &&
                            (f.overflow || non_finite_name(literal));
    if (!non_finite) {
      out.errors.push_back(
          {document_field, "", "not valid JSON: " + f.what, FieldError::Kind::kRule});
      out.doc = json();
      return out;
    }
    const std::string field = f.path.empty() ? document_field : f.path;
    out.errors.push_back({field, literal,
                          "a finite number (JSON has no NaN or infinity; a double ends near "
                          "1.8e308)"});
    // The same length where it can be (columns in a later syntax error stay those of the
    // text): "1e400" becomes "null ", " NaN" becomes "null".
    if (literal.size() < 4 && begin > 0 && clean[begin - 1] == ' ') --begin;
    std::string replacement = "null";
    if (end - begin > replacement.size()) replacement.append(end - begin - 4, ' ');
    clean.replace(begin, end - begin, replacement);
  }
}

// ---------------------------------------------------------------------------------------
// ObjectReader.

ObjectReader::ObjectReader(const json& obj, std::string path, std::vector<FieldError>& errors)
    : obj_(obj), path_(std::move(path)), errors_(errors) {}

bool ObjectReader::require_object(const std::string& allowed) {
  if (obj_.is_object()) return true;
  if (!already_bad(path_)) errors_.push_back({path_, obj_.dump().substr(0, 80), allowed});
  return false;
}

std::string ObjectReader::field(std::string_view key) const {
  if (key.empty()) return path_;
  return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
}

bool ObjectReader::has(std::string_view key) const {
  if (!obj_.is_object()) return false;
  const auto it = obj_.find(key);
  return it != obj_.end() && !it->is_null();
}

const json* ObjectReader::raw(std::string_view key) {
  used_.emplace(key);
  if (!has(key)) return nullptr;
  return &*obj_.find(key);
}

bool ObjectReader::already_bad(const std::string& field) const {
  return std::any_of(errors_.begin(), errors_.end(), [&](const FieldError& e) {
    return e.kind != FieldError::Kind::kUnknownField && e.field == field;
  });
}

void ObjectReader::missing(std::string_view key, const std::string& allowed) {
  errors_.push_back({field(key), "", "required: " + allowed});
}

void ObjectReader::wrong_type(std::string_view key, const json& v, const char* kind,
                              const std::string& allowed) {
  constexpr std::string_view kMust = "must be ";
  std::string text;
  if (allowed.rfind(kMust, 0) == 0) {
    text = "must be " + std::string(kind) + " " + allowed.substr(kMust.size());
  } else {
    text = std::string(kind) + ": " + allowed;
  }
  errors_.push_back({field(key), v.dump().substr(0, 80), text});
}

std::optional<double> ObjectReader::number(std::string_view key, std::optional<double> fallback,
                                           const std::string& allowed, const Range& range) {
  const json* v = raw(key);
  if (v == nullptr) {
    if (already_bad(field(key))) return std::nullopt;
    if (!fallback) missing(key, allowed);
    return fallback;
  }
  if (!v->is_number()) {
    wrong_type(key, *v, "a number", allowed);
    return std::nullopt;
  }
  const double d = v->get<double>();
  if (!std::isfinite(d)) {  // only from a document built in code: the text reader refuses them
    wrong_type(key, *v, "a finite number", allowed);
    return std::nullopt;
  }
  if (range && !range(d)) {
    errors_.push_back({field(key), v->dump(), allowed});
    return std::nullopt;
  }
  return d;
}

std::optional<int> ObjectReader::integer(std::string_view key, std::optional<int> fallback,
                                         const std::string& allowed, long long lo, long long hi) {
  const json* v = raw(key);
  if (v == nullptr) {
    if (already_bad(field(key))) return std::nullopt;
    if (!fallback) missing(key, allowed);
    return fallback;
  }
  if (!v->is_number_integer()) {
    wrong_type(key, *v, "an integer", allowed);
    return std::nullopt;
  }
  bool in_range = false;
  if (v->is_number_unsigned()) {  // a non-negative literal; may exceed long long
    const auto u = v->get<unsigned long long>();
    in_range =
        hi >= 0 && u <= static_cast<unsigned long long>(hi) && static_cast<long long>(u) >= lo;
  } else {
    const auto s = v->get<long long>();
    in_range = s >= lo && s <= hi;
  }
  if (!in_range) {
    errors_.push_back({field(key), v->dump(), allowed});
    return std::nullopt;
  }
  return static_cast<int>(v->get<long long>());
}

std::optional<std::string> ObjectReader::string(std::string_view key,
                                                std::optional<std::string> fallback,
                                                const std::string& allowed) {
  const json* v = raw(key);
  if (v == nullptr) {
    if (already_bad(field(key))) return std::nullopt;
    if (!fallback) missing(key, allowed);
    return fallback;
  }
  if (!v->is_string()) {
    wrong_type(key, *v, "a string", allowed);
    return std::nullopt;
  }
  return v->get<std::string>();
}

std::optional<bool> ObjectReader::boolean(std::string_view key, std::optional<bool> fallback) {
  const json* v = raw(key);
  if (v == nullptr) {
    if (already_bad(field(key))) return std::nullopt;
    if (!fallback) missing(key, "true or false");
    return fallback;
  }
  if (!v->is_boolean()) {
    errors_.push_back({field(key), v->dump().substr(0, 80), "true or false"});
    return std::nullopt;
  }
  return v->get<bool>();
}

void ObjectReader::error(std::string_view key, const std::string& value,
                         const std::string& allowed) {
  errors_.push_back({field(key), value, allowed});
}

void ObjectReader::check(bool ok, std::string_view key, double value, const std::string& allowed) {
  if (ok || errors_touch(errors_, field(key))) return;
  errors_.push_back({field(key), format_number(value), allowed});
}

void ObjectReader::finish() {
  if (!obj_.is_object()) return;
  std::string known;
  for (const auto& k : used_) known += (known.empty() ? "" : ", ") + k;
  for (const auto& [key, value] : obj_.items()) {
    if (used_.count(key) == 0) {
      errors_.push_back({field(key), value.dump().substr(0, 80),
                         "unknown field; known fields here: " + known,
                         FieldError::Kind::kUnknownField});
    }
  }
}

}  // namespace basintwin::io
