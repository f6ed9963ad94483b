// `basintwin calibrate`, `calibrations`, `calibration` and `cancel-calibration`: calibrations
// as server jobs (docs/calibration.md, "The server job"; docs/cli.md).
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "client-cli/commands.hpp"
#include "client-cli/output.hpp"

namespace basintwin::cli {

using nlohmann::json;

namespace {

struct CalibrateOptions {
  std::string spec_file;
  bool wait = false;
  std::string out_dir;
  std::string label;
};

struct ListOptions {
  std::string state;
};

struct ShowOptions {
  std::string id;
  std::string floater_out;
  std::string out_dir;
};

std::string read_text(const std::filesystem::path& file, const std::string& field) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw invalid_input(field, file.string(), "cannot read the file");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

void inline_files(json& node, const std::filesystem::path& dir, const std::string& at) {
  if (node.is_object()) {
    const auto csv = node.find("csv");
    if (csv != node.end() && csv->is_string()) {
      std::filesystem::path p = csv->get<std::string>();
      if (p.is_relative()) p = dir / p;
      const std::string text = read_text(p, at + ".csv");
      node.erase("csv");
      node["csv_text"] = text;
    }
    for (auto& [key, value] : node.items())
      inline_files(value, dir, at.empty() ? key : at + "." + key);
  } else if (node.is_array()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      inline_files(node[i], dir, at + "[" + std::to_string(i) + "]");
    }
  }
}

json parse_json(const std::string& text) {
  if (text.empty()) return nullptr;
  json j = json::parse(text, nullptr, false);
  return j.is_discarded() ? json(text) : j;
}

json to_json(const v1::Calibration& c) {
  const auto& p = c.progress();
  json out{{"id", c.id()},
           {"name", c.name()},
           {"label", c.label()},
           {"state", state_name(c.state())},
           {"error", c.error()},
           {"attempts", c.attempts()},
           {"base_floater", c.base_floater()},
           {"calibrated_floater", c.calibrated_floater()},
           {"created_at_unix_ms", c.created_at_unix_ms()},
           {"started_at_unix_ms", c.started_at_unix_ms()},
           {"finished_at_unix_ms", c.finished_at_unix_ms()},
           {"progress",
            {{"stage", p.stage()},
             {"iteration", p.iteration()},
             {"max_iterations", p.max_iterations()},
             {"cost", p.cost()},
             {"initial_cost", p.initial_cost()},
             {"gradient_max_norm", p.gradient_max_norm()},
             {"step_norm", p.step_norm()},
             {"trust_region_radius", p.trust_region_radius()},
             {"step_accepted", p.step_accepted()},
             {"engine_runs", p.engine_runs()},
             {"engine_runs_per_iteration", p.engine_runs_per_iteration()},
             {"engine_runs_planned", p.engine_runs_planned()},
             {"elapsed_s", p.elapsed_s()},
             {"threads", p.threads()},
             {"termination", p.termination()}}}};
  if (!c.result_json().empty()) out["result"] = parse_json(c.result_json());
  if (!c.history_json().empty()) out["history"] = parse_json(c.history_json());
  if (!c.floater_json().empty()) out["floater"] = parse_json(c.floater_json());
  if (!c.curves_json().empty()) out["curves"] = parse_json(c.curves_json());
  return out;
}

std::string cost_text(const v1::Calibration& c) {
  if (c.progress().stage().empty() || c.progress().stage() == "initial") return "-";
  return general(c.progress().cost());
}

void print_list(std::ostream& out, const std::vector<v1::Calibration>& list) {
  Table table({"ID", "STATE", "NAME", "FLOATER", "ITER", "COST", "RUNS", "CREATED"},
              {true, false, false, false, true, true, true, false});
  for (const auto& c : list) {
    table.add_row({std::to_string(c.id()), state_name(c.state()), c.name(), c.calibrated_floater(),
                   std::to_string(c.progress().iteration()), cost_text(c),
                   std::to_string(c.progress().engine_runs()), utc_time(c.created_at_unix_ms())});
  }
  table.print(out);
}

// The details: state, progress, and once there is a result its parameters and targets.
void print_details(std::ostream& out, const v1::Calibration& c) {
  const auto& p = c.progress();
  out << "calibration " << c.id() << "\n"
      << "name        " << c.name() << "\n"
      << "state       " << state_name(c.state()) << "\n";
  if (!c.error().empty()) out << "error       " << c.error() << "\n";
  out << "floater     " << c.base_floater() << " -> " << c.calibrated_floater() << "\n"
      << "iteration   " << p.iteration() << " of at most " << p.max_iterations() << "\n"
      << "cost        " << general(p.initial_cost()) << " -> " << cost_text(c) << "\n"
      << "engine runs " << p.engine_runs() << " (" << p.engine_runs_per_iteration()
      << " per iteration, at most " << p.engine_runs_planned() << "), " << fixed(p.elapsed_s(), 1)
      << " s on " << p.threads() << " thread(s)\n"
      << "created     " << utc_time(c.created_at_unix_ms()) << "\n"
      << "finished    " << utc_time(c.finished_at_unix_ms()) << "\n";
  if (c.attempts() > 1) out << "attempts    " << c.attempts() << "\n";
  if (c.result_json().empty()) return;
  const json r = parse_json(c.result_json());
  if (!r.is_object()) return;
  out << "termination " << r.value("termination", "") << " after " << r.value("iterations", 0)
      << " iterations: " << r.value("message", "") << "\n\n";
  Table params({"PARAMETER", "INITIAL", "FINAL", "STD_DEV", "LOWER", "UPPER", "NOTE"},
               {false, true, true, true, true, true, false});
  for (const auto& q : r["parameters"]) {
    std::string note;
    if (!q.value("identifiable", true)) note = "not identifiable";
    if (q.value("at_bound", false)) note += note.empty() ? "at a bound" : ", at a bound";
    params.add_row({q.value("path", ""), general(q.value("initial", 0.0)),
                    general(q.value("final", 0.0)),
                    q["std_dev"].is_number() ? general(q["std_dev"].get<double>()) : "-",
                    general(q.value("lower", 0.0)), general(q.value("upper", 0.0)), note});
  }
  params.print(out);
  out << "\n";
  Table targets({"TARGET", "TYPE", "COST_BEFORE", "COST_AFTER", "BEFORE", "AFTER", "MEASURED"},
                {false, false, true, true, true, true, true});
  for (const auto& t : r["targets"]) {
    auto cell = [&](const char* key) {
      const auto it = t.find(key);
      return it != t.end() && it->is_number() ? general(it->get<double>()) : std::string("-");
    };
    const bool series = !t.contains("measured");
    targets.add_row({t.value("name", ""), t.value("type", ""), cell("cost_before"),
                     cell("cost_after"), series ? "rms " + cell("rms_before") : cell("before"),
                     series ? "rms " + cell("rms_after") : cell("after"), cell("measured")});
  }
  targets.print(out);
  for (const auto& w : r["warnings"]) out << "warning: " << w.get<std::string>() << "\n";
}

void write_file(const std::filesystem::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) throw CliError(ExitCode::kError, "cannot write " + file.string());
}

