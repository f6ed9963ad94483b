#include "engine/cases/case_parser.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "engine/cases/derived.hpp"
#include "engine/cfd/tank.hpp"
#include "engine/floaters/catalog.hpp"
#include "engine/floaters/floater_parser.hpp"
#include "engine/io/csv.hpp"
#include "engine/waves/dispersion.hpp"
#include "engine/waves/pair_table.hpp"
#include "engine/waves/record_components.hpp"

namespace basintwin::cases {
namespace {

using io::format_number;
using io::ObjectReader;
using nlohmann::json;

constexpr std::array<std::pair<std::string_view, WaveType>, 4> kWaveTypes{
    {{"focused", WaveType::kFocused},
     {"regular", WaveType::kRegular},
     {"still", WaveType::kStill},
     {"components", WaveType::kComponents}}};
constexpr std::array<std::pair<std::string_view, DriverMode>, 4> kDriverModes{
    {{"free", DriverMode::kFree},
     {"prescribed", DriverMode::kPrescribed},
     {"fixed", DriverMode::kFixed},
     {"mooring_only", DriverMode::kMooringOnly}}};
constexpr std::array<std::pair<std::string_view, MotionDatum>, 2> kDatums{
    {{"equilibrium", MotionDatum::kEquilibrium}, {"design", MotionDatum::kDesign}}};
constexpr std::array<std::pair<std::string_view, SolverKind>, 2> kSolverKinds{
    {{"engine", SolverKind::kEngine}, {"openfoam", SolverKind::kOpenFoam}}};
constexpr std::array<std::pair<std::string_view, MotionType>, 2> kMotionTypes{
    {{"sinusoid", MotionType::kSinusoid}, {"table", MotionType::kTable}}};
constexpr std::array<std::pair<std::string_view, int>, 6> kDofs{
    {{"surge", 0}, {"sway", 1}, {"heave", 2}, {"roll", 3}, {"pitch", 4}, {"yaw", 5}}};

// A required field that an enum or a choice of fields stands for: reports it missing unless
// the field already has an error (a NaN in the text).
void require(ObjectReader& r, std::string_view key, const std::string& allowed) {
  if (!r.has(key) && !io::errors_touch(r.errors(), r.field(key))) r.error(key, "", allowed);
}

constexpr double kPi = 3.14159265358979323846;
// The components' frequency limit, as for the focused groups' f_max_hz [Hz].
constexpr double kMaxComponentHz = 5.0;
constexpr std::size_t kMaxComponents = 4096;
constexpr std::size_t kMaxMotionRows = 1'000'000;

// Reads the text of a file field with the caller's reader (none: the table must be inline).
std::optional<std::string> read_named_file(const FileReader& files, const std::string& field,
                                           const json& value, const std::string& inline_form,
                                           std::vector<FieldError>& errors) {
  if (!value.is_string() || value.get<std::string>().empty()) {
    errors.push_back({field, value.dump(), "a file path (a non-empty string)"});
    return std::nullopt;
  }
  if (!files) {
    errors.push_back({field, value.dump(),
                      "a file path only in a case file read by `basintwin-server simulate --spec` "
                      "(relative to the case file); a spec sent to the server cannot name a file: "
                      "give " +
                          inline_form + " inline"});
    return std::nullopt;
  }
  try {
    return files(value.get<std::string>());
  } catch (const std::exception& e) {
    errors.push_back({field, value.dump(), std::string("a readable file: ") + e.what()});
    return std::nullopt;
  }
}

// wave.components: [{frequency_hz | omega, amplitude, direction_deg, phase_deg}, ...]
void read_component_list(const json& list, std::vector<WaveComponentSpec>& out,
                         std::vector<FieldError>& errors) {
  if (!list.is_array() || list.empty()) {
    errors.push_back(
        {"wave.components", list.dump().substr(0, 80),
         "a non-empty array of {frequency_hz or omega, amplitude, direction_deg, phase_deg}"});
    return;
  }
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string path = "wave.components[" + std::to_string(i) + "]";
    if (!list[i].is_object()) {
      errors.push_back({path, list[i].dump(), "an object {frequency_hz or omega, amplitude, ...}"});
      continue;
    }
    ObjectReader cr(list[i], path, errors);
    const bool hz = cr.has("frequency_hz"), rad = cr.has("omega");
    const double f = cr.number("frequency_hz", 0.0, "0 < frequency_hz <= 5 Hz").value_or(0.0);
    const double w = cr.number("omega", 0.0, "0 < omega <= 10 pi rad/s").value_or(0.0);
    WaveComponentSpec c;
    if (hz == rad) {
      if (!io::errors_touch(errors, cr.field("frequency_hz")) &&
          !io::errors_touch(errors, cr.field("omega"))) {
        errors.push_back({cr.field(hz ? "omega" : "frequency_hz"),
                          hz ? list[i]["omega"].dump() : "",
                          "exactly one of frequency_hz [Hz] or omega [rad/s]"});
      }
    } else if (hz) {
      cr.check(f > 0.0 && f <= kMaxComponentHz, "frequency_hz", f, "0 < frequency_hz <= 5 Hz");
      c.omega = 2.0 * kPi * f;
    } else {
      cr.check(w > 0.0 && w <= 2.0 * kPi * kMaxComponentHz, "omega", w,
               "0 < omega <= 10 pi rad/s (5 Hz)");
      c.omega = w;
    }
    c.amplitude = cr.number("amplitude", std::nullopt, "amplitude >= 0 m").value_or(0.0);
    c.direction_deg = cr.number("direction_deg", 0.0, "-90 < direction_deg < 90").value_or(0.0);
    c.phase_deg = cr.number("phase_deg", 0.0, "-360 <= phase_deg <= 360").value_or(0.0);
    cr.finish();
    out.push_back(c);
  }
}

// wave.components_file: CSV with a header of frequency_hz or omega, amplitude and optionally
// direction_deg, phase_deg.
void read_component_file(const std::string& text, const std::string& path,
                         std::vector<WaveComponentSpec>& out, std::vector<FieldError>& errors) {
  const std::string field = "wave.components_file";
  const std::string value = "\"" + path + "\"";
  io::NumericTable table;
  try {
    table = io::parse_numeric_csv(text, path);
  } catch (const io::CsvError& e) {
    errors.push_back({field, value, std::string("a CSV file of components: ") + e.what()});
    return;
  }
  int col_hz = -1, col_omega = -1, col_amp = -1, col_dir = -1, col_phase = -1;
  for (std::size_t i = 0; i < table.columns.size(); ++i) {
    const std::string& n = table.columns[i];
    int* slot = n == "frequency_hz"    ? &col_hz
                : n == "omega"         ? &col_omega
                : n == "amplitude"     ? &col_amp
                : n == "direction_deg" ? &col_dir
                : n == "phase_deg"     ? &col_phase
                                       : nullptr;
    if (slot == nullptr) {
      errors.push_back(
          {field, value,
           "header column \"" + n + "\" is unknown" +
               ": columns frequency_hz or omega, amplitude, direction_deg, phase_deg"});
      return;
    }
    *slot = static_cast<int>(i);
  }
  if ((col_hz >= 0) == (col_omega >= 0) || col_amp < 0) {
    errors.push_back(
        {field, value,
         "a header with exactly one of frequency_hz [Hz] or omega [rad/s], and amplitude [m]"});
    return;
  }
  if (table.rows() == 0) {
    errors.push_back({field, value, "at least one component row"});
    return;
  }
  for (std::size_t r = 0; r < table.rows(); ++r) {
    auto cell = [&](int col) { return table.values[static_cast<std::size_t>(col)][r]; };
    WaveComponentSpec c;
    c.omega = col_hz >= 0 ? 2.0 * kPi * cell(col_hz) : cell(col_omega);
    c.amplitude = cell(col_amp);
    c.direction_deg = col_dir >= 0 ? cell(col_dir) : 0.0;
    c.phase_deg = col_phase >= 0 ? cell(col_phase) : 0.0;
    if (!(c.omega > 0.0 && c.omega <= 2.0 * kPi * kMaxComponentHz * (1.0 + 1e-12))) {
      errors.push_back({field, value,
                        "line " + std::to_string(r + 2) +
                            ": the frequency must be > 0 and <= 5 Hz (10 pi rad/s)"});
      return;
    }
    out.push_back(c);
  }
}

// wave.record: a measured elevation record turned into components by FFT.
void read_record(const json& rec, const CaseSpec& c, const FileReader& files,
                 std::vector<WaveComponentSpec>& out, std::vector<FieldError>& errors) {
  ObjectReader rr(rec, "wave.record", errors);
  if (!rec.is_object()) {
    errors.push_back(
        {"wave.record", rec.dump().substr(0, 80),
         "an object {file, channel} or {dt, elevation}, with x, y, f_min_hz, f_max_hz"});
    return;
  }
  std::vector<double> eta;
  double dt = 0.0;
  double first_time = 0.0;
  const json* file = rr.raw("file");
  const json* inline_eta = rr.raw("elevation");
  const std::optional<std::string> channel =
      rr.string("channel", std::string(), "a column of the file");
  const double given_dt = rr.number("dt", 0.0, "dt > 0 s").value_or(0.0);
  if ((file != nullptr) == (inline_eta != nullptr)) {
    errors.push_back({"wave.record", rec.dump().substr(0, 80),
                      "exactly one of file (a CSV: time, then the elevation column) or elevation "
                      "(an array of samples [m], with dt)"});
    rr.finish();
    return;
  }
  if (file != nullptr && rr.has("dt")) {
    errors.push_back({"wave.record.dt", rec["dt"].dump(),
                      "only with elevation: a file's time column gives the step"});
  }
  if (file != nullptr) {
    const auto text = read_named_file(files, "wave.record.file", *file,
                                      "the record as \"elevation\" [m] with \"dt\" [s]", errors);
    if (!text) {
      rr.finish();
      return;
    }
    try {
      const io::TimeSeriesTable t = io::parse_csv(*text, file->get<std::string>());
      dt = io::uniform_step(t, file->get<std::string>());
      std::size_t col = 0;
      if (channel && !channel->empty()) {
        const auto found = t.find(*channel);
        if (!found) throw std::runtime_error("it has no column " + *channel);
        col = *found;
      } else if (t.channels.size() != 1) {
        throw std::runtime_error("it has " + std::to_string(t.channels.size()) +
                                 " channels: name one with wave.record.channel");
      }
      eta = t.columns[col];
      first_time = t.time.front();
    } catch (const std::exception& e) {
      errors.push_back({"wave.record.file", file->dump(),
                        std::string("a uniformly sampled CSV record: ") + e.what()});
      rr.finish();
      return;
    }
  } else {
    if (!inline_eta->is_array()) {
      errors.push_back(
          {"wave.record.elevation", inline_eta->dump().substr(0, 80), "an array of numbers [m]"});
    } else {
      for (std::size_t i = 0; i < inline_eta->size(); ++i) {
        const json& v = (*inline_eta)[i];
        if (!v.is_number() || !std::isfinite(v.get<double>())) {
          const std::string at = "wave.record.elevation[" + std::to_string(i) + "]";
          if (!io::errors_touch(errors, at))
            errors.push_back({at, v.dump(), "a finite number [m]"});
          break;
        }
        eta.push_back(v.get<double>());
      }
    }
    dt = given_dt;
    rr.check(dt > 0.0, "dt", dt, "dt > 0 s (required with elevation)");
  }
  waves::RecordComponentsOptions o;
  o.x = rr.number("x", c.basin.floater_x, "the record's point x [m]").value_or(0.0);
  o.y = rr.number("y", c.basin.floater_y, "the record's point y [m]").value_or(0.0);
  o.direction_deg = rr.number("direction_deg", 0.0, "-90 < direction_deg < 90").value_or(0.0);
  o.start_time =
      rr.number("start_time", first_time, "the run time of the first sample [s]").value_or(0.0);
  o.f_min_hz = rr.number("f_min_hz", 0.0, "0 <= f_min_hz < f_max_hz").value_or(0.0);
  o.f_max_hz = rr.number("f_max_hz", kMaxComponentHz, "f_min_hz < f_max_hz <= 5 Hz")
                   .value_or(kMaxComponentHz);
  rr.check(o.f_max_hz > o.f_min_hz && o.f_max_hz <= kMaxComponentHz, "f_max_hz", o.f_max_hz,
           "f_min_hz < f_max_hz <= 5 Hz");
  o.depth = c.basin.depth;
  rr.finish();
  if (eta.size() < 4 || !(dt > 0.0)) {
    if (eta.size() < 4 && !io::errors_touch(errors, "wave.record")) {
      errors.push_back({"wave.record", "", "at least 4 samples"});
    }
    return;
  }
  const double span = dt * static_cast<double>(eta.size());
  if (span < c.duration * (1.0 - 1e-9)) {
    errors.push_back(
        {"wave.record", std::to_string(eta.size()) + " samples at dt = " + format_number(dt) + " s",
         "a record at least as long as the run (" + format_number(c.duration) +
             " s): its components repeat with the record's length " + format_number(span) + " s"});
    return;
  }
  try {
    for (const auto& l : waves::components_from_record(eta, dt, o)) {
      out.push_back({l.omega, l.amplitude, l.direction * 180.0 / kPi, l.phase * 180.0 / kPi});
    }
  } catch (const std::invalid_argument& e) {
    errors.push_back({"wave.record", "", e.what()});
  }
  if (out.empty() && errors.empty()) {
    errors.push_back(
        {"wave.record", "",
         "a band f_min_hz..f_max_hz that holds at least one frequency bin j / (N dt)"});
  }
}

// driver.motion: {type: sinusoid, dof, amplitude, period, phase_deg, ramp} or
// {type: table, table: [[t, surge, sway, heave, roll, pitch, yaw], ...] | file}.
void read_motion(const json& m, const FileReader& files, MotionSpec& motion,
                 std::vector<FieldError>& errors) {
  ObjectReader mr(m, "driver.motion", errors);
  if (!m.is_object()) {
    errors.push_back({"driver.motion", m.dump().substr(0, 80),
                      "an object with \"type\": \"sinusoid\" or \"table\""});
    return;
  }
  require(mr, "type", "required: \"sinusoid\" or \"table\"");
  motion.type = mr.enumeration<MotionType>("type", MotionType::kNone, kMotionTypes)
                    .value_or(MotionType::kNone);
  if (motion.type == MotionType::kSinusoid) {
    const json* dof = mr.raw("dof");
    bool found = false;
    if (dof != nullptr && dof->is_string()) {
      for (const auto& [n, i] : kDofs) {
        if (n == dof->get<std::string>()) {
          motion.dof = i;
          found = true;
        }
      }
    }
    if (!found && !io::errors_touch(errors, "driver.motion.dof")) {
      errors.push_back({"driver.motion.dof", dof ? dof->dump() : "",
                        "one of \"surge\" \"sway\" \"heave\" \"roll\" \"pitch\" \"yaw\""});
    }
    motion.amplitude = mr.number("amplitude", std::nullopt,
                                 "[m] for surge, sway, heave; [deg] for roll, pitch, yaw")
                           .value_or(0.0);
    motion.period = mr.number("period", std::nullopt, "0 < period <= 100 s").value_or(0.0);
    motion.phase_deg = mr.number("phase_deg", 0.0, "-360 <= phase_deg <= 360").value_or(0.0);
    motion.ramp = mr.number("ramp", 0.0, "0 <= ramp <= duration").value_or(0.0);
  } else if (motion.type == MotionType::kTable) {
    const json* table = mr.raw("table");
    const json* file = mr.raw("file");
    if ((table != nullptr) == (file != nullptr)) {
      errors.push_back(
          {"driver.motion", m.dump().substr(0, 80),
           "exactly one of table ([[time, surge, sway, heave, roll, pitch, yaw], ...]) or "
           "file (a CSV: time, then any of surge, sway, heave [m], roll, pitch, yaw [deg])"});
    } else if (table != nullptr) {
      if (!table->is_array()) {
        errors.push_back({"driver.motion.table", table->dump().substr(0, 80),
                          "an array of rows [time, surge, sway, heave, roll, pitch, yaw]"});
      } else {
        for (std::size_t i = 0; i < table->size(); ++i) {
          const json& row = (*table)[i];
          bool ok = row.is_array() && row.size() == 7;
          for (std::size_t j = 0; ok && j < 7; ++j)
            ok = row[j].is_number() && std::isfinite(row[j].get<double>());
          if (!ok) {
            const std::string at = "driver.motion.table[" + std::to_string(i) + "]";
            if (!io::errors_touch(errors, at)) {
              errors.push_back({at, row.dump().substr(0, 80),
                                "a row of 7 finite numbers [time s, surge, sway, heave m, roll, "
                                "pitch, yaw deg]"});
            }
            break;
          }
          motion.time.push_back(row[0].get<double>());
          for (int j = 0; j < 6; ++j) motion.values[j].push_back(row[j + 1].get<double>());
        }
      }
    } else {
      const auto text = read_named_file(files, "driver.motion.file", *file,
                                        "the motion as \"table\" rows", errors);
      if (text) {
        try {
          const io::TimeSeriesTable t = io::parse_csv(*text, file->get<std::string>());
          motion.time = t.time;
          for (auto& v : motion.values) v.assign(t.time.size(), 0.0);
          for (std::size_t c = 0; c < t.channels.size(); ++c) {
            int dof_index = -1;
            for (const auto& [n, i] : kDofs) {
              if (n == t.channels[c]) dof_index = i;
            }
            if (dof_index < 0) {
              throw std::runtime_error("column " + t.channels[c] +
                                       " is not one of surge, sway, heave, roll, pitch, yaw");
            }
            for (std::size_t r = 0; r < t.time.size(); ++r) {
              if (!std::isfinite(t.columns[c][r])) {
                throw std::runtime_error("column " + t.channels[c] + ", line " +
                                         std::to_string(r + 2) +
                                         ": a gap (a motion table must be complete)");
              }
            }
            motion.values[dof_index] = t.columns[c];
          }
        } catch (const std::exception& e) {
          errors.push_back(
              {"driver.motion.file", file->dump(), std::string("a motion CSV: ") + e.what()});
        }
      }
    }
  }
  mr.finish();
}

bool valid_name(const std::string& name) {
  static const std::regex pattern("[A-Za-z0-9][A-Za-z0-9_.-]{0,63}");
  return std::regex_match(name, pattern);
}

// The solver's rules: the OpenFOAM tank runs wave-only cases made by a paddle at a named
// resolution, unidirectional ones in 2D or 3D, spread or oblique ones in 3D (docs/cfd.md).
void check_solver(const CaseSpec& c, std::vector<FieldError>& errors) {
  auto add = [&](FieldError e) {
    if (!io::errors_touch(errors, e.field)) errors.push_back(std::move(e));
  };
  const SolverSpec& s = c.solver;
  if (s.kind != SolverKind::kOpenFoam) return;
  const auto mesh = cfd::parse_mesh_name(s.mesh);
  if (!mesh) {
    add({"solver.mesh", "\"" + s.mesh + "\"",
         "\"M<c>H<v>\": c cells per peak wavelength (" +
             std::to_string(cfd::kMinCellsPerWavelength) + ".." +
             std::to_string(cfd::kMaxCellsPerWavelength) + "), v cells per Hs (" +
             std::to_string(cfd::kMinCellsPerHs) + ".." + std::to_string(cfd::kMaxCellsPerHs) +
             "), e.g. \"M40H4\""});
  }
  if (s.dimensions != 2 && s.dimensions != 3) {
    add({"solver.dimensions", std::to_string(s.dimensions),
         "2 (a flume along x, for unidirectional seas) or 3 (the basin's width, for spread "
         "seas)"});
  }
  if (!(s.aspect >= cfd::kMinAspect && s.aspect <= cfd::kMaxAspect)) {
    add({"solver.aspect", format_number(s.aspect),
         format_number(cfd::kMinAspect) + " <= aspect <= " + format_number(cfd::kMaxAspect) +
             " (the 3D cells' dy / dx)"});
  }
  if (s.ranks < 1 || s.ranks > 64) add({"solver.ranks", std::to_string(s.ranks), "1..64"});
  if (s.flap != "moving" && s.flap != "emulated") {
    add({"solver.flap", "\"" + s.flap + "\"",
         "\"moving\" (the flap rotates about its hinge) or \"emulated\" (the fallback: "
         "the flap's velocity on a static inlet)"});
  }
  if (!(s.max_courant > 0.0 && s.max_courant <= 1.0)) {
    add({"solver.max_courant", format_number(s.max_courant), "0 < max_courant <= 1"});
  }
  const std::string tank = "with solver \"openfoam\"";
  if (c.floater) {
    add({"floater", "\"" + *c.floater + "\"",
         "none " + tank + ": the tank has no floater yet (drop \"floater\" for a wave-only run)"});
  }
  const WaveSpec& w = c.wave;
  if (w.type == WaveType::kStill) {
    add({"wave.type", "\"still\"", "a wave made by the paddle " + tank});
  } else if (w.generation == Generation::kIdeal) {
    add({"wave.generation", "\"ideal\"",
         "\"flap\" or \"flap2\" " + tank + ": the tank's flap needs a paddle signal"});
  }
  // A 2D flume takes unidirectional seas along x only; the 3D tank takes any.
  if (s.dimensions == 3) return;
  const std::string flume = tank + " and solver.dimensions 2";
  if (w.type == WaveType::kFocused && w.spreading_deg != 0.0) {
    add({"wave.spreading_deg", format_number(w.spreading_deg),
         "0 " + flume + ": a spread sea needs the 3D tank (\"dimensions\": 3)"});
  }
  if (w.type == WaveType::kRegular && w.direction_deg != 0.0) {
    add({"wave.direction_deg", format_number(w.direction_deg),
         "0 " + flume + ": an oblique sea needs the 3D tank (\"dimensions\": 3)"});
  }
  if (w.type == WaveType::kComponents) {
    for (std::size_t i = 0; i < w.components.size(); ++i) {
      if (w.components[i].direction_deg != 0.0) {
        add({"wave.components[" + std::to_string(i) + "].direction_deg",
             format_number(w.components[i].direction_deg),
             "0 " + flume + ": an oblique sea needs the 3D tank (\"dimensions\": 3)"});
      }
    }
  }
}

// Range rules shared by parsing and validate_case. Each failed rule adds one FieldError, unless
// its field already has one; a rule that needs another field's value (the basin's depth, tp,
// the duration) is checked only when that field read without error (`known`), so that a field
// that failed to read gives one error, not a cascade.
void check_case_ranges(const CaseSpec& c, std::vector<FieldError>& errors) {
  auto add = [&](FieldError e) {
    if (!io::errors_touch(errors, e.field)) errors.push_back(std::move(e));
  };
  auto fail = [&](const std::string& field, double value, const std::string& allowed) {
    add({field, format_number(value), allowed});
  };
  auto known = [&](std::initializer_list<std::string> fields) {
    for (const auto& f : fields) {
      if (io::errors_touch(errors, f)) return false;
    }
    return true;
  };
  const bool basin = known({"basin"});
  const BasinSpec& b = c.basin;
  if (!(c.duration > 0.0 && c.duration <= 3600.0))
    fail("duration", c.duration, "0 < duration <= 3600 s");
  if (!(c.output_rate_hz > 0.0 && c.output_rate_hz <= 2000.0)) {
    fail("output_rate_hz", c.output_rate_hz, "0 < output_rate_hz <= 2000 Hz");
  }
  const WaveSpec& w = c.wave;
  const double h = b.depth;
  if (!(w.phase_deg >= -360.0 && w.phase_deg <= 360.0)) {
    fail("wave.phase_deg", w.phase_deg, "-360 <= phase_deg <= 360 degrees");
  }
  if (w.type == WaveType::kFocused) {
    if (!basin && !(w.hs > 0.0)) {
      fail("wave.hs", w.hs, "hs > 0 m");
    } else if (basin && !(w.hs > 0.0 && w.hs <= 0.5 * h)) {
      fail("wave.hs", w.hs, "0 < hs <= half the basin depth (" + format_number(0.5 * h) + " m)");
    }
    if (!(w.tp > 0.0 && w.tp <= 30.0)) fail("wave.tp", w.tp, "0 < tp <= 30 s");
    if (!(w.gamma >= 1.0 && w.gamma <= 10.0)) fail("wave.gamma", w.gamma, "1 <= gamma <= 10");
    if (basin && !(w.focus_x >= 0.0 && w.focus_x <= b.length)) {
      fail("wave.focus_x", w.focus_x,
           "inside the basin: 0 <= focus_x <= " + format_number(b.length) + " m");
    }
    if (basin && !(w.focus_y >= 0.0 && w.focus_y <= b.width)) {
      fail("wave.focus_y", w.focus_y,
           "inside the basin: 0 <= focus_y <= " + format_number(b.width) + " m");
    }
    if (known({"duration"}) && !(w.focus_time >= 0.0 && w.focus_time <= c.duration)) {
      fail("wave.focus_time", w.focus_time,
           "within the run: 0 <= focus_time <= duration (" + format_number(c.duration) + " s)");
    }
    if (!(w.spreading_deg >= 0.0 && w.spreading_deg < 90.0)) {
      fail("wave.spreading_deg", w.spreading_deg, "0 <= spreading_deg < 90 degrees");
    }
    const bool spreading = known({"wave.spreading_deg"});
    if (spreading && w.spreading_deg == 0.0 && w.n_directions != 1) {
      fail("wave.n_directions", w.n_directions, "1 when spreading_deg = 0 (long-crested)");
    }
    if (spreading && w.spreading_deg > 0.0 && !(w.n_directions >= 3 && w.n_directions <= 181)) {
      fail("wave.n_directions", w.n_directions, "3 <= n_directions <= 181 when spreading_deg > 0");
    }
    if (w.tp > 0.0 && known({"wave.tp"})) {
      const double fp = 1.0 / w.tp;
      if (!(w.f_min_hz > 0.0 && w.f_min_hz < fp)) {
        fail("wave.f_min_hz", w.f_min_hz,
             "0 < f_min_hz < the peak frequency 1/tp (" + format_number(fp) + " Hz)");
      }
      if (!(w.f_max_hz > fp && w.f_max_hz <= 5.0)) {
        fail("wave.f_max_hz", w.f_max_hz, "1/tp (" + format_number(fp) + " Hz) < f_max_hz <= 5 Hz");
      }
    }
    if (!(w.n_frequencies >= 2 && w.n_frequencies <= 4096)) {
      fail("wave.n_frequencies", w.n_frequencies, "2 <= n_frequencies <= 4096");
    } else if (w.f_max_hz > w.f_min_hz && w.f_min_hz > 0.0 &&
               known({"wave.f_min_hz", "wave.f_max_hz", "duration"})) {
      // The group must not repeat within the run: the repeat period 1/df >= duration.
      const int needed = minimum_frequency_count(w.f_min_hz, w.f_max_hz, c.duration);
      if (w.n_frequencies < needed) {
        fail("wave.n_frequencies", w.n_frequencies,
             ">= " + std::to_string(needed) + " so that the group does not repeat within the " +
                 format_number(c.duration) +
                 " s run (1/df >= duration); left out, it follows "
                 "the band and the duration (" +
                 std::to_string(default_frequency_count(w.f_min_hz, w.f_max_hz, c.duration)) + ")");
      }
    }
    if (!(w.focus_amplitude > 0.0)) {
      fail("wave.focus_amplitude", w.focus_amplitude, "focus_amplitude > 0 m");
    } else if (w.tp > 0.0 && h > 0.0 && basin && known({"wave.tp"})) {
      const double limit = breaking_focus_amplitude(w.tp, h);
      if (w.focus_amplitude > limit) {
        fail("wave.focus_amplitude", w.focus_amplitude,
             "below breaking: focus_amplitude <= " + format_number(limit) +
                 " m (Miche limit 2A <= 0.142 Lp tanh(kp h))");
      }
    }
  } else if (w.type == WaveType::kRegular) {
    if (!(w.period > 0.0 && w.period <= 30.0)) fail("wave.period", w.period, "0 < period <= 30 s");
    if (!(w.height > 0.0)) {
      fail("wave.height", w.height, "height > 0 m");
    } else if (w.period > 0.0 && h > 0.0 && basin && known({"wave.period"})) {
      const double limit = breaking_height(w.period, h);
      if (w.height > limit) {
        fail("wave.height", w.height,
             "below breaking: height <= " + format_number(limit) +
                 " m (Miche limit H <= 0.142 L tanh(kh))");
      }
    }
    if (!(w.direction_deg > -90.0 && w.direction_deg < 90.0)) {
      fail("wave.direction_deg", w.direction_deg,
           "-90 < direction_deg < 90 degrees (toward the beach)");
    }
  }
  if (w.type == WaveType::kComponents) {
    if (w.components.empty() || w.components.size() > kMaxComponents) {
      fail("wave.components", static_cast<double>(w.components.size()), "1 to 4096 components");
    }
    bool each_ok = true;
    for (std::size_t i = 0; i < w.components.size(); ++i) {
      const WaveComponentSpec& k = w.components[i];
      const std::string f = "wave.components[" + std::to_string(i) + "]";
      const std::size_t before = errors.size();
      const bool omega = known({f + ".omega", f + ".frequency_hz"});
      if (omega && !(k.omega > 0.0 && k.omega <= 2.0 * kPi * kMaxComponentHz * (1.0 + 1e-12))) {
        fail(f + ".omega", k.omega, "0 < omega <= 10 pi rad/s (5 Hz)");
      }
      if (!(k.amplitude >= 0.0) || !std::isfinite(k.amplitude)) {
        fail(f + ".amplitude", k.amplitude, "amplitude >= 0 m");
      } else if (k.omega > 0.0 && h > 0.0 && basin && omega) {
        const double limit = 0.5 * breaking_height(2.0 * kPi / k.omega, h);
        if (k.amplitude > limit) {
          fail(f + ".amplitude", k.amplitude,
               "below breaking: amplitude <= " + format_number(limit) +
                   " m (Miche limit H <= 0.142 L tanh(kh))");
        }
      }
      if (!(k.direction_deg > -90.0 && k.direction_deg < 90.0)) {
        fail(f + ".direction_deg", k.direction_deg,
             "-90 < direction_deg < 90 degrees (toward the beach)");
      }
      if (!(k.phase_deg >= -360.0 && k.phase_deg <= 360.0)) {
        fail(f + ".phase_deg", k.phase_deg, "-360 <= phase_deg <= 360 degrees");
      }
      if (errors.size() != before || !known({f})) each_ok = false;
    }
    if (each_ok && !w.components.empty() && h > 0.0 && basin) {
      // The wave field needs every frequency on one grid j df (sum and difference frequencies
      // then fall on it too): wave_field.hpp.
      std::vector<waves::LinearComponent> lin;
      for (const auto& k : w.components)
        lin.push_back({k.omega, waves::wave_number(k.omega, h), k.amplitude, 0.0, 0.0});
      try {
        (void)waves::detail::frequency_grid(lin);
      } catch (const std::invalid_argument& e) {
        std::string what = e.what();
        add({"wave.components", std::to_string(w.components.size()) + " components",
             "frequencies that are integer multiples of one step df (the lowest frequency or "
             "the smallest difference), as a record's FFT bins j / T are: " +
                 what});
      }
    }
  }

  // Driver modes (docs/drivers.md).
  const DriverSpec& d = c.driver;
  if (d.mode != DriverMode::kFree) {
    const std::string mode = "\"" + to_string(d.mode) + "\"";
    if (!c.floater && known({"floater"})) {
      add({"driver.mode", mode, "a driver other than \"free\" needs a floater (\"floater\")"});
    }
    if ((d.mode == DriverMode::kPrescribed || d.mode == DriverMode::kMooringOnly) &&
        c.initial_offset.any()) {
      add({"initial_offset", "(set)",
           "only with driver \"free\" or \"fixed\": a prescribed motion starts where it says"});
    }
    const bool needs_motion =
        d.mode == DriverMode::kPrescribed || d.mode == DriverMode::kMooringOnly;
    if (needs_motion && d.motion.type == MotionType::kNone && known({"driver.motion"})) {
      add({"driver.motion", "", "required for driver " + mode + ": a sinusoid or a table"});
    }
    if (!needs_motion && d.motion.type != MotionType::kNone) {
      add({"driver.motion", "(set)", "only with driver \"prescribed\" or \"mooring_only\""});
    }
    if (d.node_positions && d.mode != DriverMode::kMooringOnly) {
      add({"driver.node_positions", "true", "only with driver \"mooring_only\""});
    }
    const MotionSpec& m = d.motion;
    const bool motion = known({"driver.motion"});  // a table cut short by a bad row: no more rules
    auto limit_of = [](int dof) { return dof < 3 ? 1.0 : 30.0; };
    auto unit_of = [](int dof) { return std::string(dof < 3 ? " m" : " degrees"); };
    if (m.type == MotionType::kSinusoid) {
      if (known({"driver.motion.dof"}) && !(m.dof >= 0 && m.dof < 6))
        fail("driver.motion.dof", m.dof, "0..5 (surge .. yaw)");
      const double lim = limit_of(m.dof);
      if (!(std::abs(m.amplitude) <= lim)) {
        fail("driver.motion.amplitude", m.amplitude,
             "|amplitude| <= " + format_number(lim) + unit_of(m.dof) + " for " + dof_name(m.dof));
      }
      if (!(m.period > 0.0 && m.period <= 100.0))
        fail("driver.motion.period", m.period, "0 < period <= 100 s");
      if (!(m.phase_deg >= -360.0 && m.phase_deg <= 360.0)) {
        fail("driver.motion.phase_deg", m.phase_deg, "-360 <= phase_deg <= 360 degrees");
      }
      if (!(m.ramp >= 0.0 && (m.ramp <= c.duration || !known({"duration"})))) {
        fail("driver.motion.ramp", m.ramp,
             "0 <= ramp <= duration (" + format_number(c.duration) + " s)");
      }
    } else if (m.type == MotionType::kTable && motion) {
      const std::size_t n = m.time.size();
      if (n < 2 || n > kMaxMotionRows) {
        fail("driver.motion.table", static_cast<double>(n), "2 to 1000000 rows");
      } else {
        for (std::size_t i = 1; i < n; ++i) {
          if (!(m.time[i] > m.time[i - 1])) {
            fail("driver.motion.table[" + std::to_string(i) + "].time", m.time[i],
                 "> the previous row's time (" + format_number(m.time[i - 1]) +
                     " s): times must increase");
            break;
          }
        }
        if (!(m.time.front() <= 0.0)) {
          fail("driver.motion.table[0].time", m.time.front(),
               "<= 0 s: the table must cover the run from t = 0");
        }
        if (!(m.time.back() >= c.duration) && known({"duration"})) {
          fail("driver.motion.table[" + std::to_string(n - 1) + "].time", m.time.back(),
               ">= duration (" + format_number(c.duration) + " s): the table must cover the run");
        }
        for (int j = 0; j < 6; ++j) {
          for (std::size_t i = 0; i < n && i < m.values[j].size(); ++i) {
            if (!(std::abs(m.values[j][i]) <= limit_of(j))) {
              fail("driver.motion.table[" + std::to_string(i) + "]." + dof_name(j), m.values[j][i],
                   "|" + dof_name(j) + "| <= " + format_number(limit_of(j)) + unit_of(j));
              break;
            }
          }
          if (m.values[j].size() != n)
            fail("driver.motion.table", static_cast<double>(m.values[j].size()),
                 "6 columns of the rows' length");
        }
      }
    }
  }

  check_solver(c, errors);

  for (std::size_t i = 0; basin && i < c.gauges.size(); ++i) {
    const Gauge* g = b.find_gauge(c.gauges[i]);
    const std::string field = "gauges[" + std::to_string(i) + "]";
    if (g == nullptr) {
      std::string names;
      for (const auto& bg : b.gauges) {
        if (bg.present) names += (names.empty() ? "" : ", ") + bg.name;
      }
      add({field, "\"" + c.gauges[i] + "\"", "a gauge of basin " + b.id + ": " + names});
    } else if (!g->present) {
      add({field, "\"" + c.gauges[i] + "\"",
           "a gauge with a position; " + g->name + " has none in basin " + b.id});
    }
  }
}

}  // namespace

