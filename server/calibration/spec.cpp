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
#include "engine/sim/run.hpp"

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
    case TargetType::kPair:
      return "pair";
    case TargetType::kPeakRatio:
      return "peak_ratio";
    case TargetType::kChannelRatio:
      return "channel_ratio";
  }
  return "unknown";
}

bool is_series(TargetType type) { return type == TargetType::kRecord || type == TargetType::kPair; }
bool is_pair_feature(TargetType type) {
  return type == TargetType::kPeakRatio || type == TargetType::kChannelRatio;
}

std::string to_string(PairPart part) {
  switch (part) {
    case PairPart::kOdd:
      return "odd";
    case PairPart::kEven:
      return "even";
    case PairPart::kEvenSub:
      return "even_sub";
    case PairPart::kEvenSuper:
      return "even_super";
    case PairPart::kCrest:
      return "crest";
    case PairPart::kTrough:
      return "trough";
  }
  return "unknown";
}

std::optional<PairPart> pair_part_from(const std::string& name) {
  for (PairPart p : {PairPart::kOdd, PairPart::kEven, PairPart::kEvenSub, PairPart::kEvenSuper,
                     PairPart::kCrest, PairPart::kTrough}) {
    if (to_string(p) == name) return p;
  }
  return std::nullopt;
}

std::string Series::label() const {
  return part == PairPart::kCrest || part == PairPart::kTrough ? channel
                                                               : channel + "." + to_string(part);
}

cases::CaseSpec trough_twin(const cases::CaseSpec& crest) {
  cases::CaseSpec t = crest;
  t.name = crest.name + "-trough";
  t.wave.phase_deg = std::fmod(crest.wave.phase_deg + 180.0, 360.0);
  return t;
}

const std::vector<double>* PairAnalysis::series(const std::string& channel, PairPart part) const {
  if (part == PairPart::kCrest || part == PairPart::kTrough) {
    const io::TimeSeriesTable& t = part == PairPart::kCrest ? crest : trough;
    const auto col = t.find(channel);
    return col ? &t.columns[*col] : nullptr;
  }
  for (const auto& c : decomposition.channels) {
    if (c.channel != channel) continue;
    switch (part) {
      case PairPart::kOdd:
        return &c.odd;
      case PairPart::kEven:
        return &c.even;
      case PairPart::kEvenSub:
        return &c.even_sub;
      case PairPart::kEvenSuper:
        return &c.even_super;
      default:
        return nullptr;
    }
  }
  return nullptr;
}

double PairAnalysis::peak(const std::string& channel, PairPart part) const {
  for (const auto& s : summary) {
    if (s.channel != channel) continue;
    for (const auto& p : s.parts) {
      if (p.part == to_string(part)) return p.peak.valid ? p.peak.peak : std::nan("");
    }
  }
  return std::nan("");
}

PairAnalysis analyse_pair(io::TimeSeriesTable crest, io::TimeSeriesTable trough) {
  PairAnalysis a;
  a.crest = std::move(crest);
  a.trough = std::move(trough);
  // As the server's HarmonicAnalyzer: every channel both records have, in the crest's order,
  // the default options (cut-off from the first wave gauge's odd spectrum), one thread.
  // Measured records may differ in length: both are trimmed to their common window (align;
  // a no-op for the simulated pair, whose records are equal in length).
  analysis::DecomposeOptions options;
  options.align = true;
  for (const auto& name : a.crest.channels) {
    if (a.trough.find(name)) options.channels.push_back(name);
  }
  if (options.channels.empty()) {
    throw std::invalid_argument("the crest and trough records share no channel");
  }
  a.decomposition = analysis::decompose_pair({"crest", &a.crest}, {"trough", &a.trough}, options);
  a.summary = analysis::summarize(a.decomposition);
  return a;
}

io::TimeSeriesTable table_of(const sim::RunOutput& out) {
  io::TimeSeriesTable t;
  for (std::size_t k = 0; k < out.samples(); ++k) t.time.push_back(out.start_time + k * out.dt);
  for (const auto& channel : out.channels) {
    t.channels.push_back(channel.name);
    t.columns.push_back(channel.samples);
  }
  return t;
}