// DIR/result.json, history.csv and <calibrated_floater>.json as the offline command writes
// them, and curves.json.
void write_outputs(const v1::Calibration& c, const std::string& dir) {
  if (c.result_json().empty()) {
    throw CliError(ExitCode::kNotReady, "calibration " + std::to_string(c.id()) + " is " +
                                            state_name(c.state()) + ": it has no result to write");
  }
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw CliError(ExitCode::kError, "cannot create " + dir + ": " + ec.message());
  const std::filesystem::path d(dir);
  const json result = parse_json(c.result_json());
  write_file(d / "result.json", result.dump(2) + "\n");
  const json history = parse_json(c.history_json());
  std::string csv = "iteration,cost,gradient_max_norm,step_norm,step_accepted,wall_s";
  for (const auto& q : result["parameters"]) csv += ",\"" + q.value("path", "") + "\"";
  csv += "\n";
  char buf[64];
  for (const auto& h : history) {
    csv += std::to_string(h.value("iteration", 0));
    for (const char* key : {"cost", "gradient_max_norm", "step_norm"}) {
      std::snprintf(buf, sizeof buf, ",%.17g", h.value(key, 0.0));
      csv += buf;
    }
    csv += h.value("step_accepted", false) ? ",1" : ",0";
    std::snprintf(buf, sizeof buf, ",%.3f", h.value("wall_s", 0.0));
    csv += buf;
    for (const auto& q : result["parameters"]) {
      const auto& values = h["values"];
      const auto it = values.find(q.value("path", ""));
      std::snprintf(buf, sizeof buf, ",%.17g", it != values.end() ? it->get<double>() : NAN);
      csv += buf;
    }
    csv += "\n";
  }
  write_file(d / "history.csv", csv);
  write_file(d / "curves.json", parse_json(c.curves_json()).dump() + "\n");
  write_file(d / (c.calibrated_floater() + ".json"), parse_json(c.floater_json()).dump(2) + "\n");
}