FileReader files_relative_to(const std::string& base_dir) {
  return [base = std::filesystem::path(base_dir)](const std::string& path) {
    std::filesystem::path p(path);
    if (p.is_relative()) p = base / p;
    std::ifstream in(p, std::ios::binary);
    if (!in) throw std::runtime_error("cannot read " + p.string());
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
  };
}

const Gauge* BasinSpec::find_gauge(const std::string& name) const {
  for (const auto& g : gauges) {
    if (g.name == name) return &g;
  }
  return nullptr;
}

std::string to_string(WaveType type) {
  return std::string(io::enum_name<WaveType>(kWaveTypes, type));
}
std::string to_string(DriverMode mode) {
  return std::string(io::enum_name<DriverMode>(kDriverModes, mode));
}
std::string to_string(SolverKind kind) {
  return std::string(io::enum_name<SolverKind>(kSolverKinds, kind));
}
std::string to_string(MotionDatum datum) {
  return std::string(io::enum_name<MotionDatum>(kDatums, datum));
}
std::string dof_name(int dof) { return std::string(io::enum_name<int>(kDofs, dof)); }

namespace {

// The basin object; its value when it added no error to `errors`.
std::optional<BasinSpec> read_basin(const json& doc, std::vector<FieldError>& errors) {
  const std::size_t before = errors.size();
  ObjectReader r(doc, "basin", errors);
  if (!r.require_object("an object or a catalogue basin id")) return std::nullopt;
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
  // Rules against another field only when that one read well.
  const bool width_ok = !io::errors_touch(errors, "basin.width");
  const bool length_ok = !io::errors_touch(errors, "basin.length");
  const bool depth_ok = !io::errors_touch(errors, "basin.depth");
  r.check(b.hinge_height >= 0.0 && (b.hinge_height < b.depth || !depth_ok), "hinge_height",
          b.hinge_height, "0 <= hinge_height < depth (" + format_number(b.depth) + " m)");
  r.check(b.beach_length >= 0.0 && (b.beach_length < b.length || !length_ok), "beach_length",
          b.beach_length, "0 <= beach_length < length (" + format_number(b.length) + " m)");
  if (const json* fp = r.raw("floater_position")) {
    ObjectReader pr(*fp, "basin.floater_position", errors);
    b.floater_x = pr.number("x", std::nullopt, "0 <= x <= length").value_or(0.0);
    b.floater_y = pr.number("y", std::nullopt, "0 <= y <= width").value_or(0.0);
    pr.check(b.floater_x >= 0.0 && (b.floater_x <= b.length || !length_ok), "x", b.floater_x,
             "0 <= x <= length");
    pr.check(b.floater_y >= 0.0 && (b.floater_y <= b.width || !width_ok), "y", b.floater_y,
             "0 <= y <= width");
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
          gr.check(g.x >= 0.0 && (g.x <= b.length || !length_ok), "x", g.x,
                   "inside the basin: 0 <= x <= length");
          gr.check(g.y >= 0.0 && (g.y <= b.width || !width_ok), "y", g.y,
                   "inside the basin: 0 <= y <= width");
        }
        if (!g.name.empty() && !valid_name(g.name)) {
          errors.push_back(
              {gr.field("name"), "\"" + g.name + "\"", "letters, digits, '_', '.', '-'"});
        }
        if (!seen.insert(g.name).second && !io::errors_touch(errors, gr.field("name"))) {
          errors.push_back(
              {gr.field("name"), "\"" + g.name + "\"", "a name not used by another gauge"});
        }
        gr.finish();
        b.gauges.push_back(std::move(g));
      }
    }
  }
  r.finish();
  if (errors.size() != before) return std::nullopt;
  return b;
}

