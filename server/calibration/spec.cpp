#include "server/calibration/spec.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <set>

#include "engine/cases/catalog.hpp"
#include "engine/floaters/catalog.hpp"
#include "engine/floaters/floater_parser.hpp"
#include "engine/sim/floater_run.hpp"

namespace basintwin::calibration {

using cases::FieldError;
using nlohmann::json;

std::string to_string(TargetType type) {
  switch (type) {
    case TargetType::kRecord:
      return "record";
    case TargetType::kNaturalPeriod:
      return "natural_period";
    case TargetType::kDampingRatio:
      return "damping_ratio";
  }
  return "unknown";
}

Candidate make_candidate(const CalibrationSpec& spec, const std::vector<double>& values) {
  Candidate c{spec.base_document, {}};
  for (std::size_t i = 0; i < spec.parameters.size() && i < values.size(); ++i) {
    write_parameter(c.document, spec.parameters[i].path, values[i]);
  }
  c.floater = floaters::parse_floater(c.document, "floater");
  return c;
}

namespace {

std::string as_json_text(const std::string& s) { return json(s).dump(); }
// Shortest text that reads back to the same double ("5", "0.25", "-1e-05").
std::string num(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}
std::string short_dump(const json& v) {
  std::string s = v.dump();
  return s.size() > 80 ? s.substr(0, 77) + "..." : s;
}

// Collects the problems of one JSON object of the spec, and its unknown keys.
class Fields {
 public:
  Fields(const json& obj, std::string path, std::vector<FieldError>& errors)
      : obj_(obj), path_(std::move(path)), errors_(errors) {
    if (!obj_.is_object()) add("", short_dump(obj_), "an object");
  }
  std::string field(const std::string& key) const {
    return path_.empty() ? key : key.empty() ? path_ : path_ + "." + key;
  }
  void add(const std::string& key, const std::string& value, const std::string& allowed) {
    errors_.push_back({field(key), value, allowed});
  }
  const json* get(const std::string& key) {
    used_.insert(key);
    if (!obj_.is_object()) return nullptr;
    auto it = obj_.find(key);
    return it == obj_.end() ? nullptr : &*it;
  }
  std::optional<double> number(const std::string& key, const std::string& allowed,
                               bool required = false) {
    const json* v = get(key);
    if (v == nullptr) {
      if (required) add(key, "", allowed);
      return std::nullopt;
    }
    if (!v->is_number() || !std::isfinite(v->get<double>())) {
      add(key, short_dump(*v), allowed);
      return std::nullopt;
    }
    return v->get<double>();
  }
  std::optional<std::string> string(const std::string& key, bool required = false) {
    const json* v = get(key);
    if (v == nullptr) {
      if (required) add(key, "", "a string");
      return std::nullopt;
    }
    if (!v->is_string()) {
      add(key, short_dump(*v), "a string");
      return std::nullopt;
    }
    return v->get<std::string>();
  }
  void finish() {
    get("note");
    if (!obj_.is_object()) return;
    for (const auto& [key, value] : obj_.items()) {
      if (!used_.count(key)) add(key, short_dump(value), "not a known field");
    }
  }

