#include "engine/cases/case_parser.hpp"

#include <algorithm>
#include <cmath>
#include <regex>
#include <set>
#include <sstream>

#include "engine/cases/derived.hpp"
#include "engine/floaters/catalog.hpp"
#include "engine/floaters/floater_parser.hpp"

namespace basintwin::cases {
namespace {

using nlohmann::json;

std::string format_number(double v) {
  std::ostringstream out;
  out.precision(10);
  out << v;
  return out.str();
}

// Reads the fields of one JSON object, records which were used, and reports type errors,
// missing required fields and (in finish) unknown fields. Range checks are done by the
// caller with check().
class ObjectReader {
 public:
  ObjectReader(const json& obj, std::string path, std::vector<FieldError>& errors)
      : obj_(obj), path_(std::move(path)), errors_(errors) {}

  std::string field(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

  bool has(const std::string& key) const {
    return obj_.is_object() && obj_.contains(key) && !obj_.at(key).is_null();
  }

  const json* raw(const std::string& key) {
    used_.insert(key);
    if (!has(key)) return nullptr;
    return &obj_.at(key);
  }

  std::optional<double> number(const std::string& key, std::optional<double> fallback,
                               const std::string& allowed) {
    const json* v = raw(key);
    if (v == nullptr) {
      if (!fallback) errors_.push_back({field(key), "", "required: " + allowed});
      return fallback;
    }
    if (!v->is_number()) {
      errors_.push_back({field(key), v->dump(), "a number: " + allowed});
      return std::nullopt;
    }
    const double d = v->get<double>();
    if (!std::isfinite(d)) {
      errors_.push_back({field(key), v->dump(), "a finite number: " + allowed});
      return std::nullopt;
    }
    return d;
  }

  std::optional<int> integer(const std::string& key, std::optional<int> fallback,
                             const std::string& allowed) {
    const json* v = raw(key);
    if (v == nullptr) {
      if (!fallback) errors_.push_back({field(key), "", "required: " + allowed});
      return fallback;
    }
    if (!v->is_number_integer() || v->get<long long>() > 1'000'000'000LL ||
        v->get<long long>() < -1'000'000'000LL) {
      errors_.push_back({field(key), v->dump(), "an integer: " + allowed});
      return std::nullopt;
    }
    return static_cast<int>(v->get<long long>());
  }

  std::optional<std::string> string(const std::string& key, std::optional<std::string> fallback,
                                    const std::string& allowed) {
    const json* v = raw(key);
    if (v == nullptr) {
      if (!fallback) errors_.push_back({field(key), "", "required: " + allowed});
      return fallback;
    }
    if (!v->is_string()) {
      errors_.push_back({field(key), v->dump(), "a string: " + allowed});
      return std::nullopt;
    }
    return v->get<std::string>();
  }

  std::optional<bool> boolean(const std::string& key, bool fallback) {
    const json* v = raw(key);
    if (v == nullptr) return fallback;
    if (!v->is_boolean()) {
      errors_.push_back({field(key), v->dump(), "true or false"});
      return std::nullopt;
    }
    return v->get<bool>();
  }

  void check(bool ok, const std::string& key, double value, const std::string& allowed) {
    if (!ok) errors_.push_back({field(key), format_number(value), allowed});
  }

  // Reports every field that no getter asked for.
  void finish() {
    if (!obj_.is_object()) return;
    for (const auto& [key, value] : obj_.items()) {
      if (used_.count(key) == 0) {
        std::string known;
        for (const auto& k : used_) known += (known.empty() ? "" : ", ") + k;
        errors_.push_back({field(key), value.dump(), "unknown field; known fields here: " + known});
      }
    }
  }

 private:
  const json& obj_;
  std::string path_;
  std::vector<FieldError>& errors_;
  std::set<std::string> used_;
};

template <typename Enum>
std::optional<Enum> parse_enum(ObjectReader& r, const std::string& key, Enum fallback,
                               const std::vector<std::pair<std::string, Enum>>& names,
                               std::vector<FieldError>& errors) {
  std::string allowed = "one of";
  for (const auto& [n, e] : names) allowed += " \"" + n + "\"";
  const json* v = r.raw(key);
  if (v == nullptr) return fallback;
  if (v->is_string()) {
    for (const auto& [n, e] : names) {
      if (v->get<std::string>() == n) return e;
    }
  }
  errors.push_back({r.field(key), v->dump(), allowed});
  return std::nullopt;
}

const std::vector<std::pair<std::string, WaveType>> kWaveTypes{
    {"focused", WaveType::kFocused}, {"regular", WaveType::kRegular}, {"still", WaveType::kStill}};
const std::vector<std::pair<std::string, Generation>> kGenerations{
    {"ideal", Generation::kIdeal}, {"flap", Generation::kFlap}, {"flap2", Generation::kFlap2}};
const std::vector<std::pair<std::string, Stretching>> kStretchings{
    {"wheeler", Stretching::kWheeler},
    {"vertical", Stretching::kVertical},
    {"extrapolation", Stretching::kExtrapolation},
    {"none", Stretching::kNone}};

bool valid_name(const std::string& name) {
  static const std::regex pattern("[A-Za-z0-9][A-Za-z0-9_.-]{0,63}");
  return std::regex_match(name, pattern);
}

// Range rules shared by parsing and validate_case. Each failed rule adds one FieldError.
void check_case_ranges(const CaseSpec& c, std::vector<FieldError>& errors) {
  auto fail = [&](const std::string& field, double value, const std::string& allowed) {
    errors.push_back({field, format_number(value), allowed});
  };
  const BasinSpec& b = c.basin;
  if (!(c.duration > 0.0 && c.duration <= 3600.0)) fail("duration", c.duration, "0 < duration <= 3600 s");
  if (!(c.output_rate_hz > 0.0 && c.output_rate_hz <= 2000.0)) {
    fail("output_rate_hz", c.output_rate_hz, "0 < output_rate_hz <= 2000 Hz");
  }
  const WaveSpec& w = c.wave;
  const double h = b.depth;
  if (!(w.phase_deg >= -360.0 && w.phase_deg <= 360.0)) {
    fail("wave.phase_deg", w.phase_deg, "-360 <= phase_deg <= 360 degrees");
  }
  if (w.type == WaveType::kFocused) {
    if (!(w.hs > 0.0 && w.hs <= 0.5 * h)) {
      fail("wave.hs", w.hs, "0 < hs <= half the basin depth (" + format_number(0.5 * h) + " m)");
    }
    if (!(w.tp > 0.0 && w.tp <= 30.0)) fail("wave.tp", w.tp, "0 < tp <= 30 s");
    if (!(w.gamma >= 1.0 && w.gamma <= 10.0)) fail("wave.gamma", w.gamma, "1 <= gamma <= 10");
    if (!(w.focus_x >= 0.0 && w.focus_x <= b.length)) {
      fail("wave.focus_x", w.focus_x, "inside the basin: 0 <= focus_x <= " + format_number(b.length) + " m");
    }
    if (!(w.focus_y >= 0.0 && w.focus_y <= b.width)) {
      fail("wave.focus_y", w.focus_y, "inside the basin: 0 <= focus_y <= " + format_number(b.width) + " m");
    }
    if (!(w.focus_time >= 0.0 && w.focus_time <= c.duration)) {
      fail("wave.focus_time", w.focus_time,
           "within the run: 0 <= focus_time <= duration (" + format_number(c.duration) + " s)");
    }
    if (!(w.spreading_deg >= 0.0 && w.spreading_deg < 90.0)) {
      fail("wave.spreading_deg", w.spreading_deg, "0 <= spreading_deg < 90 degrees");
    }
    if (w.spreading_deg == 0.0 && w.n_directions != 1) {
      fail("wave.n_directions", w.n_directions, "1 when spreading_deg = 0 (long-crested)");
    }
    if (w.spreading_deg > 0.0 && !(w.n_directions >= 3 && w.n_directions <= 181)) {
      fail("wave.n_directions", w.n_directions, "3 <= n_directions <= 181 when spreading_deg > 0");
    }
    if (w.tp > 0.0) {
      const double fp = 1.0 / w.tp;
      if (!(w.f_min_hz > 0.0 && w.f_min_hz < fp)) {
        fail("wave.f_min_hz", w.f_min_hz, "0 < f_min_hz < the peak frequency 1/tp (" + format_number(fp) + " Hz)");
      }
      if (!(w.f_max_hz > fp && w.f_max_hz <= 5.0)) {
        fail("wave.f_max_hz", w.f_max_hz, "1/tp (" + format_number(fp) + " Hz) < f_max_hz <= 5 Hz");
      }
    }
    if (!(w.n_frequencies >= 2 && w.n_frequencies <= 4096)) {
      fail("wave.n_frequencies", w.n_frequencies, "2 <= n_frequencies <= 4096");
    } else if (w.f_max_hz > w.f_min_hz && w.f_min_hz > 0.0) {
      // The group must not repeat within the run: the repeat period 1/df >= duration.
      const int needed = minimum_frequency_count(w.f_min_hz, w.f_max_hz, c.duration);
      if (w.n_frequencies < needed) {
        fail("wave.n_frequencies", w.n_frequencies,
             ">= " + std::to_string(needed) + " so that the group does not repeat within the " +
                 format_number(c.duration) + " s run (1/df >= duration)");
      }
    }
    if (w.focus_amplitude > 0.0 && w.tp > 0.0 && h > 0.0) {
      const double limit = breaking_focus_amplitude(w.tp, h);
      if (w.focus_amplitude > limit) {
        fail("wave.focus_amplitude", w.focus_amplitude,
             "below breaking: focus_amplitude <= " + format_number(limit) +
                 " m (Miche limit 2A <= 0.142 Lp tanh(kp h))");
      }
    } else if (!(w.focus_amplitude > 0.0)) {
      fail("wave.focus_amplitude", w.focus_amplitude, "focus_amplitude > 0 m");
    }
  } else if (w.type == WaveType::kRegular) {
    if (!(w.period > 0.0 && w.period <= 30.0)) fail("wave.period", w.period, "0 < period <= 30 s");
    if (!(w.height > 0.0)) {
      fail("wave.height", w.height, "height > 0 m");
    } else if (w.period > 0.0 && h > 0.0) {
      const double limit = breaking_height(w.period, h);
      if (w.height > limit) {
        fail("wave.height", w.height,
             "below breaking: height <= " + format_number(limit) + " m (Miche limit H <= 0.142 L tanh(kh))");
      }
    }
    if (!(w.direction_deg > -90.0 && w.direction_deg < 90.0)) {
      fail("wave.direction_deg", w.direction_deg, "-90 < direction_deg < 90 degrees (toward the beach)");
    }
  }
  for (std::size_t i = 0; i < c.gauges.size(); ++i) {
    const Gauge* g = b.find_gauge(c.gauges[i]);
    const std::string field = "gauges[" + std::to_string(i) + "]";
    if (g == nullptr) {
      std::string names;
      for (const auto& bg : b.gauges) {
        if (bg.present) names += (names.empty() ? "" : ", ") + bg.name;
      }
      errors.push_back({field, "\"" + c.gauges[i] + "\"", "a gauge of basin " + b.id + ": " + names});
    } else if (!g->present) {
      errors.push_back({field, "\"" + c.gauges[i] + "\"",
                        "a gauge with a position; " + g->name + " has none in basin " + b.id});
    }
  }
}

}  // namespace

std::string FieldError::message() const {
  if (value.empty()) return field + " is missing: " + allowed;
  return field + " = " + value + " is not allowed: " + allowed;
}

const Gauge* BasinSpec::find_gauge(const std::string& name) const {
  for (const auto& g : gauges) {
    if (g.name == name) return &g;
  }
  return nullptr;
}

std::string to_string(WaveType type) {
  for (const auto& [n, e] : kWaveTypes) {
    if (e == type) return n;
  }
  return "?";
}
std::string to_string(Generation generation) {
  for (const auto& [n, e] : kGenerations) {
    if (e == generation) return n;
  }
  return "?";
}
std::string to_string(Stretching stretching) {
  for (const auto& [n, e] : kStretchings) {
    if (e == stretching) return n;
  }
  return "?";
}

ParseResult<BasinSpec> parse_basin(const json& doc) {
  ParseResult<BasinSpec> result;
  auto& errors = result.errors;
  if (!doc.is_object()) {
    errors.push_back({"basin", doc.dump(), "an object or a catalogue basin id"});
    return result;
  }
  ObjectReader r(doc, "basin", errors);
  BasinSpec b;
  b.id = r.string("id", std::nullopt, "the basin's id").value_or("");
  b.description = r.string("description", std::string(), "free text").value_or("");
  b.width = r.number("width", std::nullopt, "width > 0 m").value_or(0.0);
  b.length = r.number("length", std::nullopt, "length > 0 m").value_or(0.0);
  b.depth = r.number("depth", std::nullopt, "0 < depth <= 100 m").value_or(0.0);
  b.hinge_height = r.number("hinge_height", 0.0, "0 <= hinge_height < depth").value_or(0.0);
  b.beach_length = r.number("beach_length", 0.0, "0 <= beach_length < length").value_or(0.0);
  r.check(b.width > 0.0, "width", b.width, "width > 0 m");
  r.check(b.length > 0.0, "length", b.length, "length > 0 m");
  r.check(b.depth > 0.0 && b.depth <= 100.0, "depth", b.depth, "0 < depth <= 100 m");
  r.check(b.hinge_height >= 0.0 && b.hinge_height < b.depth, "hinge_height", b.hinge_height,
          "0 <= hinge_height < depth (" + format_number(b.depth) + " m)");
  r.check(b.beach_length >= 0.0 && b.beach_length < b.length, "beach_length", b.beach_length,
          "0 <= beach_length < length (" + format_number(b.length) + " m)");
  if (const json* fp = r.raw("floater_position")) {
    ObjectReader pr(*fp, "basin.floater_position", errors);
    b.floater_x = pr.number("x", std::nullopt, "0 <= x <= length").value_or(0.0);
    b.floater_y = pr.number("y", std::nullopt, "0 <= y <= width").value_or(0.0);
    pr.check(b.floater_x >= 0.0 && b.floater_x <= b.length, "x", b.floater_x, "0 <= x <= length");
    pr.check(b.floater_y >= 0.0 && b.floater_y <= b.width, "y", b.floater_y, "0 <= y <= width");
    pr.finish();
  } else {
    b.floater_x = 0.5 * b.length;
    b.floater_y = 0.5 * b.width;
  }
  if (const json* gauges = r.raw("gauges")) {
    if (!gauges->is_array()) {
      errors.push_back({"basin.gauges", gauges->dump(), "an array of {name, x, y} objects"});
    } else {
      std::set<std::string> seen;
      for (std::size_t i = 0; i < gauges->size(); ++i) {
        ObjectReader gr((*gauges)[i], "basin.gauges[" + std::to_string(i) + "]", errors);
        Gauge g;
        g.name = gr.string("name", std::nullopt, "the gauge's name, e.g. \"WG9\"").value_or("");
        const bool absent = gr.boolean("absent", false).value_or(false);
        gr.string("note", std::string(), "free text");
        g.present = !absent;
        if (g.present) {
          g.x = gr.number("x", std::nullopt, "0 <= x <= length").value_or(0.0);
          g.y = gr.number("y", std::nullopt, "0 <= y <= width").value_or(0.0);
          gr.check(g.x >= 0.0 && g.x <= b.length, "x", g.x, "inside the basin: 0 <= x <= length");
          gr.check(g.y >= 0.0 && g.y <= b.width, "y", g.y, "inside the basin: 0 <= y <= width");
        }
        if (!g.name.empty() && !valid_name(g.name)) {
          errors.push_back({gr.field("name"), "\"" + g.name + "\"", "letters, digits, '_', '.', '-'"});
        }
        if (!seen.insert(g.name).second) {
          errors.push_back({gr.field("name"), "\"" + g.name + "\"", "a name not used by another gauge"});
        }
        gr.finish();
        b.gauges.push_back(std::move(g));
      }
    }
  }
  r.finish();
  if (errors.empty()) result.value = std::move(b);
  return result;
}

ParseResult<CaseSpec> parse_case(const json& doc, const BasinLookup& lookup) {
  ParseResult<CaseSpec> result;
  auto& errors = result.errors;
  if (!doc.is_object()) {
    errors.push_back({"(document)", doc.dump().substr(0, 80), "a JSON object describing one case"});
    return result;
  }
  ObjectReader r(doc, "", errors);
  CaseSpec c;
  c.name = r.string("name", std::nullopt, "the case's name").value_or("");
  if (r.has("name") && !valid_name(c.name)) {
    errors.push_back({"name", "\"" + c.name + "\"",
                      "1 to 64 characters: letters, digits, '_', '.', '-', starting with a letter or digit"});
  }
  c.family = r.string("family", c.name, "free text").value_or(c.name);
  c.description = r.string("description", std::string(), "free text").value_or("");
  c.source = r.string("source", std::string(), "free text").value_or("");

  // Basin: a catalogue id or an inline object.
  bool basin_ok = false;
  if (const json* basin = r.raw("basin"); basin != nullptr && basin->is_object()) {
    auto parsed = parse_basin(*basin);
    errors.insert(errors.end(), parsed.errors.begin(), parsed.errors.end());
    if (parsed.value) {
      c.basin = *parsed.value;
      basin_ok = true;
    }
  } else {
    const std::string id =
        basin == nullptr ? std::string(kDefaultBasinId) : (basin->is_string() ? basin->get<std::string>() : "");
    const BasinSpec* found = lookup ? lookup(id) : nullptr;
    if (found == nullptr) {
      errors.push_back({"basin", basin == nullptr ? "" : basin->dump(),
                        "a catalogue basin id (e.g. \"" + std::string(kDefaultBasinId) +
                            "\") or an inline basin object"});
    } else {
      c.basin = *found;
      basin_ok = true;
    }
  }

  c.duration = r.number("duration", 60.0, "0 < duration <= 3600 s").value_or(60.0);
  c.output_rate_hz = r.number("output_rate_hz", 200.0, "0 < output_rate_hz <= 2000 Hz").value_or(200.0);

  // Floater: a built-in id or an inline definition (docs/floater.md); none = wave-only.
  if (const json* floater = r.raw("floater")) {
    const std::string allowed = "a built-in floater id (" + floaters::builtin_floater_ids() +
                                ") or an inline floater object (docs/floater.md)";
    if (floater->is_string()) {
      if (floaters::find_builtin_floater(floater->get<std::string>()) == nullptr) {
        errors.push_back({"floater", floater->dump(), allowed});
      } else {
        c.floater = floater->get<std::string>();
      }
    } else if (floater->is_object()) {
      const auto parsed = floaters::parse_floater(*floater, "floater");
      for (const auto& e : parsed.errors) errors.push_back({"floater", "(inline definition)", e});
      if (parsed.ok()) {
        c.floater = parsed.value->id.empty() ? std::string("inline") : parsed.value->id;
        c.floater_definition = floaters::to_json(*parsed.value).dump();
      }
    } else {
      errors.push_back({"floater", floater->dump(), allowed});
    }
  }
  if (const json* off = r.raw("initial_offset")) {
    ObjectReader o(*off, "initial_offset", errors);
    InitialOffset& i = c.initial_offset;
    i.surge = o.number("surge", 0.0, "|surge| <= 1 m").value_or(0.0);
    i.sway = o.number("sway", 0.0, "|sway| <= 1 m").value_or(0.0);
    i.heave = o.number("heave", 0.0, "|heave| <= 1 m").value_or(0.0);
    i.roll_deg = o.number("roll_deg", 0.0, "|roll_deg| <= 30").value_or(0.0);
    i.pitch_deg = o.number("pitch_deg", 0.0, "|pitch_deg| <= 30").value_or(0.0);
    i.yaw_deg = o.number("yaw_deg", 0.0, "|yaw_deg| <= 30").value_or(0.0);
    for (auto [key, v] : {std::pair{"surge", i.surge}, {"sway", i.sway}, {"heave", i.heave}}) {
      o.check(std::abs(v) <= 1.0, key, v, "|" + std::string(key) + "| <= 1 m");
    }
    for (auto [key, v] : {std::pair{"roll_deg", i.roll_deg}, {"pitch_deg", i.pitch_deg}, {"yaw_deg", i.yaw_deg}}) {
      o.check(std::abs(v) <= 30.0, key, v, "|" + std::string(key) + "| <= 30 degrees");
    }
    o.finish();
    if (!c.floater && i.any()) {
      errors.push_back({"initial_offset", off->dump(), "only with a floater: a decay test needs \"floater\""});
    }
  }

  // Wave.
  const json* wave = r.raw("wave");
  if (wave == nullptr || !wave->is_object()) {
    errors.push_back({"wave", wave == nullptr ? "" : wave->dump(),
                      "an object with \"type\": \"focused\", \"regular\" or \"still\""});
  } else {
    ObjectReader wr(*wave, "wave", errors);
    WaveSpec w;
    w.type = parse_enum(wr, "type", WaveType::kFocused, kWaveTypes, errors).value_or(WaveType::kFocused);
    if (!wr.has("type")) errors.push_back({"wave.type", "", "required: \"focused\", \"regular\" or \"still\""});
    w.phase_deg = wr.number("phase_deg", 0.0, "-360 <= phase_deg <= 360").value_or(0.0);
    if (w.type == WaveType::kFocused) {
      w.hs = wr.number("hs", std::nullopt, "hs > 0 m").value_or(0.0);
      w.tp = wr.number("tp", std::nullopt, "tp > 0 s").value_or(0.0);
      w.gamma = wr.number("gamma", 3.3, "1 <= gamma <= 10").value_or(3.3);
      w.focus_amplitude = wr.number("focus_amplitude", std::nullopt, "focus_amplitude > 0 m").value_or(0.0);
      w.focus_x = wr.number("focus_x", c.basin.floater_x, "0 <= focus_x <= basin length").value_or(0.0);
      w.focus_y = wr.number("focus_y", c.basin.floater_y, "0 <= focus_y <= basin width").value_or(0.0);
      w.focus_time = wr.number("focus_time", 0.5 * c.duration, "0 <= focus_time <= duration").value_or(0.0);
      w.spreading_deg = wr.number("spreading_deg", 0.0, "0 <= spreading_deg < 90").value_or(0.0);
      w.n_directions = wr.integer("n_directions", w.spreading_deg > 0.0 ? 15 : 1, "n_directions >= 1").value_or(1);
      const double fp = w.tp > 0.0 ? 1.0 / w.tp : 0.0;
      w.f_min_hz = wr.number("f_min_hz", 0.5 * fp, "0 < f_min_hz < 1/tp").value_or(0.0);
      w.f_max_hz = wr.number("f_max_hz", 2.5 * fp, "1/tp < f_max_hz <= 5 Hz").value_or(0.0);
      const int default_n = w.f_max_hz > w.f_min_hz && w.f_min_hz > 0.0
                                ? default_frequency_count(w.f_min_hz, w.f_max_hz, c.duration)
                                : 2;
      w.n_frequencies = wr.integer("n_frequencies", default_n, "2 <= n_frequencies <= 4096").value_or(2);
    } else if (w.type == WaveType::kRegular) {
      w.height = wr.number("height", std::nullopt, "height > 0 m").value_or(0.0);
      w.period = wr.number("period", std::nullopt, "period > 0 s").value_or(0.0);
      w.direction_deg = wr.number("direction_deg", 0.0, "-90 < direction_deg < 90").value_or(0.0);
    }
    if (w.type != WaveType::kStill) {
      w.generation = parse_enum(wr, "generation", Generation::kFlap, kGenerations, errors).value_or(Generation::kFlap);
      w.second_order = wr.boolean("second_order", true).value_or(true);
      w.stretching = parse_enum(wr, "stretching", Stretching::kWheeler, kStretchings, errors).value_or(Stretching::kWheeler);
    }
    wr.finish();
    c.wave = w;
  }

  // Gauges: every present gauge of the basin by default.
  if (const json* gauges = r.raw("gauges")) {
    if (!gauges->is_array()) {
      errors.push_back({"gauges", gauges->dump(), "an array of gauge names, e.g. [\"WG9\"]"});
    } else {
      for (std::size_t i = 0; i < gauges->size(); ++i) {
        const json& g = (*gauges)[i];
        if (!g.is_string()) {
          errors.push_back({"gauges[" + std::to_string(i) + "]", g.dump(), "a gauge name string"});
        } else {
          c.gauges.push_back(g.get<std::string>());
        }
      }
    }
  } else if (basin_ok) {
    for (const auto& g : c.basin.gauges) {
      if (g.present) c.gauges.push_back(g.name);
    }
  }
  r.finish();

  if (basin_ok && errors.empty()) check_case_ranges(c, errors);
  if (errors.empty()) result.value = std::move(c);
  return result;
}

ParseResult<CaseSpec> parse_case_text(const std::string& text, const BasinLookup& lookup) {
  json doc = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded()) {
    ParseResult<CaseSpec> result;
    // Re-parse with exceptions to obtain the position of the syntax error.
    std::string where = "malformed JSON";
    try {
      const json again = json::parse(text);
      (void)again;
    } catch (const json::exception& e) {  // parse_error, or out_of_range for 1e999
      where = e.what();
    }
    result.errors.push_back({"(document)", "", "valid JSON: " + where});
    return result;
  }
  return parse_case(doc, lookup);
}

std::vector<FieldError> validate_case(const CaseSpec& spec) {
  std::vector<FieldError> errors;
  if (!valid_name(spec.name)) errors.push_back({"name", "\"" + spec.name + "\"", "1 to 64 characters: letters, digits, '_', '.', '-'"});
  check_case_ranges(spec, errors);
  return errors;
}

json to_json(const BasinSpec& b) {
  json gauges = json::array();
  for (const auto& g : b.gauges) {
    if (g.present) {
      gauges.push_back({{"name", g.name}, {"x", g.x}, {"y", g.y}});
    } else {
      gauges.push_back({{"name", g.name}, {"absent", true}});
    }
  }
  return json{{"id", b.id},
              {"description", b.description},
              {"width", b.width},
              {"length", b.length},
              {"depth", b.depth},
              {"hinge_height", b.hinge_height},
              {"beach_length", b.beach_length},
              {"floater_position", {{"x", b.floater_x}, {"y", b.floater_y}}},
              {"gauges", gauges}};
}

json to_json(const CaseSpec& c) {
  const WaveSpec& w = c.wave;
  json wave{{"type", to_string(w.type)}};
  // The phase is kept in [0, 360) so that equal runs have equal canonical text.
  double phase = std::fmod(w.phase_deg, 360.0);
  if (phase < 0.0) phase += 360.0;
  if (phase == 0.0) phase = 0.0;  // no negative zero
  wave["phase_deg"] = phase;
  if (w.type == WaveType::kFocused) {
    wave.update({{"hs", w.hs}, {"tp", w.tp}, {"gamma", w.gamma},
                 {"focus_amplitude", w.focus_amplitude}, {"focus_x", w.focus_x},
                 {"focus_y", w.focus_y}, {"focus_time", w.focus_time},
                 {"spreading_deg", w.spreading_deg}, {"n_directions", w.n_directions},
                 {"f_min_hz", w.f_min_hz}, {"f_max_hz", w.f_max_hz},
                 {"n_frequencies", w.n_frequencies}});
  } else if (w.type == WaveType::kRegular) {
    wave.update({{"height", w.height}, {"period", w.period}, {"direction_deg", w.direction_deg}});
  }
  if (w.type != WaveType::kStill) {
    wave.update({{"generation", to_string(w.generation)},
                 {"second_order", w.second_order},
                 {"stretching", to_string(w.stretching)}});
  }
  json doc{{"name", c.name},         {"family", c.family},       {"description", c.description},
           {"source", c.source},     {"basin", to_json(c.basin)}, {"wave", wave},
           {"duration", c.duration}, {"output_rate_hz", c.output_rate_hz},
           {"gauges", c.gauges}};
  if (c.floater) {
    doc["floater"] = c.floater_definition.empty() ? json(*c.floater) : json::parse(c.floater_definition);
    const InitialOffset& i = c.initial_offset;
    doc["initial_offset"] = {{"surge", i.surge},       {"sway", i.sway},
                             {"heave", i.heave},       {"roll_deg", i.roll_deg},
                             {"pitch_deg", i.pitch_deg}, {"yaw_deg", i.yaw_deg}};
  }
  return doc;
}

std::string canonical_text(const CaseSpec& spec) {
  // nlohmann::json objects keep keys sorted; dump() without indentation is canonical.
  return to_json(spec).dump();
}

}  // namespace basintwin::cases