// One line per iteration (and per change of state) on stderr.
class CalibrationProgress {
 public:
  explicit CalibrationProgress(Io& io) : io_(io) {}
  void update(const v1::Calibration& c) {
    const auto& p = c.progress();
    if (c.state() != last_state_) {
      io_.err << "calibration " << c.id() << ": " << state_name(c.state()) << "\n";
      last_state_ = c.state();
    }
    if (p.stage() == "iterating" && p.iteration() != last_iteration_) {
      last_iteration_ = p.iteration();
      io_.err << "calibration " << c.id() << ": iteration " << p.iteration() << "/"
              << p.max_iterations() << "  cost " << general(p.cost()) << "  radius "
              << general(p.trust_region_radius()) << (p.step_accepted() ? "" : " (rejected)")
              << "  engine runs " << p.engine_runs() << "  " << fixed(p.elapsed_s(), 1) << " s\n";
    }
    io_.err.flush();
  }

 private:
  Io& io_;
  v1::RunState last_state_ = v1::RUN_STATE_UNSPECIFIED;
  int last_iteration_ = -1;
};

}  // namespace

json inline_calibration_files(json spec, const std::string& spec_dir) {
  inline_files(spec,
               spec_dir.empty() ? std::filesystem::path(".") : std::filesystem::path(spec_dir), "");
  return spec;
}

