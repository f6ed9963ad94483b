// `basintwin-server simulate`: one case run without a server, written as CSV.
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "engine/cases/catalog.hpp"
#include "engine/floaters/catalog.hpp"
#include "engine/floaters/floater_parser.hpp"
#include "engine/io/csv.hpp"
#include "engine/sim/run.hpp"
#include "server/calibration/floater_folder.hpp"
#include "server/offline/commands.hpp"

namespace basintwin::server {
namespace {

struct SimulateOptions {
  std::string case_name;
  std::string spec_file;
  std::string catalog_dir;
  std::optional<double> phase_deg;
  std::optional<double> duration;
  std::string channels;
  bool no_floater = false;
  std::string floater_id;   // --floater: run the case with this floater
  std::string floater_dir;  // --floaters: floaters by id from this folder
  std::string out;
};

std::vector<std::string> split_list(const std::string& list) {
  std::vector<std::string> items;
  std::stringstream in(list);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!item.empty()) items.push_back(item);
  }
  return items;
}

cases::CaseSpec resolve_case(const SimulateOptions& o, const cases::Catalog& catalog) {
  cases::CaseSpec spec;
  std::optional<calibration::FloaterFolder> folder;
  if (!o.floater_dir.empty()) folder = calibration::read_floater_folder(o.floater_dir);
  if (!o.spec_file.empty()) {
    // Data files the case names (a motion table, wave components, a measured record) are read
    // relative to the case file; their contents go into the spec (docs/drivers.md).
    std::string text = read_spec_text(o.spec_file);
    if (folder) {
      // A floater named by id from the folder goes into the case inline.
      auto doc = nlohmann::json::parse(text, nullptr, false);
      if (!doc.is_discarded()) {
        try {
          calibration::resolve_floater_ids(doc, *folder);
        } catch (const std::exception& e) {
          throw std::runtime_error(o.spec_file + ":\n" + e.what());
        }
        text = doc.dump();
      }
    }
    spec = parse_spec_file(catalog, o.spec_file, text);
  } else {
    spec = catalogue_case(catalog, o.case_name);
  }
  if (o.phase_deg) spec.wave.phase_deg = *o.phase_deg;
  if (o.duration) spec.duration = *o.duration;
  if (!o.floater_id.empty()) {
    if (floaters::find_builtin_floater(o.floater_id) != nullptr) {
      spec.floater = o.floater_id;
      spec.floater_definition.clear();
    } else {
      const auto* e = folder ? folder->find(o.floater_id) : nullptr;
      if (e == nullptr) {
        throw std::runtime_error(
            "--floater " + o.floater_id + " is not a built-in floater (" +
            floaters::builtin_floater_ids() + ")" +
            (folder ? " nor one of the floaters in " + o.floater_dir + " (" + folder->ids() + ")"
                    : "; give --floaters DIR for a calibrated floater's folder"));
      }
      const auto parsed = floaters::parse_floater(e->document, "floater");
      spec.floater = o.floater_id;
      spec.floater_definition = floaters::to_json(*parsed.value).dump();
    }
  }
  if (o.no_floater) {
    spec.floater.reset();
    spec.floater_definition.clear();
  }
  // Overrides must satisfy the same rules as a case file.
  if (const auto errors = cases::validate_case(spec); !errors.empty()) {
    std::string message = "the case with the command-line overrides is not valid:";
    for (const auto& e : errors) message += "\n  " + e.message();
    throw std::runtime_error(message);
  }
  return spec;
}

io::TimeSeriesTable to_table(const sim::RunOutput& run, const std::vector<std::string>& wanted) {
  io::TimeSeriesTable table;
  table.time.resize(run.samples());
  for (std::size_t i = 0; i < table.time.size(); ++i) {
    table.time[i] = run.start_time + static_cast<double>(i) * run.dt;
  }
  if (wanted.empty()) {
    for (const auto& channel : run.channels) {
      table.channels.push_back(channel.name);
      table.columns.push_back(channel.samples);
    }
    return table;
  }
  for (const auto& name : wanted) {
    const auto* column = run.find(name);
    if (column == nullptr) {
      std::string known;
      for (const auto& c : run.channels) known += (known.empty() ? "" : ", ") + c.name;
      throw std::runtime_error("--channels: this run has no channel " + name + "; it has " + known);
    }
    table.channels.push_back(name);
    table.columns.push_back(*column);
  }
  return table;
}

}  // namespace

