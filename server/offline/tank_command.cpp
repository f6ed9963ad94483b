// `basintwin-server tank`: a case's OpenFOAM tank (docs/cfd.md) written as a case directory
// to run by hand or on a cluster, or run here through the server's tank runner with its
// channels written as CSV.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include "engine/cases/catalog.hpp"
#include "engine/cfd/case_tank.hpp"
#include "engine/io/csv.hpp"
#include "server/cfd/tank_runner.hpp"
#include "server/offline/commands.hpp"

namespace basintwin::server {
namespace {

struct TankOptions {
  std::string case_name;
  std::string spec_file;
  std::optional<double> phase_deg;
  std::optional<double> duration;
  std::optional<std::string> mesh;
  std::optional<int> ranks;
  std::optional<std::string> flap;
  std::optional<int> dimensions;
  std::optional<double> aspect;
  std::optional<double> focus_time;
  std::optional<std::string> gauges;
  std::string out;
  std::string csv;
};

cases::CaseSpec resolve(const TankOptions& o, const cases::Catalog& catalog) {
  cases::CaseSpec spec;
  if (!o.spec_file.empty()) {
    spec = parse_spec_file(catalog, o.spec_file, read_spec_text(o.spec_file));
  } else {
    // A catalogue case as a wave-only tank case.
    spec = catalogue_case(catalog, o.case_name);
    spec.floater.reset();
    spec.floater_definition.clear();
    spec.initial_offset = {};
    spec.solver.kind = cases::SolverKind::kOpenFoam;
  }
  if (o.phase_deg) spec.wave.phase_deg = *o.phase_deg;
  if (o.duration) spec.duration = *o.duration;
  if (o.mesh) spec.solver.mesh = *o.mesh;
  if (o.ranks) spec.solver.ranks = *o.ranks;
  if (o.flap) spec.solver.flap = *o.flap;
  if (o.dimensions) spec.solver.dimensions = *o.dimensions;
  if (o.aspect) spec.solver.aspect = *o.aspect;
  if (o.focus_time) spec.wave.focus_time = *o.focus_time;
  if (o.gauges) {
    spec.gauges.clear();
    std::stringstream list(*o.gauges);
    for (std::string g; std::getline(list, g, ',');) {
      if (!g.empty()) spec.gauges.push_back(g);
    }
  }
  if (spec.solver.kind != cases::SolverKind::kOpenFoam) {
    throw std::runtime_error(o.spec_file +
                             ": solver.kind is \"engine\"; the tank needs \"openfoam\"");
  }
  if (const auto errors = cases::validate_case(spec); !errors.empty()) {
    std::string message = "the case with the command-line overrides is not valid:";
    for (const auto& e : errors) message += "\n  " + e.message();
    throw std::runtime_error(message);
  }
  return spec;
}

}  // namespace

void register_tank_command(CLI::App& app) {
  auto o = std::make_shared<TankOptions>();
  auto* cmd = app.add_subcommand(
      "tank", "Write a case's OpenFOAM tank as a case directory, or run it here (docs/cfd.md)");
  cmd->footer(
      "Examples:\n"
      "  basintwin-server tank --case F14 --mesh M150H4 --ranks 2 --out F14-tank\n"
      "      (then: cd F14-tank && WM_PROJECT_DIR=/usr/share/openfoam ./run-tank.sh)\n"
      "  basintwin-server tank --case F14 --duration 40 --mesh M75H4 --out work --csv F14.csv\n"
      "  basintwin-server tank --case F14s --dimensions 3 --mesh M10H2 --aspect 2 \\\n"
      "      --gauges WG9,WG4 --out F14s-3d\n"
      "--case takes a catalogue case without its floater, in the tank; --spec a case file with\n"
      "\"solver\": {\"kind\": \"openfoam\", ...}. With --csv the tank runs here (OpenFOAM v1912 "
      "on\n"
      "PATH) in a directory under --out, kept, and its channels go to the CSV.");
  auto* case_opt = cmd->add_option("--case", o->case_name, "Catalogue case name (see `cases`)");
  auto* spec_opt = cmd->add_option("--spec", o->spec_file, "A case JSON file with a solver");
  case_opt->excludes(spec_opt);
  cmd->add_option("--phase", o->phase_deg, "Phase shift psi [deg], overriding the case's");
  cmd->add_option("--duration", o->duration, "Simulated time [s], overriding the case's");
  cmd->add_option("--mesh", o->mesh, "Resolution M<c>H<v>, overriding the case's");
  cmd->add_option("--ranks", o->ranks, "MPI ranks, overriding the case's");
  cmd->add_option("--flap", o->flap, "moving or emulated, overriding the case's");
  cmd->add_option("--dimensions", o->dimensions,
                  "2 (a flume) or 3 (the basin's width: spread seas), overriding the case's");
  cmd->add_option("--aspect", o->aspect, "3D: the cells' dy / dx (1..32), overriding the case's");
  cmd->add_option("--focus-time", o->focus_time,
                  "Focus time of a focused group [s], overriding the case's (a short window)");
  cmd->add_option("--gauges", o->gauges,
                  "Comma-separated gauges to record (e.g. WG9,WG4), overriding the case's");
  cmd->add_option("--out", o->out, "Directory of the case (created)")->required();
  cmd->add_option("--csv", o->csv, "Run the tank here and write its channels to this CSV");
  cmd->callback([o, case_opt, spec_opt] {
    if (case_opt->count() == 0 && spec_opt->count() == 0) {
      throw std::runtime_error("give --case NAME or --spec FILE");
    }
    const cases::CaseSpec spec = resolve(*o, cases::Catalog::builtin());
    if (o->csv.empty()) {
      const basintwin::cfd::Tank tank =
          basintwin::cfd::generate_tank(basintwin::cfd::tank_input(spec));
      for (const auto& f : tank.files) {
        const auto p = std::filesystem::path(o->out) / f.path;
        std::filesystem::create_directories(p.parent_path());
        std::ofstream(p, std::ios::binary) << f.text;
        if (f.executable) {
          std::filesystem::permissions(p, std::filesystem::perms::owner_exec,
                                       std::filesystem::perm_options::add);
        }
      }
      std::cerr << "tank: " << spec.name << " (" << cfd::tank_description(spec)
                << "): " << tank.layout.cells << " cells (" << cfd::tank_cells_text(tank.layout)
                << ", dx " << tank.layout.dx << " m, "
                << (tank.layout.dimensions == 3 ? "dy " + std::to_string(tank.layout.dy) + " m, "
                                                : std::string())
                << "dz " << tank.layout.dz << " m) -> " << o->out << "/run-tank.sh\n";
      return;
    }
    RunContext context;
    context.work_root = std::filesystem::absolute(o->out);
    context.report_progress = [last = -1](double f) mutable {
      const int percent = static_cast<int>(f * 100.0);
      if (percent / 10 != last / 10) std::cerr << "tank: " << percent << "%\n";
      last = percent;
    };
    cfd::TankRunOptions run_options;
    run_options.keep_work_dir = true;
    const RunOutput run = cfd::run_tank(spec, context, run_options);
    io::TimeSeriesTable table;
    const Channel& first = run.channels.front();
    for (std::size_t i = 0; i < first.values.size(); ++i)
      table.time.push_back(first.start_time + i * first.dt);
    for (const auto& c : run.channels) {
      table.channels.push_back(c.name);
      table.columns.push_back(c.values);
    }
    io::write_csv(o->csv, table);
    std::cerr << "tank: " << spec.name << ": " << run.channels.size() << " channels -> " << o->csv
              << "\n";
  });
}

}  // namespace basintwin::server