// The case; its value when it added no error to `errors` (which may hold errors already:
// non-finite numbers found in the text).
std::optional<CaseSpec> read_case(const json& doc, const BasinLookup& lookup,
                                  const FileReader& files, std::vector<FieldError>& errors) {
  const std::size_t before = errors.size();
  if (!doc.is_object()) {
    errors.push_back({"(document)", doc.dump().substr(0, 80), "a JSON object describing one case"});
    return std::nullopt;
  }
  ObjectReader r(doc, "", errors);
  CaseSpec c;
  c.name = r.string("name", std::nullopt, "the case's name").value_or("");
  if (r.has("name") && !io::errors_touch(errors, "name") && !valid_name(c.name)) {
    errors.push_back(
        {"name", "\"" + c.name + "\"",
         "1 to 64 characters: letters, digits, '_', '.', '-', starting with a letter or digit"});
  }
  c.family = r.string("family", c.name, "free text").value_or(c.name);
  c.description = r.string("description", std::string(), "free text").value_or("");
  c.source = r.string("source", std::string(), "free text").value_or("");

  // Basin: a catalogue id or an inline object.
  bool basin_ok = false;
  if (const json* basin = r.raw("basin"); basin != nullptr && basin->is_object()) {
    if (auto parsed = read_basin(*basin, errors)) {
      c.basin = std::move(*parsed);
      basin_ok = true;
    }
  } else if (basin != nullptr || !io::errors_touch(errors, "basin")) {
    const std::string id = basin == nullptr ? std::string(kDefaultBasinId)
                                            : (basin->is_string() ? basin->get<std::string>() : "");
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
  c.output_rate_hz =
      r.number("output_rate_hz", 200.0, "0 < output_rate_hz <= 2000 Hz").value_or(200.0);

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
      // The floater's errors name their fields ("floater.members[0].diameter"); it is read
      // with the errors so far, so that it does not report a NaN of its own twice.
      auto parsed = floaters::parse_floater(*floater, "floater", errors);
      errors = std::move(parsed.errors);
      if (parsed.value) {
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
    for (auto [key, v] :
         {std::pair{"roll_deg", i.roll_deg}, {"pitch_deg", i.pitch_deg}, {"yaw_deg", i.yaw_deg}}) {
      o.check(std::abs(v) <= 30.0, key, v, "|" + std::string(key) + "| <= 30 degrees");
    }
    o.finish();
    if (!c.floater && i.any() && !io::errors_touch(errors, "floater")) {
      errors.push_back(
          {"initial_offset", off->dump(), "only with a floater: a decay test needs \"floater\""});
    }
  }

  // Driver (docs/drivers.md); absent = free.
  if (const json* drv = r.raw("driver")) {
    ObjectReader dr(*drv, "driver", errors);
    if (!drv->is_object()) {
      errors.push_back(
          {"driver", drv->dump().substr(0, 80),
           "an object with \"mode\": \"free\", \"prescribed\", \"fixed\" or \"mooring_only\""});
    } else {
      DriverSpec& d = c.driver;
      require(dr, "mode", "required: \"free\", \"prescribed\", \"fixed\" or \"mooring_only\"");
      d.mode = dr.enumeration<DriverMode>("mode", DriverMode::kFree, kDriverModes)
                   .value_or(DriverMode::kFree);
      d.datum = dr.enumeration<MotionDatum>("datum", MotionDatum::kEquilibrium, kDatums)
                    .value_or(MotionDatum::kEquilibrium);
      if (const json* m = dr.raw("motion")) read_motion(*m, files, d.motion, errors);
      d.node_positions = dr.boolean("node_positions", false).value_or(false);
      dr.finish();
    }
  }

  // Solver (docs/cfd.md); absent = the engine.
  if (const json* sol = r.raw("solver")) {
    ObjectReader sr(*sol, "solver", errors);
    if (!sol->is_object()) {
      errors.push_back({"solver", sol->dump().substr(0, 80),
                        "an object with \"kind\": \"engine\" or \"openfoam\" (docs/cfd.md)"});
    } else {
      SolverSpec& s = c.solver;
      require(sr, "kind", "required: \"engine\" or \"openfoam\"");
      s.kind = sr.enumeration<SolverKind>("kind", SolverKind::kEngine, kSolverKinds)
                   .value_or(SolverKind::kEngine);
      const bool tank = s.kind == SolverKind::kOpenFoam;
      for (const char* key : {"mesh", "dimensions", "ranks", "flap", "max_courant", "aspect"}) {
        if (!tank && sr.has(key)) {
          errors.push_back(
              {sr.field(key), sol->at(key).dump(), "only with \"kind\": \"openfoam\""});
        }
      }
      s.mesh = sr.string("mesh", s.mesh, "\"M<c>H<v>\", e.g. \"M40H4\"").value_or(s.mesh);
      s.dimensions = sr.integer("dimensions", s.dimensions, "2 or 3").value_or(s.dimensions);
      s.aspect = sr.number("aspect", s.aspect, "1 <= aspect <= 32").value_or(s.aspect);
      if (tank && sr.has("aspect") && s.dimensions != 3) {
        errors.push_back({sr.field("aspect"), sol->at("aspect").dump(),
                          "only with \"dimensions\": 3 (the 3D cells' dy / dx)"});
      }
      s.ranks = sr.integer("ranks", s.ranks, "1..64").value_or(s.ranks);
      s.flap = sr.string("flap", s.flap, "\"moving\" or \"emulated\"").value_or(s.flap);
      s.max_courant =
          sr.number("max_courant", s.max_courant, "0 < max_courant <= 1").value_or(s.max_courant);
      sr.finish();
    }
  }

  // Wave.
  const json* wave = r.raw("wave");
  if ((wave == nullptr && io::errors_touch(errors, "wave"))) {
    // a NaN in the text, reported
  } else if (wave == nullptr || !wave->is_object()) {
    errors.push_back(
        {"wave", wave == nullptr ? "" : wave->dump(),
         "an object with \"type\": \"focused\", \"regular\", \"components\" or \"still\""});
  } else {
    ObjectReader wr(*wave, "wave", errors);
    WaveSpec w;
    w.type = wr.enumeration<WaveType>("type", WaveType::kFocused, kWaveTypes)
                 .value_or(WaveType::kFocused);
    require(wr, "type", "required: \"focused\", \"regular\", \"components\" or \"still\"");
    w.phase_deg = wr.number("phase_deg", 0.0, "-360 <= phase_deg <= 360").value_or(0.0);
    if (w.type == WaveType::kFocused) {
      w.hs = wr.number("hs", std::nullopt, "hs > 0 m").value_or(0.0);
      w.tp = wr.number("tp", std::nullopt, "tp > 0 s").value_or(0.0);
      w.gamma = wr.number("gamma", 3.3, "1 <= gamma <= 10").value_or(3.3);
      w.focus_amplitude =
          wr.number("focus_amplitude", std::nullopt, "focus_amplitude > 0 m").value_or(0.0);
      w.focus_x =
          wr.number("focus_x", c.basin.floater_x, "0 <= focus_x <= basin length").value_or(0.0);
      w.focus_y =
          wr.number("focus_y", c.basin.floater_y, "0 <= focus_y <= basin width").value_or(0.0);
      w.focus_time =
          wr.number("focus_time", 0.5 * c.duration, "0 <= focus_time <= duration").value_or(0.0);
      w.spreading_deg = wr.number("spreading_deg", 0.0, "0 <= spreading_deg < 90").value_or(0.0);
      w.n_directions =
          wr.integer("n_directions", default_direction_count(w.spreading_deg), "n_directions >= 1")
              .value_or(1);
      w.f_min_hz =
          wr.number("f_min_hz", w.tp > 0.0 ? default_f_min_hz(w.tp) : 0.0, "0 < f_min_hz < 1/tp")
              .value_or(0.0);
      w.f_max_hz = wr.number("f_max_hz", w.tp > 0.0 ? default_f_max_hz(w.tp) : 0.0,
                             "1/tp < f_max_hz <= 5 Hz")
                       .value_or(0.0);
      // Follows the band and the duration; 2 while either is unusable (its error says why).
      const bool duration_ok = c.duration > 0.0 && c.duration <= 3600.0;
      const int default_n = w.f_max_hz > w.f_min_hz && w.f_min_hz > 0.0 && duration_ok
                                ? default_frequency_count(w.f_min_hz, w.f_max_hz, c.duration)
                                : 2;
      w.n_frequencies =
          wr.integer("n_frequencies", default_n, "2 <= n_frequencies <= 4096").value_or(2);
    } else if (w.type == WaveType::kRegular) {
      w.height = wr.number("height", std::nullopt, "height > 0 m").value_or(0.0);
      w.period = wr.number("period", std::nullopt, "period > 0 s").value_or(0.0);
      w.direction_deg = wr.number("direction_deg", 0.0, "-90 < direction_deg < 90").value_or(0.0);
    } else if (w.type == WaveType::kComponents) {
      const json* list = wr.raw("components");
      const json* file = wr.raw("components_file");
      const json* record = wr.raw("record");
      const int sources = (list != nullptr) + (file != nullptr) + (record != nullptr);
      if (sources != 1) {
        errors.push_back(
            {"wave", wave->dump().substr(0, 80),
             "exactly one of components (a list), components_file (a CSV) or record (a "
             "measured elevation record, turned into components by FFT)"});
      } else if (list != nullptr) {
        read_component_list(*list, w.components, errors);
      } else if (file != nullptr) {
        const auto text = read_named_file(files, "wave.components_file", *file,
                                          "the list as \"components\"", errors);
        if (text) read_component_file(*text, file->get<std::string>(), w.components, errors);
      } else {
        read_record(*record, c, files, w.components, errors);
      }
    }
    if (w.type != WaveType::kStill) {
      w.generation =
          wr.enumeration<Generation>("generation", Generation::kFlap, waves::kGenerationNames)
              .value_or(Generation::kFlap);
      w.second_order = wr.boolean("second_order", true).value_or(true);
      w.stretching =
          wr.enumeration<Stretching>("stretching", Stretching::kWheeler, waves::kStretchingNames)
              .value_or(Stretching::kWheeler);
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
          const std::string at = "gauges[" + std::to_string(i) + "]";
          if (!io::errors_touch(errors, at))
            errors.push_back({at, g.dump(), "a gauge name string"});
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

  // The range rules run on everything that read; rules on fields in error stay silent.
  check_case_ranges(c, errors);
  if (errors.size() != before) return std::nullopt;
  return c;
}

}  // namespace

ParseResult<BasinSpec> parse_basin(const json& doc) {
  ParseResult<BasinSpec> result;
  result.value = read_basin(doc, result.errors);
  return result;
}

ParseResult<CaseSpec> parse_case(const json& doc, const BasinLookup& lookup,
                                 const FileReader& files) {
  ParseResult<CaseSpec> result;
  result.value = read_case(doc, lookup, files, result.errors);
  return result;
}

ParseResult<CaseSpec> parse_case_text(const std::string& text, const BasinLookup& lookup,
                                      const FileReader& files) {
  io::JsonText parsed = io::parse_json_text(text);
  ParseResult<CaseSpec> result;
  result.errors = std::move(parsed.errors);
  if (!parsed.syntax_ok) return result;
  // A NaN in the text is an error already; the case is read on to report the others too.
  if (auto c = read_case(parsed.doc, lookup, files, result.errors); c && result.errors.empty()) {
    result.value = std::move(c);
  }
  return result;
}

std::vector<FieldError> validate_case(const CaseSpec& spec) {
  std::vector<FieldError> errors;
  if (!valid_name(spec.name))
    errors.push_back(
        {"name", "\"" + spec.name + "\"", "1 to 64 characters: letters, digits, '_', '.', '-'"});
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
    wave.update({{"hs", w.hs},
                 {"tp", w.tp},
                 {"gamma", w.gamma},
                 {"focus_amplitude", w.focus_amplitude},
                 {"focus_x", w.focus_x},
                 {"focus_y", w.focus_y},
                 {"focus_time", w.focus_time},
                 {"spreading_deg", w.spreading_deg},
                 {"n_directions", w.n_directions},
                 {"f_min_hz", w.f_min_hz},
                 {"f_max_hz", w.f_max_hz},
                 {"n_frequencies", w.n_frequencies}});
  } else if (w.type == WaveType::kRegular) {
    wave.update({{"height", w.height}, {"period", w.period}, {"direction_deg", w.direction_deg}});
  } else if (w.type == WaveType::kComponents) {
    json list = json::array();
    for (const auto& k : w.components) {
      list.push_back({{"omega", k.omega},
                      {"amplitude", k.amplitude},
                      {"direction_deg", k.direction_deg},
                      {"phase_deg", k.phase_deg}});
    }
    wave["components"] = list;
  }
  if (w.type != WaveType::kStill) {
    wave.update({{"generation", to_string(w.generation)},
                 {"second_order", w.second_order},
                 {"stretching", to_string(w.stretching)}});
  }
  json doc{{"name", c.name},
           {"family", c.family},
           {"description", c.description},
           {"source", c.source},
           {"basin", to_json(c.basin)},
           {"wave", wave},
           {"duration", c.duration},
           {"output_rate_hz", c.output_rate_hz},
           {"gauges", c.gauges}};
  if (c.floater) {
    doc["floater"] =
        c.floater_definition.empty() ? json(*c.floater) : json::parse(c.floater_definition);
    const InitialOffset& i = c.initial_offset;
    doc["initial_offset"] = {{"surge", i.surge},         {"sway", i.sway},
                             {"heave", i.heave},         {"roll_deg", i.roll_deg},
                             {"pitch_deg", i.pitch_deg}, {"yaw_deg", i.yaw_deg}};
  }
  // Only the OpenFOAM solver is written: every engine case keeps its canonical text.
  if (c.solver.kind != SolverKind::kEngine) {
    const SolverSpec& s = c.solver;
    doc["solver"] = {{"kind", to_string(s.kind)}, {"mesh", s.mesh}, {"dimensions", s.dimensions},
                     {"ranks", s.ranks},          {"flap", s.flap}, {"max_courant", s.max_courant}};
    // The 3D cells' aspect only in 3D: a 2D tank case keeps the canonical text it had.
    if (s.dimensions == 3) doc["solver"]["aspect"] = s.aspect;
  }
  // Only a driver other than free is written: every free case keeps the canonical text it
  // had before driver modes existed (the server's reuse key).
  if (c.driver.mode != DriverMode::kFree) {
    const DriverSpec& d = c.driver;
    json drv{{"mode", to_string(d.mode)}, {"datum", to_string(d.datum)}};
    const MotionSpec& m = d.motion;
    if (m.type == MotionType::kSinusoid) {
      drv["motion"] = {{"type", "sinusoid"}, {"dof", dof_name(m.dof)},   {"amplitude", m.amplitude},
                       {"period", m.period}, {"phase_deg", m.phase_deg}, {"ramp", m.ramp}};
    } else if (m.type == MotionType::kTable) {
      json rows = json::array();
      for (std::size_t i = 0; i < m.time.size(); ++i) {
        json row = json::array({m.time[i]});
        for (int j = 0; j < 6; ++j) row.push_back(m.values[j][i]);
        rows.push_back(std::move(row));
      }
      drv["motion"] = {{"type", "table"}, {"table", std::move(rows)}};
    }
    if (d.mode == DriverMode::kMooringOnly) drv["node_positions"] = d.node_positions;
    doc["driver"] = std::move(drv);
  }
  return doc;
}

std::string canonical_text(const CaseSpec& spec) {
  // nlohmann::json objects keep keys sorted; dump() without indentation is canonical.
  return to_json(spec).dump();
}

}  // namespace basintwin::cases