void register_simulate_command(CLI::App& app) {
  auto o = std::make_shared<SimulateOptions>();
  auto* cmd =
      app.add_subcommand("simulate", "Run one case without a server and write its channels as CSV");
  cmd->footer(
      "Examples:\n"
      "  basintwin-server simulate --case F14 --out F14.csv\n"
      "  basintwin-server simulate --case F14 --phase 180 --out F14_trough.csv\n"
      "  basintwin-server simulate --spec my-case.json --channels eta.WG9,paddle.stroke --out "
      "my.csv\n"
      "  basintwin-server simulate --case F14 --no-floater --out F14_waves.csv\n"
      "  basintwin-server simulate --case F14 --floater tetrasub-1to40-cal --floaters cal-out \\\n"
      "      --out F14_cal.csv\n"
      "Channels: eta.<gauge> for the case's gauges, paddle.stroke (not in ideal generation, which\n"
      "has no paddle) and, with a floater (every catalogue case carries tetrasub-1to40), surge,\n"
      "sway, heave [m], roll, pitch, yaw [deg], tension.ML1.. [N], force.Fx..force.Mz [N, N m].\n"
      "A case with a driver (prescribed, fixed, mooring_only; docs/drivers.md) adds the load\n"
      "parts force.<c>.hydrostatic/.inertia/.added_mass/.drag and mooring.Fx..Mz; files that a\n"
      "--spec case names are read relative to the case file.");
  auto* case_opt = cmd->add_option("--case", o->case_name, "Catalogue case name (see `cases`)");
  auto* spec_opt = cmd->add_option("--spec", o->spec_file, "A case JSON file (docs/cases.md)");
  case_opt->excludes(spec_opt);
  cmd->add_option("--catalog-dir", o->catalog_dir,
                  "Directory with extra basins/ and cases/ JSON files");
  cmd->add_option("--phase", o->phase_deg, "Phase shift psi [deg], overriding the case's");
  cmd->add_option("--duration", o->duration, "Simulated time [s], overriding the case's");
  cmd->add_option("--channels", o->channels, "Comma-separated channels to write (default: all)");
  cmd->add_flag("--no-floater", o->no_floater, "Wave-only run even when the case has a floater");
  cmd->add_option("--floater", o->floater_id,
                  "Run the case with this floater (a built-in id, or an id from --floaters)");
  cmd->add_option("--floaters", o->floater_dir,
                  "Folder of floater definitions (*.json, e.g. a calibration's output), named by "
                  "their ids in --floater and in a --spec case's \"floater\"");
  cmd->add_option("--out", o->out, "Output CSV file")->required();
  cmd->callback([o, case_opt, spec_opt] {
    if (case_opt->count() == 0 && spec_opt->count() == 0) {
      throw std::runtime_error("give --case NAME or --spec FILE");
    }
    const cases::Catalog catalog = o->catalog_dir.empty()
                                       ? cases::Catalog::builtin()
                                       : cases::Catalog::with_directory(o->catalog_dir);
    const cases::CaseSpec spec = resolve_case(*o, catalog);
    const sim::RunOutput run = sim::run_case(spec);
    io::write_csv(o->out, to_table(run, split_list(o->channels)));
    std::cerr << "simulate: " << spec.name << " (phase " << spec.wave.phase_deg << " deg, "
              << spec.duration << " s at " << spec.output_rate_hz << " Hz, "
              << cases::to_string(spec.wave.generation) << " generation, second order "
              << (spec.wave.second_order ? "on" : "off") << "): " << run.channels.size()
              << " channels -> " << o->out << "\n";
  });
}

}  // namespace basintwin::server