Candidate make_candidate(const CalibrationSpec& spec, const std::vector<double>& values) {
  Candidate c{spec.base_document, {}};
  for (std::size_t i = 0; i < spec.parameters.size() && i < values.size(); ++i) {
    write_parameter(c.document, spec.parameters[i].path, values[i]);
    for (const auto& t : spec.parameters[i].tied) write_parameter(c.document, t, values[i]);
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
std::optional<std::pair<json, floaters::FloaterSpec>> read_floater(const json& v,
                                                                   const std::string& field,
                                                                   std::vector<FieldError>& errors,
                                                                   const SpecSources& sources) {
  json doc;
  if (v.is_string()) {
    const auto text = floaters::builtin_floater_text(v.get<std::string>());
    const auto known =
        text || !sources.floater ? std::nullopt : sources.floater(v.get<std::string>());
    if (!text && !known) {
      const std::string more = sources.floater_ids ? sources.floater_ids() : std::string();
      errors.push_back({field, v.dump(),
                        "a built-in floater id (" + floaters::builtin_floater_ids() + ")" +
                            (more.empty() ? "" : ", a floater this server knows (" + more + ")") +
                            " or an inline floater definition (docs/floater.md)"});
      return std::nullopt;
    }
    doc = text ? json::parse(*text) : *known;
  } else if (v.is_object()) {
    doc = v;
  } else {
    errors.push_back(
        {field, short_dump(v), "a built-in floater id or an inline floater definition"});
    return std::nullopt;
  }
  auto parsed = floaters::parse_floater(doc, field);
  if (!parsed.ok()) {
    errors.insert(errors.end(), parsed.errors.begin(), parsed.errors.end());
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

// The noise block of a simulated measurement: {"std": S, "seed": N}.
struct Noise {
  double sigma = 0.0;
  std::uint64_t seed = 1;
};
Noise read_noise(const json* noise, const std::string& field, std::vector<FieldError>& errors) {
  Noise n;
  if (noise == nullptr) return n;
  Fields nf(*noise, field, errors);
  n.sigma = nf.number("std", ">= 0 (standard deviation of Gaussian noise added to every sample)")
                .value_or(0.0);
  if (n.sigma < 0.0) nf.add("std", num(n.sigma), ">= 0");
  const json* s = nf.get("seed");
  if (s != nullptr) {
    if (!s->is_number_integer() || s->get<long long>() < 0) {
      nf.add("seed", short_dump(*s), "an integer >= 0");
    } else {
      n.seed = static_cast<std::uint64_t>(s->get<long long>());
    }
  }
  nf.finish();
  return n;
}

// The case run with the floater, plus the noise (channel i with the seed seed + i).
io::TimeSeriesTable simulate_record(const cases::CaseSpec& run_case,
                                    const floaters::FloaterSpec& floater, const Noise& noise) {
  cases::CaseSpec c = run_case;
  c.floater = floater.id.empty() ? "measured" : floater.id;
  c.floater_definition = floaters::to_json(floater).dump();
  io::TimeSeriesTable table = table_of(sim::run_case(c));
  if (noise.sigma > 0.0) {
    for (std::size_t i = 0; i < table.columns.size(); ++i) {
      const auto n = gaussian_noise(table.size(), noise.sigma, noise.seed + i);
      for (std::size_t k = 0; k < table.size(); ++k) table.columns[i][k] += n[k];
    }
  }
  return table;
}

// A CSV record named by a spec field (relative to base_dir).
std::optional<io::TimeSeriesTable> read_csv_record(
    const json& csv, Fields& f, const std::optional<std::filesystem::path>& base_dir) {
  if (!csv.is_string()) {
    f.add("csv", short_dump(csv), "a path to a CSV file (docs/offline-tools.md format)");
    return std::nullopt;
  }
  if (!base_dir) {
    f.add("csv", csv.dump(),
          "a file of the offline command; a server cannot read the client's files: give the "
          "record as {\"csv_text\": CSV} (basintwin calibrate inlines csv paths) or {\"run\": ID}");
    return std::nullopt;
  }
  const std::filesystem::path p = std::filesystem::path(csv.get<std::string>()).is_absolute()
                                      ? std::filesystem::path(csv.get<std::string>())
                                      : *base_dir / csv.get<std::string>();
  try {
    io::TimeSeriesTable table = io::read_csv(p);
    io::uniform_step(table, p.string());
    return table;
  } catch (const std::exception& e) {
    f.add("csv", csv.dump(),
          std::string("a readable, uniformly sampled CSV record (") + e.what() + ")");
    return std::nullopt;
  }
}

// A stored run's channels ({"run": ID}) through the spec's sources.
std::optional<io::TimeSeriesTable> read_stored_run(const json& id, Fields& f, const char* key,
                                                   const SpecSources& sources) {
  if (!id.is_number_integer() || id.get<long long>() < 1) {
    f.add(key, short_dump(id), "the id of a stored run (an integer >= 1)");
    return std::nullopt;
  }
  if (!sources.stored_run) {
    f.add(key, short_dump(id),
          "a record of a server: stored runs are named by id in a spec submitted to "
          "basintwin-server serve (offline: {\"csv\": PATH})");
    return std::nullopt;
  }
  try {
    io::TimeSeriesTable table = sources.stored_run(id.get<std::int64_t>());
    io::uniform_step(table, "run " + id.dump());
    return table;
  } catch (const std::exception& e) {
    f.add(key, short_dump(id),
          std::string("a SUCCEEDED stored run with channels (") + e.what() + ")");
    return std::nullopt;
  }
}

// A record's CSV given inline ({"csv_text": "time,surge\n0,0.1\n..."}).
std::optional<io::TimeSeriesTable> read_csv_text(const json& text, Fields& f) {
  if (!text.is_string()) {
    f.add("csv_text", short_dump(text), "the contents of a CSV record (a string)");
    return std::nullopt;
  }
  try {
    io::TimeSeriesTable table = io::parse_csv(text.get<std::string>(), "csv_text");
    io::uniform_step(table, "csv_text");
    return table;
  } catch (const std::exception& e) {
    f.add("csv_text", "(" + std::to_string(text.get<std::string>().size()) + " characters)",
          std::string("a uniformly sampled CSV record (") + e.what() + ")");
    return std::nullopt;
  }
}

// A measured record: {"csv": PATH}, {"csv_text": CSV}, {"run": ID} or {"simulate": FLOATER,
// "noise": {"std", "seed"}}. `deferred` is set for a simulation not run (a check only).
std::optional<io::TimeSeriesTable> read_measured(
    const json& v, const std::string& field, const cases::CaseSpec* run_case,
    const std::optional<std::filesystem::path>& base_dir, std::vector<FieldError>& errors,
    const SpecSources& sources, bool& deferred) {
  Fields f(v, field, errors);
  if (!v.is_object()) return std::nullopt;
  const json* csv = f.get("csv");
  const json* csv_text = f.get("csv_text");
  const json* run = f.get("run");
  const json* simulate = f.get("simulate");
  const json* noise = f.get("noise");
  f.finish();
  const int given =
      (csv != nullptr) + (csv_text != nullptr) + (run != nullptr) + (simulate != nullptr);
  if (given != 1) {
    f.add("", short_dump(v),
          "one of {\"csv\": PATH}, {\"csv_text\": CSV}, {\"run\": ID} or {\"simulate\": FLOATER}");
    return std::nullopt;
  }
  if (simulate == nullptr && noise != nullptr) {
    f.add("noise", short_dump(*noise), "only with \"simulate\"");
  }
  if (csv != nullptr) return read_csv_record(*csv, f, base_dir);
  if (csv_text != nullptr) return read_csv_text(*csv_text, f);
  if (run != nullptr) return read_stored_run(*run, f, "run", sources);
  if (run_case == nullptr) return std::nullopt;  // the case had errors, reported already
  const auto floater = read_floater(*simulate, f.field("simulate"), errors, sources);
  const Noise n = read_noise(noise, f.field("noise"), errors);
  if (!floater) return std::nullopt;
  if (!sources.simulate_measurements) {
    deferred = true;
    return std::nullopt;
  }
  try {
    return simulate_record(*run_case, floater->second, n);
  } catch (const std::exception& e) {
    f.add("simulate", "(definition)",
          std::string("a floater whose run succeeds (") + e.what() + ")");
    return std::nullopt;
  }
}

// A measured crest/trough pair: {"crest": RECORD, "trough": RECORD} (each a record as above)
// or {"simulate": FLOATER, "noise": {...}}: both twins run with that floater, the trough's
// noise from its own seeds (seed + 1000003 + i), so the two records' noise is independent.
std::optional<std::pair<io::TimeSeriesTable, io::TimeSeriesTable>> read_measured_pair(
    const json& v, const std::string& field, const cases::CaseSpec* crest_case,
    const std::optional<std::filesystem::path>& base_dir, std::vector<FieldError>& errors,
    const SpecSources& sources, bool& deferred) {
  Fields f(v, field, errors);
  if (!v.is_object()) return std::nullopt;
  const json* crest = f.get("crest");
  const json* trough = f.get("trough");
  const json* simulate = f.get("simulate");
  const json* noise = f.get("noise");
  const json* pair_ids = f.get("pair");
  const json* batch = f.get("batch");
  f.finish();
  const std::string allowed =
      "a measured pair: {\"crest\": RECORD, \"trough\": RECORD} (each {\"csv\": PATH}, "
      "{\"csv_text\": CSV}, {\"run\": ID} or {\"simulate\": FLOATER}), {\"pair\": [CREST_ID, "
      "TROUGH_ID]}, {\"batch\": ID} or {\"simulate\": FLOATER, \"noise\": {...}}";
  const int given = (crest != nullptr || trough != nullptr) + (simulate != nullptr) +
                    (pair_ids != nullptr) + (batch != nullptr);
  if (given > 1) {
    f.add("", short_dump(v), allowed + ": only one of them, not both");
    return std::nullopt;
  }
  if (pair_ids != nullptr || batch != nullptr) {
    if (noise != nullptr) f.add("noise", short_dump(*noise), "only with \"simulate\"");
    json ids = json::array();
    if (pair_ids != nullptr) {
      if (!pair_ids->is_array() || pair_ids->size() != 2) {
        f.add("pair", short_dump(*pair_ids), "[CREST_RUN_ID, TROUGH_RUN_ID] (two stored run ids)");
        return std::nullopt;
      }
      ids = *pair_ids;
    } else {
      if (!batch->is_number_integer() || batch->get<long long>() < 1) {
        f.add("batch", short_dump(*batch), "the id of a stored pair batch (an integer >= 1)");
        return std::nullopt;
      }
      if (!sources.stored_pair) {
        f.add("batch", short_dump(*batch),
              "a pair of a server: stored batches are named by id in a spec submitted to "
              "basintwin-server serve");
        return std::nullopt;
      }
      try {
        const auto [a, b] = sources.stored_pair(batch->get<std::int64_t>());
        ids = json::array({a, b});
      } catch (const std::exception& e) {
        f.add("batch", short_dump(*batch),
              std::string("a stored pair batch whose crest and trough runs SUCCEEDED (") +
                  e.what() + ")");
        return std::nullopt;
      }
    }
    const char* key = pair_ids != nullptr ? "pair" : "batch";
    auto a = read_stored_run(ids[0], f, key, sources);
    auto b = read_stored_run(ids[1], f, key, sources);
    if (!a || !b) return std::nullopt;
    return std::make_pair(std::move(*a), std::move(*b));
  }
  if (simulate != nullptr) {
    if (crest_case == nullptr) return std::nullopt;
    const auto floater = read_floater(*simulate, f.field("simulate"), errors, sources);
    const Noise n = read_noise(noise, f.field("noise"), errors);
    if (!floater) return std::nullopt;
    if (!sources.simulate_measurements) {
      deferred = true;
      return std::nullopt;
    }
    try {
      Noise nt = n;
      nt.seed = n.seed + 1000003;
      return std::make_pair(simulate_record(*crest_case, floater->second, n),
                            simulate_record(trough_twin(*crest_case), floater->second, nt));
    } catch (const std::exception& e) {
      f.add("simulate", "(definition)",
            std::string("a floater whose runs succeed (") + e.what() + ")");
      return std::nullopt;
    }
  }
  if (noise != nullptr) f.add("noise", short_dump(*noise), "only with \"simulate\"");
  if (crest == nullptr || trough == nullptr) {
    f.add(crest == nullptr ? "crest" : "trough", "", allowed);
    return std::nullopt;
  }
  std::optional<cases::CaseSpec> trough_case;
  if (crest_case != nullptr) trough_case = trough_twin(*crest_case);
  bool deferred_a = false, deferred_b = false;
  auto a =
      read_measured(*crest, f.field("crest"), crest_case, base_dir, errors, sources, deferred_a);
  auto b = read_measured(*trough, f.field("trough"), trough_case ? &*trough_case : nullptr,
                         base_dir, errors, sources, deferred_b);
  if ((deferred_a || a) && (deferred_b || b) && (deferred_a || deferred_b)) {
    deferred = true;
    return std::nullopt;
  }
  if (!a || !b) return std::nullopt;
  return std::make_pair(std::move(*a), std::move(*b));
}

// Linear interpolation of y(x) at t (t inside x's range).
double interpolate(const std::vector<double>& x, const std::vector<double>& y, double time) {
  auto it = std::lower_bound(x.begin(), x.end(), time);
  if (it == x.end()) return y.back();
  std::size_t j = static_cast<std::size_t>(it - x.begin());
  if (j == 0 || *it == time) return y[j];
  const double a = (time - x[j - 1]) / (x[j] - x[j - 1]);
  return (1.0 - a) * y[j - 1] + a * y[j];
}

// The simulation's sample times: 0, dt, ..., every sample a run of the case has.
std::size_t case_samples(const cases::CaseSpec& c) {
  return static_cast<std::size_t>(std::floor(c.duration * c.output_rate_hz + 1e-9)) + 1;
}

const char* kMotionChannels[] = {"surge", "sway", "heave", "roll", "pitch", "yaw"};

}  // namespace

std::size_t simulated_samples(const cases::CaseSpec& c) { return case_samples(c); }

cases::ParseResult<CalibrationSpec> parse_calibration_spec(
    const json& doc, const std::optional<std::filesystem::path>& base_dir,
    const SpecSources& sources) {
  cases::ParseResult<CalibrationSpec> result;
  auto& errors = result.errors;
  CalibrationSpec spec;
  Fields top(doc, "", errors);
  if (!doc.is_object()) return result;
  spec.name = top.string("name").value_or("calibration");

  // Base floater.
  bool floater_ok = false;
  if (const json* f = top.get("floater")) {
    if (auto read = read_floater(*f, "floater", errors, sources)) {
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
    const json* tied = pf.get("tied");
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
        if (e.kind == cases::FieldError::Kind::kUnknownField) unknown = e.message();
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
    if (tied != nullptr) {
      bool ok = tied->is_array() && !tied->empty();
      if (!ok) pf.add("tied", short_dump(*tied), "a non-empty array of parameter paths");
      for (std::size_t k = 0; ok && k < tied->size(); ++k) {
        const json& tp = (*tied)[k];
        const std::string tf_name = "tied[" + std::to_string(k) + "]";
        if (!tp.is_string()) {
          pf.add(tf_name, short_dump(tp), "a parameter path (a string)");
          ok = false;
          break;
        }
        try {
          const ParameterPath path = parse_parameter_path(tp.get<std::string>());
          read_parameter(spec.base_document, path);
          json trial = spec.base_document;
          write_parameter(trial, path, lower.value_or(0.0));
          for (const auto& e : floaters::parse_floater(trial, "floater").errors) {
            if (e.kind == cases::FieldError::Kind::kUnknownField)
              throw std::invalid_argument("a field of the floater schema (docs/floater.md): " +
                                          e.message());
          }
          if (!paths.insert(path.text).second)
            throw std::invalid_argument("a path no other parameter has (nor this one)");
          p.tied.push_back(path);
        } catch (const std::exception& e) {
          pf.add(tf_name, tp.dump(),
                 std::string("a path to a number of the floater definition: ") + e.what());
          ok = false;
        }
      }
      if (!ok) continue;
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
      for (const auto& t : p.tied) write_parameter(trial, t, value);
      const auto read = floaters::parse_floater(trial, "floater");
      if (!read.ok()) {
        const std::string e = read.errors.front().message();
        if (read.errors.front().kind == cases::FieldError::Kind::kUnknownField) {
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
  auto case_index = [&](const cases::CaseSpec& c) {
    const std::string text = cases::canonical_text(c);
    auto it = std::find(canonical.begin(), canonical.end(), text);
    const auto index = static_cast<std::size_t>(it - canonical.begin());
    if (it == canonical.end()) {
      canonical.push_back(text);
      spec.cases.push_back(c);
    }
    return index;
  };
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
    const json* parts = tf.get("parts");
    const auto part = tf.string("part");
    const auto reference_part = tf.string("reference_part");
    const auto reference_channel = tf.string("reference_channel");
    tf.finish();
    if (!type) continue;
    const std::pair<const char*, TargetType> kTypes[] = {
        {"record", TargetType::kRecord},
        {"natural_period", TargetType::kNaturalPeriod},
        {"damping_ratio", TargetType::kDampingRatio},
        {"pair", TargetType::kPair},
        {"peak_ratio", TargetType::kPeakRatio},
        {"channel_ratio", TargetType::kChannelRatio}};
    bool known = false;
    for (const auto& [n, tt] : kTypes) {
      if (*type == n) t.type = tt, known = true;
    }
    if (!known) {
      tf.add("type", as_json_text(*type),
             "one of \"record\", \"natural_period\", \"damping_ratio\", \"pair\", "
             "\"peak_ratio\", \"channel_ratio\"");
      continue;
    }
    const bool series = is_series(t.type);
    const bool pair = t.type == TargetType::kPair || is_pair_feature(t.type);
    const bool decay_feature =
        t.type == TargetType::kNaturalPeriod || t.type == TargetType::kDampingRatio;
    if (weight) {
      if (*weight <= 0.0)
        tf.add("weight", num(*weight), "> 0");
      else
        t.weight = *weight;
    }
    // Fields of other target types.
    const std::string type_text = as_json_text(*type);
    if (!series && channels != nullptr)
      tf.add("channels", short_dump(*channels), "only for a record or pair target");
    if (!series && window != nullptr)
      tf.add("window", short_dump(*window), "only for a record or pair target");
    if (t.type != TargetType::kPair && parts != nullptr)
      tf.add("parts", short_dump(*parts), "only for a pair target");
    if (!is_pair_feature(t.type)) {
      if (part)
        tf.add("part", as_json_text(*part), "only for a peak_ratio or channel_ratio target");
      if (reference_part)
        tf.add("reference_part", as_json_text(*reference_part), "only for a peak_ratio target");
      if (reference_channel)
        tf.add("reference_channel", as_json_text(*reference_channel),
               "only for a channel_ratio target");
    }
    if (!decay_feature && decay != nullptr)
      tf.add("decay", short_dump(*decay), "only for a natural_period or damping_ratio target");
    if (series && channel)
      tf.add("channel", as_json_text(*channel),
             "left out: a " + type_text + " target takes \"channels\"");
    if (t.type == TargetType::kChannelRatio && reference_part)
      tf.add("reference_part", as_json_text(*reference_part),
             "left out: a channel_ratio compares one part (\"part\") of two channels");
    if (t.type == TargetType::kPeakRatio && reference_channel)
      tf.add("reference_channel", as_json_text(*reference_channel),
             "left out: a peak_ratio compares two parts of one channel (use channel_ratio)");
    if (amplitude && t.type != TargetType::kDampingRatio)
      tf.add("amplitude", num(*amplitude), "only for a damping_ratio target");
    // The case, with the base floater (so its checks see a floater): an object, the name of a
    // catalogue case, or an object whose "catalog_case" names one and whose other fields
    // replace the catalogue case's.
    std::optional<cases::CaseSpec> run_case;
    std::optional<json> c;
    const auto& catalog = cases::Catalog::builtin();
    auto from_catalog = [&](const json& name, const std::string& field) -> std::optional<json> {
      const cases::CaseSpec* found =
          name.is_string() ? catalog.find_case(name.get<std::string>()) : nullptr;
      if (found == nullptr) {
        errors.push_back({field, short_dump(name),
                          "the name of a catalogue case (" + catalog.case_names() + ")"});
        return std::nullopt;
      }
      json j = cases::to_json(*found);
      j.erase("floater");
      j.erase("initial_offset");
      return j;
    };
    if (case_doc == nullptr) {
      tf.add("case", "",
             "a case object (docs/cases.md) without \"floater\" (the calibration supplies it), "
             "or the name of a catalogue case");
    } else if (case_doc->is_string()) {
      c = from_catalog(*case_doc, at + ".case");
    } else if (!case_doc->is_object()) {
      tf.add("case", short_dump(*case_doc),
             "a case object (docs/cases.md) or the name of a catalogue case");
    } else if (case_doc->contains("floater")) {
      tf.add("case.floater", short_dump((*case_doc)["floater"]),
             "left out: the calibration runs the case with its candidate floater");
    } else if (case_doc->contains("catalog_case")) {
      c = from_catalog((*case_doc)["catalog_case"], at + ".case.catalog_case");
      if (c) {
        json patch = *case_doc;
        patch.erase("catalog_case");
        c->merge_patch(patch);
      }
    } else {
      c = *case_doc;
    }
    if (c && floater_ok) {
      (*c)["floater"] = spec.base_document;
      const auto files =
          base_dir ? cases::files_relative_to(base_dir->string()) : cases::FileReader{};
      auto parsed = catalog.parse(c->dump(), files);
      if (!parsed.ok()) {
        for (auto e : parsed.errors) {
          e.field = at + ".case." + e.field;
          errors.push_back(e);
        }
      } else {
        run_case = *parsed.value;
      }
    }
    if (run_case && pair && run_case->wave.type == cases::WaveType::kStill) {
      tf.add("case.wave.type", "\"still\"",
             "a wave (focused, regular or components): a " + type_text +
                 " target runs the case and its trough twin (wave phase + 180 deg)");
      run_case.reset();
    }
    // The measurement.
    std::optional<io::TimeSeriesTable> table;
    std::optional<std::pair<io::TimeSeriesTable, io::TimeSeriesTable>> pair_tables;
    bool deferred = false;  // a simulated measurement not run (a check only)
    if (measured != nullptr) {
      if (!series && value) tf.add("value", num(*value), "left out when \"measured\" is given");
      if (pair)
        pair_tables =
            read_measured_pair(*measured, at + ".measured", run_case ? &*run_case : nullptr,
                               base_dir, errors, sources, deferred);
      else
        table = read_measured(*measured, at + ".measured", run_case ? &*run_case : nullptr,
                              base_dir, errors, sources, deferred);
    } else if (t.type == TargetType::kRecord) {
      tf.add("measured", "", "a measured record: {\"csv\": PATH} or {\"simulate\": FLOATER}");
    } else if (t.type == TargetType::kPair) {
      tf.add("measured", "",
             "a measured pair: {\"crest\": RECORD, \"trough\": RECORD} or {\"simulate\": FLOATER}");
    } else if (!value) {
      tf.add("value", "", "the measured feature, or \"measured\": a record to compute it from");
    }
    if (!run_case) continue;
    // The measured pair's decomposition, as the simulated pair's will be.
    std::optional<PairAnalysis> measured_pair;
    if (pair_tables) {
      try {
        measured_pair = analyse_pair(std::move(pair_tables->first), std::move(pair_tables->second));
      } catch (const std::exception& e) {
        tf.add("measured", "(pair)",
               std::string("a crest/trough pair the harmonic decomposition accepts: ") + e.what());
        continue;
      }
    }
    if (pair && measured != nullptr && !measured_pair && !deferred) continue;
    if (t.type == TargetType::kRecord && !table && !deferred) continue;
    // The channels the run of the case will have (for names given before any run).
    std::vector<std::string> run_channels;
    for (const auto& g : run_case->gauges) run_channels.push_back("eta." + g);
    for (const char* m : kMotionChannels) run_channels.push_back(m);
    for (std::size_t l = 0; l < spec.base.lines.size(); ++l) {
      const auto& name = spec.base.lines[l].name;
      run_channels.push_back("tension." + (name.empty() ? "ML" + std::to_string(l + 1) : name));
    }
    for (const char* f : {"force.Fx", "force.Fy", "force.Fz", "force.Mx", "force.My", "force.Mz"})
      run_channels.push_back(f);
    auto list = [](const std::vector<std::string>& names) {
      std::string have;
      for (const auto& n : names) have += (have.empty() ? "" : ", ") + n;
      return have;
    };
    const std::vector<std::string>& measured_channels = measured_pair
                                                            ? measured_pair->crest.channels
                                                        : table ? table->channels
                                                                : run_channels;
    auto has_channel = [&](const std::string& name) {
      return std::find(measured_channels.begin(), measured_channels.end(), name) !=
             measured_channels.end();
    };
    const char* where = measured_pair ? "a channel of the measured pair"
                        : table       ? "a channel of the measured record"
                                      : "a channel the case's runs record";
    const std::size_t samples = case_samples(*run_case);
    const double dt = 1.0 / run_case->output_rate_hz;
    if (series) {
      // Channels: as given, or every motion channel the measurement has.
      std::vector<std::string> names;
      if (channels != nullptr) {
        if (!channels->is_array() || channels->empty()) {
          tf.add("channels", short_dump(*channels), "a non-empty array of channel names");
          continue;
        }
        for (const auto& ch : *channels) {
          if (!ch.is_string()) {
            tf.add("channels", short_dump(*channels), "an array of channel names (strings)");
            break;
          }
          names.push_back(ch.get<std::string>());
        }
      } else {
        for (const char* m : kMotionChannels) {
          if (has_channel(m)) names.push_back(m);
        }
      }
      bool channels_ok = !names.empty();
      for (const auto& ch : names) {
        if (!has_channel(ch)) {
          tf.add("channels", as_json_text(ch),
                 std::string(where) + " (it has: " + list(measured_channels) + ")");
          channels_ok = false;
        }
      }
      if (!channels_ok) continue;
      // Parts (pairs): as given, or odd, even_sub and even_super.
      std::vector<PairPart> part_list;
      if (t.type == TargetType::kPair) {
        if (parts == nullptr) {
          part_list = {PairPart::kOdd, PairPart::kEvenSub, PairPart::kEvenSuper};
        } else if (!parts->is_array() || parts->empty()) {
          tf.add("parts", short_dump(*parts),
                 "a non-empty array of odd, even, even_sub, even_super, crest, trough");
          continue;
        } else {
          bool ok = true;
          for (const auto& p : *parts) {
            const auto pp = p.is_string() ? pair_part_from(p.get<std::string>()) : std::nullopt;
            if (!pp || std::find(part_list.begin(), part_list.end(), *pp) != part_list.end()) {
              tf.add("parts", short_dump(p),
                     "one of odd, even, even_sub, even_super (parts of the decomposition), "
                     "crest, trough (the records), each once");
              ok = false;
              break;
            }
            part_list.push_back(*pp);
          }
          if (!ok) continue;
        }
      } else {
        part_list = {PairPart::kCrest};
      }
      for (const auto& ch : names)
        for (PairPart p : part_list) t.series.push_back({ch, p});
      // Window: as given, or the whole overlap of measurement and simulation (a simulated
      // measurement not run yet has the simulation's times).
      const double sim_end = (samples - 1) * dt;
      const std::vector<double> sim_time{0.0, sim_end};
      const std::vector<double>& mtime = measured_pair ? measured_pair->decomposition.time
                                         : table       ? table->time
                                                       : sim_time;
      t.window_start = std::max(0.0, mtime.front());
      t.window_end = std::min(sim_end, mtime.back());
      if (window != nullptr) {
        if (!window->is_array() || window->size() != 2 || !(*window)[0].is_number() ||
            !(*window)[1].is_number() ||
            !((*window)[0].get<double>() < (*window)[1].get<double>())) {
          tf.add("window", short_dump(*window), "[start, end] in seconds with start < end");
          continue;
        }
        const double a = (*window)[0].get<double>(), b = (*window)[1].get<double>();
        if (a < std::max(0.0, mtime.front()) - 1e-9 || b > t.window_end + 1e-9) {
          tf.add("window", short_dump(*window),
                 std::string("inside both the measured ") + (measured_pair ? "pair" : "record") +
                     " [" + num(mtime.front()) + ", " + num(mtime.back()) +
                     "] s and the simulation [0, " + num(sim_end) + "] s");
          continue;
        }
        t.window_start = a;
        t.window_end = b;
      }
      // Uncertainty: one number, or an object by series label ("surge.even_sub") or channel.
      t.uncertainties.assign(t.series.size(), 1.0);
      if (uncertainty != nullptr) {
        bool ok = true;
        for (std::size_t k = 0; k < t.series.size(); ++k) {
          const json* u = uncertainty;
          if (uncertainty->is_object()) {
            u = uncertainty->contains(t.series[k].label())   ? &(*uncertainty)[t.series[k].label()]
                : uncertainty->contains(t.series[k].channel) ? &(*uncertainty)[t.series[k].channel]
                                                             : nullptr;
          }
          if (u == nullptr || !u->is_number() || !(u->get<double>() > 0.0)) {
            tf.add("uncertainty", short_dump(*uncertainty),
                   t.type == TargetType::kPair
                       ? "> 0, or an object with a value > 0 for every series (key "
                         "\"channel.part\", e.g. \"" +
                             t.series[k].label() + "\", or \"channel\")"
                       : "> 0, or an object with a value > 0 for every channel");
            ok = false;
            break;
          }
          t.uncertainties[k] = u->get<double>();
        }
        if (!ok) continue;
      }
      if (deferred) continue;  // checked; the measured series are the job's
      // The measured series on the simulation's times in the window.
      const std::size_t first = static_cast<std::size_t>(std::ceil(t.window_start / dt - 1e-9));
      const std::size_t last =
          std::min(samples - 1, static_cast<std::size_t>(std::floor(t.window_end / dt + 1e-9)));
      t.window_start = first * dt;
      t.window_end = last * dt;
      bool finite = true;
      for (const auto& se : t.series) {
        const std::vector<double>* y = measured_pair ? measured_pair->series(se.channel, se.part)
                                                     : &table->columns[*table->find(se.channel)];
        std::vector<double> m;
        for (std::size_t k = first; k <= last; ++k) m.push_back(interpolate(mtime, *y, k * dt));
        for (double x : m) finite = finite && std::isfinite(x);
        t.measured.push_back(std::move(m));
      }
      if (!finite) {
        tf.add("measured", measured_pair ? "(pair)" : "(record)",
               "a measurement without NaN in the window's channels");
        continue;
      }
    } else if (pair) {
      // A peak ratio of the pair's decomposition summary.
      const char* kFeatureParts = "one of odd, even, even_sub, even_super";
      auto feature_part = [&](const std::optional<std::string>& text, const char* key,
                              std::optional<PairPart> fallback) -> std::optional<PairPart> {
        if (!text) {
          if (!fallback) tf.add(key, "", std::string("required: ") + kFeatureParts);
          return fallback;
        }
        const auto p = pair_part_from(*text);
        if (!p || *p == PairPart::kCrest || *p == PairPart::kTrough) {
          tf.add(key, as_json_text(*text),
                 std::string(kFeatureParts) + " (a part of the decomposition summary)");
          return std::nullopt;
        }
        return p;
      };
      if (!channel) {
        tf.add("channel", "", std::string("required: ") + where + " (e.g. \"surge\")");
        continue;
      }
      t.channel = *channel;
      std::optional<PairPart> p, rp;
      if (t.type == TargetType::kPeakRatio) {
        p = feature_part(part, "part", std::nullopt);
        rp = feature_part(reference_part, "reference_part", PairPart::kOdd);
        t.reference_channel = t.channel;
        if (p && rp && *p == *rp) {
          tf.add("reference_part", as_json_text(to_string(*rp)),
                 "a part other than \"part\" (" + to_string(*p) + ")");
          continue;
        }
      } else {
        p = feature_part(part, "part", PairPart::kOdd);
        rp = p;
        if (!reference_channel) {
          tf.add("reference_channel", "",
                 std::string("required: the denominator's channel, ") + where +
                     " (e.g. \"tension.ML1\")");
          continue;
        }
        t.reference_channel = *reference_channel;
        if (t.reference_channel == t.channel) {
          tf.add("reference_channel", as_json_text(t.reference_channel),
                 "a channel other than \"channel\" (use peak_ratio for two parts of one channel)");
          continue;
        }
      }
      if (!p || !rp) continue;
      t.part = *p;
      t.reference_part = *rp;
      bool channels_ok = true;
      for (const auto& [key, name] : {std::pair<const char*, std::string>{"channel", t.channel},
                                      {"reference_channel", t.reference_channel}}) {
        if (t.type == TargetType::kPeakRatio && std::string(key) == "reference_channel") break;
        if (!has_channel(name)) {
          tf.add(key, as_json_text(name),
                 std::string(where) + " (it has: " + list(measured_channels) + ")");
          channels_ok = false;
        }
      }
      if (!channels_ok) continue;
      if (uncertainty != nullptr) {
        if (!uncertainty->is_number() || !(uncertainty->get<double>() > 0.0)) {
          tf.add("uncertainty", short_dump(*uncertainty), "> 0 (in the ratio's unit: -)");
          continue;
        }
        t.uncertainty = uncertainty->get<double>();
      }
      if (value) {
        t.measured_value = *value;
      } else if (measured_pair) {
        t.measured_value = measured_pair->peak(t.channel, t.part) /
                           measured_pair->peak(t.reference_channel, t.reference_part);
        if (!std::isfinite(t.measured_value)) {
          tf.add("measured", "(pair)",
                 "a pair whose peaks give a finite ratio (the denominator's peak is 0 or the "
                 "channel is negligible)");
          continue;
        }
      } else {
        continue;
      }
    } else {
      if (!channel) {
        tf.add("channel", "", "the channel whose decay is analysed (e.g. \"heave\")");
        continue;
      }
      t.channel = *channel;
      bool is_motion = false;
      for (const char* m : kMotionChannels) is_motion = is_motion || t.channel == m;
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
      if (amplitude) t.amplitude = *amplitude;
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
    }
    // Equal cases run once per evaluation.
    t.case_index = case_index(*run_case);
    if (pair) t.trough_case_index = case_index(trough_twin(*run_case));
    spec.targets.push_back(std::move(t));
  }
  top.finish();
  if (errors.empty()) result.value = std::move(spec);
  return result;
}

}  // namespace basintwin::calibration