 private:
  const json& obj_;
  std::string path_;
  std::vector<FieldError>& errors_;
  std::set<std::string> used_;
};

// A floater: a built-in id or an inline definition; the document and its reading.
std::optional<std::pair<json, floaters::FloaterSpec>> read_floater(
    const json& v, const std::string& field, std::vector<FieldError>& errors) {
  json doc;
  if (v.is_string()) {
    const auto text = floaters::builtin_floater_text(v.get<std::string>());
    if (!text) {
      errors.push_back({field, v.dump(),
                        "a built-in floater id (" + floaters::builtin_floater_ids() +
                            ") or an inline floater definition (docs/floater.md)"});
      return std::nullopt;
    }
    doc = json::parse(*text);
  } else if (v.is_object()) {
    doc = v;
  } else {
    errors.push_back(
        {field, short_dump(v), "a built-in floater id or an inline floater definition"});
    return std::nullopt;
  }
  auto parsed = floaters::parse_floater(doc, field);
  if (!parsed.ok()) {
    for (const auto& e : parsed.errors) errors.push_back({field, "(definition)", e});
    return std::nullopt;
  }
  return std::make_pair(doc, *parsed.value);
}

// Box-Muller on a fixed generator: the same noise on every platform for a seed.
std::vector<double> gaussian_noise(std::size_t n, double sigma, std::uint64_t seed) {
  std::mt19937_64 gen(seed);
  std::vector<double> out(n);
  const double two_pi = 6.283185307179586;
  for (std::size_t i = 0; i < n; i += 2) {
    const double u1 = (static_cast<double>(gen() >> 11) + 1.0) * 0x1.0p-53;
    const double u2 = static_cast<double>(gen() >> 11) * 0x1.0p-53;
    const double r = std::sqrt(-2.0 * std::log(u1));
    out[i] = sigma * r * std::cos(two_pi * u2);
    if (i + 1 < n) out[i + 1] = sigma * r * std::sin(two_pi * u2);
  }
  return out;
}

io::TimeSeriesTable table_of(const sim::RunOutput& out) {
  io::TimeSeriesTable t;
  for (std::size_t k = 0; k < out.samples(); ++k) t.time.push_back(out.start_time + k * out.dt);
  t.channels = out.names;
  t.columns = out.channels;
  return t;
}

// A measured record: {"csv": PATH} or {"simulate": FLOATER, "noise": {"std", "seed"}}.
std::optional<io::TimeSeriesTable> read_measured(
    const json& v, const std::string& field, const cases::CaseSpec* run_case,
    const std::optional<std::filesystem::path>& base_dir, std::vector<FieldError>& errors) {
  Fields f(v, field, errors);
  if (!v.is_object()) return std::nullopt;
  const json* csv = f.get("csv");
  const json* simulate = f.get("simulate");
  const json* noise = f.get("noise");
  f.finish();
  if ((csv != nullptr) == (simulate != nullptr)) {
    f.add("", short_dump(v), "one of {\"csv\": PATH} or {\"simulate\": FLOATER}");
    return std::nullopt;
  }
  io::TimeSeriesTable table;
  if (csv != nullptr) {
    if (noise != nullptr) f.add("noise", short_dump(*noise), "only with \"simulate\"");
    if (!csv->is_string()) {
      f.add("csv", short_dump(*csv), "a path to a CSV file (docs/offline-tools.md format)");
      return std::nullopt;
    }
    if (!base_dir) {
      f.add("csv", csv->dump(),
            "a record inline is not supported here: files need the offline command");
      return std::nullopt;
    }
    const std::filesystem::path p = std::filesystem::path(csv->get<std::string>()).is_absolute()
                                        ? std::filesystem::path(csv->get<std::string>())
                                        : *base_dir / csv->get<std::string>();
    try {
      table = io::read_csv(p);
      io::uniform_step(table, p.string());
    } catch (const std::exception& e) {
      f.add("csv", csv->dump(),
            std::string("a readable, uniformly sampled CSV record (") + e.what() + ")");
      return std::nullopt;
    }
    return table;
  }
  if (run_case == nullptr) return std::nullopt;  // the case had errors, reported already
  const auto floater = read_floater(*simulate, f.field("simulate"), errors);
  if (!floater) return std::nullopt;
  double sigma = 0.0;
  std::uint64_t seed = 1;
  if (noise != nullptr) {
    Fields nf(*noise, f.field("noise"), errors);
    sigma = nf.number("std", ">= 0 (standard deviation of Gaussian noise added to every sample)")
                .value_or(0.0);
    if (sigma < 0.0) nf.add("std", num(sigma), ">= 0");
    const json* s = nf.get("seed");
    if (s != nullptr) {
      if (!s->is_number_integer() || s->get<long long>() < 0) {
        nf.add("seed", short_dump(*s), "an integer >= 0");
      } else {
        seed = static_cast<std::uint64_t>(s->get<long long>());
      }
    }
    nf.finish();
  }
  cases::CaseSpec c = *run_case;
  c.floater = floater->second.id.empty() ? "measured" : floater->second.id;
  c.floater_definition = floaters::to_json(floater->second).dump();
  try {
    table = table_of(sim::run_case(c));
  } catch (const std::exception& e) {
    f.add("simulate", "(definition)",
          std::string("a floater whose run succeeds (") + e.what() + ")");
    return std::nullopt;
  }
  if (sigma > 0.0) {
    for (std::size_t i = 0; i < table.columns.size(); ++i) {
      const auto n = gaussian_noise(table.size(), sigma, seed + i);
      for (std::size_t k = 0; k < table.size(); ++k) table.columns[i][k] += n[k];
    }
  }
  return table;
}

// Linear interpolation of a column at t (t inside the table's time range).
double interpolate(const io::TimeSeriesTable& t, std::size_t column, double time) {
  const auto& x = t.time;
  auto it = std::lower_bound(x.begin(), x.end(), time);
  if (it == x.end()) return t.columns[column].back();
  std::size_t j = static_cast<std::size_t>(it - x.begin());
  if (j == 0 || *it == time) return t.columns[column][j];
  const double a = (time - x[j - 1]) / (x[j] - x[j - 1]);
  return (1.0 - a) * t.columns[column][j - 1] + a * t.columns[column][j];
}

// The simulation's sample times: 0, dt, ..., every sample a run of the case has.
std::size_t case_samples(const cases::CaseSpec& c) {
  return static_cast<std::size_t>(std::floor(c.duration * c.output_rate_hz + 1e-9)) + 1;
}

const char* kMotionChannels[] = {"surge", "sway", "heave", "roll", "pitch", "yaw"};

}  // namespace

std::size_t simulated_samples(const cases::CaseSpec& c) { return case_samples(c); }

cases::ParseResult<CalibrationSpec> parse_calibration_spec(
    const json& doc, const std::optional<std::filesystem::path>& base_dir) {
  cases::ParseResult<CalibrationSpec> result;
  auto& errors = result.errors;
  CalibrationSpec spec;
  Fields top(doc, "", errors);
  if (!doc.is_object()) return result;
  spec.name = top.string("name").value_or("calibration");

  // Base floater.
  bool floater_ok = false;
  if (const json* f = top.get("floater")) {
    if (auto read = read_floater(*f, "floater", errors)) {
      spec.base_document = read->first;
      spec.base = read->second;
      floater_ok = true;
    }
  } else {
    top.add("floater", "",
            "a built-in floater id or an inline floater definition (docs/floater.md)");
  }
  spec.calibrated_id = top.string("calibrated_id").value_or(spec.base.id + "-cal");
  if (floaters::find_builtin_floater(spec.calibrated_id) != nullptr) {
    top.add("calibrated_id", as_json_text(spec.calibrated_id),
            "an id that is not a built-in floater's (the calibrated floater is a new one)");
  }

  // Solver settings.
  if (const json* s = top.get("solver")) {
    Fields sf(*s, "solver", errors);
    auto& o = spec.solver;
    if (const json* v = sf.get("max_iterations")) {
      if (!v->is_number_integer() || v->get<long long>() < 1 || v->get<long long>() > 10000)
        sf.add("max_iterations", short_dump(*v), "an integer in [1, 10000]");
      else
        o.max_iterations = v->get<int>();
    }
    if (const json* v = sf.get("threads")) {
      if (!v->is_number_integer() || v->get<long long>() < 0 || v->get<long long>() > 256)
        sf.add("threads", short_dump(*v), "an integer in [0, 256] (0 = the machine's cores)");
      else
        o.threads = v->get<int>();
    }
    auto positive = [&](const char* key, double& target, const char* allowed) {
      if (auto v = sf.number(key, allowed)) {
        if (*v > 0.0)
          target = *v;
        else
          sf.add(key, num(*v), allowed);
      }
    };
    positive("function_tolerance", o.function_tolerance, "> 0");
    positive("gradient_tolerance", o.gradient_tolerance, "> 0");
    positive("parameter_tolerance", o.parameter_tolerance, "> 0");
    positive("relative_step", o.relative_step, "> 0 (step = relative_step * scale)");
    positive("max_wall_seconds", o.max_wall_seconds, "> 0 s");
    positive("rank_tolerance", o.rank_tolerance, "> 0 (a fraction of the largest eigenvalue)");
    sf.finish();
  }

  // Parameters.
  std::set<std::string> paths;
  const json* ps = top.get("parameters");
  if (ps == nullptr || !ps->is_array() || ps->empty()) {
    top.add("parameters", ps ? short_dump(*ps) : "",
            "a non-empty array of {path, lower, upper, initial, scale}");
  }
  for (std::size_t i = 0; ps && ps->is_array() && i < ps->size(); ++i) {
    const std::string at = "parameters[" + std::to_string(i) + "]";
    Fields pf((*ps)[i], at, errors);
    Parameter p;
    const auto text = pf.string("path", true);
    const auto initial = pf.number("initial", "a finite number in [lower, upper]");
    const auto lower = pf.number("lower", "a finite number (the lower bound)", true);
    const auto upper = pf.number("upper", "a finite number (the upper bound)", true);
    const auto scale = pf.number("scale", "> 0 (the parameter's typical size)");
    const auto step = pf.number("step", "> 0 and below (upper - lower) / 2");
    pf.finish();
    if (!text) continue;
    try {
      p.path = parse_parameter_path(*text);
    } catch (const std::exception& e) {
      pf.add("path", as_json_text(*text), e.what());
      continue;
    }
    if (!paths.insert(*text).second) {
      pf.add("path", as_json_text(*text), "a path no other parameter has");
      continue;
    }
    if (!floater_ok) continue;
    std::optional<double> in_doc;
    try {
      in_doc = read_parameter(spec.base_document, p.path);
    } catch (const std::exception& e) {
      pf.add("path", as_json_text(*text),
             std::string("a path to a number of the floater definition: ") + e.what());
      continue;
    }
    {  // a field the floater schema does not know (caught before "initial is missing")
      json trial = spec.base_document;
      write_parameter(trial, p.path, lower.value_or(0.0));
      const auto read = floaters::parse_floater(trial, "floater");
      std::string unknown;
      for (const auto& e : read.errors)
        if (e.find("is not a known field") != std::string::npos) unknown = e;
      if (!unknown.empty()) {
        pf.add("path", as_json_text(*text),
               "a field of the floater schema (docs/floater.md): " + unknown);
        continue;
      }
    }
    if (p.path.steps.back().key == "segments" || p.path.steps.back().key == "name") {
      pf.add("path", as_json_text(*text), "a path to a real-valued field (segments is an integer)");
      continue;
    }
    if (!initial && !in_doc) {
      pf.add("initial", "", "required: the floater definition does not give " + *text);
      continue;
    }
    if (!lower || !upper) continue;
    p.initial = initial ? *initial : *in_doc;
    p.lower = *lower;
    p.upper = *upper;
    if (!(p.lower < p.upper)) {
      pf.add("upper", num(p.upper), "> lower = " + num(p.lower));
      continue;
    }
    if (p.initial < p.lower || p.initial > p.upper) {
      pf.add(initial ? "initial" : "lower", num(initial ? p.initial : p.lower),
             "bounds that contain the initial value: " + *text + " = " + num(p.initial) +
                 " must be within [lower, upper] = [" + num(p.lower) + ", " + num(p.upper) + "]");
      continue;
    }
    if (scale && *scale <= 0.0) {
      pf.add("scale", num(*scale), "> 0 (the parameter's typical size)");
      continue;
    }
    p.scale = scale ? *scale : (p.initial != 0.0 ? std::abs(p.initial) : p.upper - p.lower);
    p.step = step ? *step : spec.solver.relative_step * p.scale;
    if (!(p.step > 0.0) || p.step >= 0.5 * (p.upper - p.lower)) {
      pf.add("step", num(p.step), "> 0 and below (upper - lower) / 2");
      continue;
    }
    // The reader must accept the initial value and both bounds.
    for (const auto& [what, value] : {std::pair<const char*, double>{"initial", p.initial},
                                      {"lower", p.lower},
                                      {"upper", p.upper}}) {
      json trial = spec.base_document;
      write_parameter(trial, p.path, value);
      const auto read = floaters::parse_floater(trial, "floater");
      if (!read.ok()) {
        const std::string& e = read.errors.front();
        if (e.find("is not a known field") != std::string::npos) {
          pf.add("path", as_json_text(*text),
                 "a field of the floater schema (docs/floater.md): " + e);
        } else {
          pf.add(what, num(value), "a value the floater reader accepts at " + *text + ": " + e);
        }
        break;
      }
    }
    spec.parameters.push_back(p);
  }

  // Targets.
  std::vector<std::string> canonical;  // of spec.cases, to run equal cases once
  const json* ts = top.get("targets");
  if (ts == nullptr || !ts->is_array() || ts->empty()) {
    top.add("targets", ts ? short_dump(*ts) : "", "a non-empty array of targets");
  }
  for (std::size_t i = 0; ts && ts->is_array() && i < ts->size(); ++i) {
    const std::string at = "targets[" + std::to_string(i) + "]";
    Fields tf((*ts)[i], at, errors);
    Target t;
    t.name = tf.string("name").value_or(at);
    const auto type = tf.string("type", true);
    const json* case_doc = tf.get("case");
    const json* measured = tf.get("measured");
    const auto value = tf.number("value", "a finite number (the measured feature)");
    const auto weight = tf.number("weight", "> 0");
    const json* uncertainty = tf.get("uncertainty");
    const json* channels = tf.get("channels");
    const json* window = tf.get("window");
    const auto channel = tf.string("channel");
    const json* decay = tf.get("decay");
    const auto amplitude =
        tf.number("amplitude", "a finite number (the damping ratio's amplitude)");
    tf.finish();
    if (!type) continue;
    if (*type == "record") {
      t.type = TargetType::kRecord;
    } else if (*type == "natural_period") {
      t.type = TargetType::kNaturalPeriod;
    } else if (*type == "damping_ratio") {
      t.type = TargetType::kDampingRatio;
    } else {
      tf.add("type", as_json_text(*type),
             "one of \"record\", \"natural_period\", \"damping_ratio\"");
      continue;
    }
    const bool record = t.type == TargetType::kRecord;
    if (weight) {
      if (*weight <= 0.0)
        tf.add("weight", num(*weight), "> 0");
      else
        t.weight = *weight;
    }
    // The case, with the base floater (so its checks see a floater).
    std::optional<cases::CaseSpec> run_case;
    if (case_doc == nullptr) {
      tf.add("case", "",
             "a case object (docs/cases.md) without \"floater\": the calibration supplies it");
    } else if (!case_doc->is_object()) {
      tf.add("case", short_dump(*case_doc), "a case object (docs/cases.md)");
    } else if (case_doc->contains("floater")) {
      tf.add("case.floater", short_dump((*case_doc)["floater"]),
             "left out: the calibration runs the case with its candidate floater");
    } else if (floater_ok) {
      json c = *case_doc;
      c["floater"] = spec.base_document;
      const auto files =
          base_dir ? cases::files_relative_to(base_dir->string()) : cases::FileReader{};
      auto parsed = cases::Catalog::builtin().parse(c.dump(), files);
      if (!parsed.ok()) {
        for (auto e : parsed.errors) {
          e.field = at + ".case." + e.field;
          errors.push_back(e);
        }
      } else {
        run_case = *parsed.value;
      }
    }
    // The measurement.
    std::optional<io::TimeSeriesTable> table;
    if (measured != nullptr) {
      if (!record && value) tf.add("value", num(*value), "left out when \"measured\" is given");
      table = read_measured(*measured, at + ".measured", run_case ? &*run_case : nullptr, base_dir,
                            errors);
    } else if (record) {
      tf.add("measured", "", "a measured record: {\"csv\": PATH} or {\"simulate\": FLOATER}");
    } else if (!value) {
      tf.add("value", "", "the measured feature, or \"measured\": a record to compute it from");
    }
    if (!run_case) continue;
    const std::size_t samples = case_samples(*run_case);
    const double dt = 1.0 / run_case->output_rate_hz;
    if (record) {
      if (!table) continue;
      // Channels: as given, or every motion channel the record has.
      if (channels != nullptr) {
        if (!channels->is_array() || channels->empty()) {
          tf.add("channels", short_dump(*channels), "a non-empty array of channel names");
          continue;
        }
        for (const auto& c : *channels) {
          if (!c.is_string()) {
            tf.add("channels", short_dump(*channels), "an array of channel names (strings)");
            break;
          }
          t.channels.push_back(c.get<std::string>());
        }
      } else {
        for (const char* c : kMotionChannels) {
          if (table->find(c)) t.channels.push_back(c);
        }
      }
      bool channels_ok = !t.channels.empty();
      for (const auto& c : t.channels) {
        if (!table->find(c)) {
          std::string have;
          for (const auto& n : table->channels) have += (have.empty() ? "" : ", ") + n;
          tf.add("channels", as_json_text(c),
                 "a channel of the measured record (it has: " + have + ")");
          channels_ok = false;
        }
      }
      if (!channels_ok) continue;
      // Window: as given, or the whole overlap of record and simulation.
      const double sim_end = (samples - 1) * dt;
      t.window_start = std::max(0.0, table->time.front());
      t.window_end = std::min(sim_end, table->time.back());
      if (window != nullptr) {
        if (!window->is_array() || window->size() != 2 || !(*window)[0].is_number() ||
            !(*window)[1].is_number() ||
            !((*window)[0].get<double>() < (*window)[1].get<double>())) {
          tf.add("window", short_dump(*window), "[start, end] in seconds with start < end");
          continue;
        }
        const double a = (*window)[0].get<double>(), b = (*window)[1].get<double>();
        if (a < std::max(0.0, table->time.front()) - 1e-9 || b > t.window_end + 1e-9) {
          tf.add("window", short_dump(*window),
                 "inside both the measured record [" + num(table->time.front()) + ", " +
                     num(table->time.back()) + "] s and the simulation [0, " + num(sim_end) +
                     "] s");
          continue;
        }
        t.window_start = a;
        t.window_end = b;
      }
      // Uncertainty: one number, or one per channel.
      t.uncertainties.assign(t.channels.size(), 1.0);
      if (uncertainty != nullptr) {
        bool ok = true;
        for (std::size_t c = 0; c < t.channels.size(); ++c) {
          const json* u = uncertainty->is_object() && uncertainty->contains(t.channels[c])
                              ? &(*uncertainty)[t.channels[c]]
                              : uncertainty;
          if (!u->is_number() || !(u->get<double>() > 0.0)) {
            tf.add("uncertainty", short_dump(*uncertainty),
                   "> 0, or an object with a value > 0 for every channel");
            ok = false;
            break;
          }
          t.uncertainties[c] = u->get<double>();
        }
        if (!ok) continue;
      }
      // The measured channels on the simulation's times in the window.
      const std::size_t first = static_cast<std::size_t>(std::ceil(t.window_start / dt - 1e-9));
      const std::size_t last =
          std::min(samples - 1, static_cast<std::size_t>(std::floor(t.window_end / dt + 1e-9)));
      t.window_start = first * dt;
      t.window_end = last * dt;
      bool finite = true;
      for (const auto& c : t.channels) {
        const std::size_t col = *table->find(c);
        std::vector<double> m;
        for (std::size_t k = first; k <= last; ++k) m.push_back(interpolate(*table, col, k * dt));
        for (double x : m) finite = finite && std::isfinite(x);
        t.measured.push_back(std::move(m));
      }
      if (!finite) {
        tf.add("measured", "(record)", "a record without NaN in the window's channels");
        continue;
      }
    } else {
      if (!channel) {
        tf.add("channel", "", "the channel whose decay is analysed (e.g. \"heave\")");
        continue;
      }
      t.channel = *channel;
      bool is_motion = false;
      for (const char* c : kMotionChannels) is_motion = is_motion || t.channel == c;
      if (!is_motion) {
        tf.add("channel", as_json_text(t.channel),
               "a motion channel: surge, sway, heave, roll, pitch, yaw");
        continue;
      }
      t.decay.equilibrium = 0.0;  // motions are relative to the static equilibrium
      if (decay != nullptr) {
        Fields df(*decay, at + ".decay", errors);
        if (auto v = df.number("equilibrium", "a finite number")) t.decay.equilibrium = *v;
        if (auto v = df.number("min_peak_fraction", "in (0, 1)")) t.decay.min_peak_fraction = *v;
        if (const json* v = df.get("skip_peaks")) {
          if (!v->is_number_integer() || v->get<long long>() < 0)
            df.add("skip_peaks", short_dump(*v), "an integer >= 0");
          else
            t.decay.skip_peaks = static_cast<std::size_t>(v->get<long long>());
        }
        if (const json* v = df.get("band_hz")) {
          if (!v->is_array() || v->size() != 2 || !(*v)[0].is_number() || !(*v)[1].is_number()) {
            df.add("band_hz", short_dump(*v), "[low, high] in Hz");
          } else {
            t.decay.band_low_hz = (*v)[0].get<double>();
            t.decay.band_high_hz = (*v)[1].get<double>();
          }
        }
        df.finish();
        try {
          t.decay.validate();
        } catch (const std::exception& e) {
          tf.add("decay", short_dump(*decay), e.what());
          continue;
        }
      }
      if (amplitude) {
        if (t.type != TargetType::kDampingRatio) {
          tf.add("amplitude", num(*amplitude), "only for a damping_ratio target");
          continue;
        }
        t.amplitude = *amplitude;
      }
      if (uncertainty != nullptr) {
        if (!uncertainty->is_number() || !(uncertainty->get<double>() > 0.0)) {
          tf.add("uncertainty", short_dump(*uncertainty),
                 "> 0 (in the feature's unit: s, or - for zeta)");
          continue;
        }
        t.uncertainty = uncertainty->get<double>();
      }
      if (value) {
        t.measured_value = *value;
      } else if (table) {
        const auto col = table->find(t.channel);
        if (!col) {
          tf.add("channel", as_json_text(t.channel), "a channel of the measured record");
          continue;
        }
        const auto r = analysis::analyse_decay(table->columns[*col],
                                               io::uniform_step(*table, "measured"), t.decay);
        if (!r.ok) {
          tf.add("measured", "(record)", "a record the decay analysis can read: " + r.message);
          continue;
        }
        t.measured_value = t.type == TargetType::kNaturalPeriod ? r.natural_period
                           : t.amplitude ? r.zeta_intercept + r.zeta_slope * *t.amplitude
                                         : r.mean_damping_ratio;
      } else {
        continue;
      }
      if (channels != nullptr)
        tf.add("channels", short_dump(*channels), "only for a record target");
      if (window != nullptr) tf.add("window", short_dump(*window), "only for a record target");
    }
    // Equal cases run once per evaluation.
    const std::string text = cases::canonical_text(*run_case);
    auto it = std::find(canonical.begin(), canonical.end(), text);
    t.case_index = static_cast<std::size_t>(it - canonical.begin());
    if (it == canonical.end()) {
      canonical.push_back(text);
      spec.cases.push_back(*run_case);
    }
    spec.targets.push_back(std::move(t));
  }
  top.finish();
  if (errors.empty()) result.value = std::move(spec);
  return result;
}

}  // namespace basintwin::calibration