void register_calibration_commands(CLI::App& app, Session& session) {
  auto o = std::make_shared<CalibrateOptions>();
  auto* calibrate = app.add_subcommand(
      "calibrate", "Submit a calibration (fit a floater's parameters to records and features)");
  calibrate->footer(
      "The spec is the offline calibrate command's (docs/calibration.md). Records given as\n"
      "{\"csv\": PATH} are read here (PATH relative to the spec's folder) and sent inline;\n"
      "{\"run\": ID}, {\"pair\": [ID, ID]} and {\"batch\": ID} name runs stored on the server.\n"
      "With --wait: one line per iteration on stderr, the result on stdout, exit 0 succeeded,\n"
      "6 failed, 7 cancelled.\n"
      "Examples:\n"
      "  basintwin calibrate spar-cal.json --wait\n"
      "  basintwin calibrate spar-cal.json --wait --out cal-out");
  calibrate->add_option("SPEC", o->spec_file, "The calibration spec (JSON file)")->required();
  calibrate->add_flag("--wait", o->wait, "Follow the fit until it ends");
  calibrate->add_option("--out", o->out_dir,
                        "With --wait: write result.json, history.csv, curves.json and the "
                        "fitted floater to this folder");
  calibrate->add_option("--label", o->label, "A label for the calibration");
  calibrate->callback([&session, o] {
    if (!o->out_dir.empty() && !o->wait) {
      throw invalid_input("--out", o->out_dir,
                          "only with --wait (or use `basintwin calibration ID --out DIR`)");
    }
    const std::string text = read_text(o->spec_file, "SPEC");
    json spec = json::parse(text, nullptr, false);
    if (spec.is_discarded()) throw invalid_input("SPEC", o->spec_file, "must be a JSON file");
    spec = inline_calibration_files(std::move(spec),
                                    std::filesystem::path(o->spec_file).parent_path().string());
    Client client = connect(session);
    v1::SubmitCalibrationRequest request;
    request.set_spec_json(spec.dump());
    request.set_label(o->label);
    v1::Calibration c;
    client.check(client.calibrations().Submit(client.context().get(), request, &c),
                 "submitting the calibration");
    session.io.err << "basintwin: calibration " << c.id() << " queued (" << c.name()
                   << ", fitted floater " << c.calibrated_floater() << ")\n";
    if (!o->wait) {
      if (session.options.output == OutputFormat::kJson) {
        print_json(session.io.out, to_json(c));
      } else {
        print_list(session.io.out, {c});
      }
      return;
    }
    CalibrationProgress progress(session.io);
    const v1::Calibration last =
        client.watch_calibration(c.id(), [&](const v1::Calibration& u) { progress.update(u); });
    session.exit = outcome_code(last.state());
    if (session.exit == ExitCode::kUnavailable) {
      throw CliError(ExitCode::kUnavailable, "the server stopped sending updates of calibration " +
                                                 std::to_string(c.id()) +
                                                 " before it finished (it may be restarting).");
    }
    if (last.state() == v1::RUN_STATE_FAILED) {
      session.io.err << "basintwin: calibration " << c.id() << " failed: " << last.error() << "\n";
    }
    const v1::Calibration full = client.get_calibration(c.id(), true);
    if (!o->out_dir.empty() && !full.result_json().empty()) write_outputs(full, o->out_dir);
    if (session.options.output == OutputFormat::kJson) {
      print_json(session.io.out, to_json(full));
    } else {
      print_details(session.io.out, full);
    }
  });

  auto list_options = std::make_shared<ListOptions>();
  auto* list = app.add_subcommand("calibrations", "List the server's calibrations, newest last");
  list->footer(
      "Examples:\n"
      "  basintwin calibrations\n"
      "  basintwin calibrations --state running");
  list->add_option("--state", list_options->state,
                   "queued, running, succeeded, failed or cancelled");
  list->callback([&session, list_options] {
    v1::ListCalibrationsRequest request;
    if (!list_options->state.empty()) request.set_state(parse_run_state(list_options->state));
    Client client = connect(session);
    std::vector<v1::Calibration> all;
    for (;;) {
      v1::ListCalibrationsResponse page;
      client.check(client.calibrations().List(client.context().get(), request, &page),
                   "listing calibrations");
      all.insert(all.end(), page.calibrations().begin(), page.calibrations().end());
      if (page.next_page_token().empty()) break;
      request.set_page_token(page.next_page_token());
    }
    if (session.options.output == OutputFormat::kJson) {
      json rows = json::array();
      for (const auto& c : all) rows.push_back(to_json(c));
      print_json(session.io.out, rows);
      return;
    }
    print_list(session.io.out, all);
  });

  auto show_options = std::make_shared<ShowOptions>();
  auto* show = app.add_subcommand(
      "calibration", "Show one calibration: state, progress, parameters, targets, warnings");
  show->footer(
      "Examples:\n"
      "  basintwin calibration 3\n"
      "  basintwin calibration 3 --floater-out spar-cal.json\n"
      "  basintwin calibration 3 --out cal-out\n"
      "  basintwin calibration 3 --output json | jq .result.parameters");
  show->add_option("ID", show_options->id, "Calibration id")->required();
  show->add_option("--floater-out", show_options->floater_out,
                   "Write the fitted floater definition to FILE");
  show->add_option("--out", show_options->out_dir,
                   "Write result.json, history.csv, curves.json and the fitted floater to DIR");
  show->callback([&session, show_options] {
    Client client = connect(session);
    const std::int64_t id = parse_id("ID", show_options->id);
    const v1::Calibration c = client.get_calibration(id, true);
    if (!show_options->floater_out.empty()) {
      if (c.floater_json().empty()) {
        throw CliError(ExitCode::kNotReady, "calibration " + std::to_string(id) + " is " +
                                                state_name(c.state()) +
                                                ": it has no fitted floater yet");
      }
      write_file(show_options->floater_out, parse_json(c.floater_json()).dump(2) + "\n");
      session.io.err << "basintwin: wrote " << show_options->floater_out << "\n";
    }
    if (!show_options->out_dir.empty()) write_outputs(c, show_options->out_dir);
    if (session.options.output == OutputFormat::kJson) {
      print_json(session.io.out, to_json(c));
    } else {
      print_details(session.io.out, c);
    }
  });

  auto cancel_id = std::make_shared<std::string>();
  auto* cancel = app.add_subcommand("cancel-calibration", "Cancel a queued or running calibration");
  cancel->footer(
      "A running fit stops within seconds. Exit code 8 when it already ended.\n"
      "Example:\n"
      "  basintwin cancel-calibration 3");
  cancel->add_option("ID", *cancel_id, "Calibration id")->required();
  cancel->callback([&session, cancel_id] {
    Client client = connect(session);
    const std::int64_t id = parse_id("ID", *cancel_id);
    v1::CancelCalibrationRequest request;
    request.set_id(id);
    v1::Calibration c;
    client.check(client.calibrations().Cancel(client.context().get(), request, &c),
                 "cancelling calibration " + std::to_string(id));
    session.io.err << "basintwin: cancel of calibration " << id << " requested\n";
    if (session.options.output == OutputFormat::kJson) {
      print_json(session.io.out, to_json(c));
    } else {
      print_list(session.io.out, {c});
    }
  });
}

}  // namespace basintwin::cli
