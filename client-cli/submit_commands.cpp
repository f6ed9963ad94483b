// `basintwin submit` (one run, a pair or a four-phase set) and `basintwin batch` (the
// paper's matrix, a batch file, sweeps), and waiting for what they queued.
#include <fstream>
#include <memory>
#include <sstream>

#include "client-cli/commands.hpp"
#include "client-cli/output.hpp"
#include "client-cli/progress.hpp"

namespace basintwin::cli {

namespace {

const std::vector<double> kPairPhases{0.0, 180.0};
const std::vector<double> kFourPhases{0.0, 90.0, 180.0, 270.0};

std::string read_file(const std::string& option, const std::string& path) {
  std::ifstream in(path);
  if (!in) throw invalid_input(option, path, "cannot read the file");
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

nlohmann::json parse_json_file(const std::string& option, const std::string& path) {
  const std::string text = read_file(option, path);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {  // parse_error, or out_of_range for 1e999
    throw invalid_input(option, path, std::string("is not valid JSON (") + e.what() + ")");
  }
}

// Sets the phase shift psi of a spec: wave.phase_deg in the case schema (docs/cases.md),
// or a top-level phase_deg for specs without a wave object.
void set_phase(nlohmann::json& spec, double phase_deg) {
  if (spec.contains("wave") && spec["wave"].is_object()) {
    spec["wave"]["phase_deg"] = phase_deg;
  } else {
    spec["phase_deg"] = phase_deg;
  }
}

void print_submission(Session& session, const std::vector<v1::SubmitResponse>& responses) {
  if (session.options.output == OutputFormat::kJson) {
    nlohmann::json batches = nlohmann::json::array();
    for (const auto& r : responses) {
      nlohmann::json runs = nlohmann::json::array();
      for (const auto& run : r.runs()) runs.push_back(to_json(run));
      batches.push_back(
          {{"batch", to_json(r.batch())}, {"runs", runs}, {"reused_runs", r.reused_runs()}});
    }
    print_json(session.io.out,
               responses.size() == 1 ? batches[0] : nlohmann::json{{"batches", batches}});
    return;
  }
  for (const auto& r : responses) {
    session.io.out << batch_line(r.batch()) << "\n";
    print_runs_table(session.io.out, {r.runs().begin(), r.runs().end()});
  }
}

// After --wait: the final records of the batches, in the submission's shape.
std::vector<v1::SubmitResponse> refresh(Client& client,
                                        const std::vector<v1::SubmitResponse>& responses) {
  std::vector<v1::SubmitResponse> latest;
  for (const auto& r : responses) {
    v1::SubmitResponse next;
    *next.mutable_batch() = client.get_batch(r.batch().id());
    for (const auto id : next.batch().run_ids()) *next.add_runs() = client.get_run(id);
    next.set_reused_runs(r.reused_runs());
    latest.push_back(std::move(next));
  }
  return latest;
}

ExitCode worst(ExitCode a, ExitCode b) { return to_int(a) >= to_int(b) ? a : b; }

// Submits, prints the ids, and with `wait` follows the batches to their end.
void finish_submission(Client& client, Session& session, std::vector<v1::SubmitResponse> responses,
                       bool wait) {
  const bool json = session.options.output == OutputFormat::kJson;
  for (const auto& r : responses) {
    session.io.err << "basintwin: queued batch " << r.batch().id() << " ("
                   << kind_name(r.batch().kind()) << ", " << r.runs_size() << " run(s)";
    if (r.reused_runs() > 0) session.io.err << ", " << r.reused_runs() << " from stored results";
    session.io.err << ")\n";
  }
  // Without --wait (or in a table) the ids go to stdout at once; JSON waits for the outcome
  // so that stdout stays one document.
  if (!wait || !json) print_submission(session, responses);
  if (!wait) return;
  ExitCode outcome = ExitCode::kSuccess;
  for (const auto& r : responses) {
    outcome = worst(outcome, wait_for_batch(client, session, r.batch().id()));
  }
  const auto latest = refresh(client, responses);
  if (!json) session.io.out << "\n";
  print_submission(session, latest);
  for (const auto& r : latest) {
    if (r.batch().kind() != v1::BATCH_KIND_SINGLE && r.batch().state() == v1::RUN_STATE_SUCCEEDED) {
      if (r.batch().group_count() <= 1) {
        session.io.err << "basintwin: decomposition ready: basintwin decomposition "
                       << r.batch().id() << " --summary\n";
        continue;
      }
      // One line per group, naming its case: group 0 is one case of several.
      const BatchGroups groups = batch_groups(client, r.batch().id());
      session.io.err << "basintwin: decompositions ready, one per group of batch " << r.batch().id()
                     << ":\n";
      for (std::size_t g = 0; g < groups.cases.size(); ++g) {
        session.io.err << "  basintwin decomposition " << r.batch().id() << " --group " << g
                       << " --summary    # " << groups.cases[g] << "\n";
      }
    }
  }
  session.exit = outcome;
}

struct SubmitOptions {
  std::string case_name;
  std::string spec_file;
  double phase_deg = 0.0;
  bool paired = false;
  bool four_phase = false;
  bool wait = false;
  bool fresh = false;
  std::string label;
};

struct BatchOptions {
  std::string matrix;
  std::string file;
  std::vector<std::string> sweeps;
  bool four_phase = false;
  bool wait = false;
  bool fresh = false;
  std::string label;
};

void run_submit(Session& session, const SubmitOptions& o, bool phase_given) {
  if (o.case_name.empty() == o.spec_file.empty()) {
    throw CliError(ExitCode::kUsage, "give a catalogue CASE or --spec FILE (one of them).");
  }
  if (phase_given && !(o.phase_deg >= 0.0 && o.phase_deg < 360.0)) {
    throw invalid_input("--phase", general(o.phase_deg), "must be in [0, 360) deg");
  }
  Client client = connect(session);
  nlohmann::json spec;
  if (!o.spec_file.empty()) {
    spec = parse_json_file("--spec", o.spec_file);
    if (!spec.is_object()) throw invalid_input("--spec", o.spec_file, "must hold a JSON object");
  } else {
    spec = parse_or_string(client.case_spec(o.case_name));
  }
  if (phase_given) set_phase(spec, o.phase_deg);
  v1::SubmitResponse response;
  if (o.paired || o.four_phase) {
    v1::SubmitPairRequest request;
    request.add_base_specs_json(spec.dump());
    for (const double phase : o.four_phase ? kFourPhases : kPairPhases)
      request.add_phases_deg(phase);
    request.set_fresh(o.fresh);
    request.set_label(o.label);
    client.check(client.runs().SubmitPair(client.context().get(), request, &response),
                 "submitting the pair");
  } else {
    v1::SubmitRunRequest request;
    request.set_spec_json(spec.dump());
    request.set_fresh(o.fresh);
    request.set_label(o.label);
    client.check(client.runs().SubmitRun(client.context().get(), request, &response),
                 "submitting the run");
  }
  finish_submission(client, session, {response}, o.wait);
}

// A batch file (docs/cli.md): {"label", "cases": [name or spec, ...], "phases_deg",
// "sweep": {"steepness": [...], "spreading": [...], "tp": [...]}, "fresh"}.
struct BatchPlan {
  std::vector<std::string> specs;
  std::vector<double> phases = kPairPhases;
  std::vector<SweepAxis> sweeps;
  std::string label;
  bool fresh = false;
};

std::vector<double> number_list(const nlohmann::json& value, const std::string& field) {
  if (!value.is_array() || value.empty()) {
    throw invalid_input(field, value.dump(), "must be a non-empty array of numbers");
  }
  std::vector<double> numbers;
  for (const auto& item : value) {
    if (!item.is_number()) throw invalid_input(field, value.dump(), "must hold numbers only");
    numbers.push_back(item.get<double>());
  }
  return numbers;
}

BatchPlan read_batch_file(Client& client, const std::string& path) {
  const nlohmann::json file = parse_json_file("--file", path);
  if (!file.is_object()) throw invalid_input("--file", path, "must hold a JSON object");
  BatchPlan plan;
  nlohmann::json cases;
  for (const auto& [key, value] : file.items()) {
    if (key == "label") {
      if (!value.is_string())
        throw invalid_input(path + ": label", value.dump(), "must be a string");
      plan.label = value.get<std::string>();
    } else if (key == "fresh") {
      if (!value.is_boolean())
        throw invalid_input(path + ": fresh", value.dump(), "must be true or false");
      plan.fresh = value.get<bool>();
    } else if (key == "phases_deg") {
      plan.phases = number_list(value, path + ": phases_deg");
    } else if (key == "cases") {
      if (!value.is_array() || value.empty()) {
        throw invalid_input(path + ": cases", value.dump(),
                            "must be a non-empty array of case names or case specs");
      }
      for (std::size_t i = 0; i < value.size(); ++i) {
        const auto& item = value[i];
        if (!item.is_string() && !item.is_object()) {
          throw invalid_input(path + ": cases[" + std::to_string(i) + "]", item.dump(),
                              "must be a catalogue case name or a case spec object");
        }
      }
      cases = value;
    } else if (key == "sweep") {
      if (!value.is_object())
        throw invalid_input(path + ": sweep", value.dump(), "must be an object");
      for (const auto& [axis, values] : value.items()) {
        std::string text = axis + "=";
        for (const double v : number_list(values, path + ": sweep." + axis))
          text += general(v) + ",";
        text.pop_back();
        plan.sweeps.push_back(parse_sweep(text));
      }
    } else {
      throw invalid_input(path + ": " + key, value.dump(),
                          "is not a batch-file field (label, cases, phases_deg, sweep, fresh)");
    }
  }
  if (cases.empty()) throw invalid_input(path + ": cases", "missing", "the file must list cases");
  // Names are looked up only once the whole file is known to be well-formed.
  for (const auto& item : cases) {
    plan.specs.push_back(item.is_string()
                             ? parse_or_string(client.case_spec(item.get<std::string>())).dump()
                             : item.dump());
  }
  return plan;
}

void run_batch(Session& session, const BatchOptions& o) {
  if (o.matrix.empty() == o.file.empty()) {
    throw CliError(ExitCode::kUsage, "give --matrix paper or --file BATCH.json (one of them).");
  }
  if (!o.matrix.empty() && o.matrix != "paper") {
    throw invalid_input("--matrix", o.matrix, "must be paper (the paper's test matrix)");
  }
  std::vector<SweepAxis> sweeps;
  for (const auto& text : o.sweeps) sweeps.push_back(parse_sweep(text));
  Client client = connect(session);
  BatchPlan plan;
  if (!o.file.empty()) {
    plan = read_batch_file(client, o.file);
  } else {
    // The paper's matrix: every crest-focused (phase 0) wave case of the catalogue; the
    // server makes each one's trough twin.
    plan.label = "paper-matrix";
    for (const auto& c : client.list_cases()) {
      if (c.phase_deg() == 0.0 && c.wave_type() != "still") {
        plan.specs.push_back(parse_or_string(client.case_spec(c.name())).dump());
      }
    }
    if (plan.specs.empty()) {
      throw CliError(ExitCode::kNotFound, "the server's catalogue has no crest (phase 0) case.");
    }
  }
  if (o.four_phase) plan.phases = kFourPhases;
  if (!o.label.empty()) plan.label = o.label;
  plan.fresh = plan.fresh || o.fresh;
  sweeps.insert(sweeps.end(), plan.sweeps.begin(), plan.sweeps.end());

  std::vector<v1::SubmitResponse> responses;
  if (sweeps.empty()) {
    v1::SubmitPairRequest request;
    for (const auto& spec : plan.specs) request.add_base_specs_json(spec);
    for (const double phase : plan.phases) request.add_phases_deg(phase);
    request.set_fresh(plan.fresh);
    request.set_label(plan.label);
    v1::SubmitResponse response;
    client.check(client.runs().SubmitPair(client.context().get(), request, &response),
                 "submitting the batch");
    responses.push_back(std::move(response));
  } else {
    // One sweep batch per base case: SubmitSweep takes a single base spec.
    for (const auto& spec : plan.specs) {
      v1::SubmitSweepRequest request;
      request.set_base_spec_json(spec);
      for (const auto& axis : sweeps) {
        for (const double v : axis.values) {
          switch (axis.parameter) {
            case SweepAxis::Parameter::kSteepness:
              request.add_steepness_scales(v);
              break;
            case SweepAxis::Parameter::kSpreading:
              request.add_spreading_deg(v);
              break;
            case SweepAxis::Parameter::kTp:
              request.add_tp_s(v);
              break;
          }
        }
      }
      for (const double phase : plan.phases) request.add_phases_deg(phase);
      request.set_fresh(plan.fresh);
      request.set_label(plan.label);
      v1::SubmitResponse response;
      client.check(client.runs().SubmitSweep(client.context().get(), request, &response),
                   "submitting the sweep");
      responses.push_back(std::move(response));
    }
  }
  finish_submission(client, session, std::move(responses), o.wait);
}

}  // namespace

ExitCode wait_for_batch(Client& client, Session& session, std::int64_t batch_id) {
  v1::Batch last;
  {
    ProgressDisplay display(session.io, "batch " + std::to_string(batch_id));
    last = client.watch_batch(
        batch_id, [&](const v1::Batch& batch) { display.update(batch.state(), batch.progress()); });
  }
  const ExitCode code = outcome_code(last.state());
  if (code == ExitCode::kRunFailed) {
    for (const auto id : last.run_ids()) {
      const v1::Run run = client.get_run(id);
      if (run.state() == v1::RUN_STATE_FAILED) {
        session.io.err << "basintwin: run " << run.id() << " (" << run.case_name() << ", phase "
                       << general(run.phase_deg()) << ") failed: " << run.error() << "\n";
      }
    }
    if (last.state() == v1::RUN_STATE_FAILED) {
      session.io.err << "basintwin: batch " << batch_id << " failed.\n";
    }
  } else if (code == ExitCode::kRunCancelled) {
    session.io.err << "basintwin: batch " << batch_id << " was cancelled.\n";
  } else if (code == ExitCode::kUnavailable) {
    throw CliError(code, "the server stopped sending updates of batch " + std::to_string(batch_id) +
                             " before it finished (it may be "
                             "restarting); `basintwin watch --batch " +
                             std::to_string(batch_id) + "` follows it again.");
  }
  return code;
}

void register_submit_commands(CLI::App& app, Session& session) {
  auto submit_options = std::make_shared<SubmitOptions>();
  auto* submit =
      app.add_subcommand("submit", "Submit a run, a crest/trough pair or a four-phase set");
  submit->footer(
      "Prints the batch and run ids on stdout. --wait follows the progress on stderr and exits\n"
      "with the outcome (0 succeeded, 6 failed, 7 cancelled).\n"
      "Examples:\n"
      "  basintwin submit F11 --paired --wait      # F11 at psi = 0 and 180 deg\n"
      "  basintwin submit F14 --four-phase         # psi = 0, 90, 180, 270 deg\n"
      "  basintwin submit F11 --phase 90\n"
      "  basintwin submit --spec my-case.json --wait");
  submit->add_option("CASE", submit_options->case_name, "Catalogue case name (basintwin cases)");
  auto* spec = submit->add_option("--spec", submit_options->spec_file,
                                  "Case spec JSON file (docs/cases.md) instead of a CASE");
  auto* phase = submit->add_option("--phase", submit_options->phase_deg,
                                   "Phase shift psi of a single run [deg], in [0, 360)");
  auto* paired = submit->add_flag("--paired", submit_options->paired,
                                  "Submit the crest/trough pair (psi = 0 and 180 deg)");
  auto* four = submit->add_flag("--four-phase", submit_options->four_phase,
                                "Submit the four-phase set (psi = 0, 90, 180, 270 deg)");
  paired->excludes(four);
  phase->excludes(paired)->excludes(four);
  spec->excludes(submit->get_option("CASE"));
  submit->add_flag("--wait", submit_options->wait, "Follow progress; exit with the outcome");
  submit->add_flag("--fresh", submit_options->fresh,
                   "Run even when an identical spec has a stored result");
  submit->add_option("--label", submit_options->label, "Label of the batch (default: the case)");
  submit->callback([&session, submit_options, phase] {
    run_submit(session, *submit_options, phase->count() > 0);
  });

  auto batch_options = std::make_shared<BatchOptions>();
  auto* batch = app.add_subcommand(
      "batch", "Submit paired crest/trough batches: the paper's matrix, a batch file, sweeps");
  batch->footer(
      "--matrix paper submits every crest (phase 0) wave case of the server's catalogue as a\n"
      "pair. --sweep makes one sweep batch per base case over the Cartesian product of the\n"
      "swept values (steepness: factors on the focus amplitude; spreading: sigma_theta [deg];\n"
      "tp: peak period [s]).\n"
      "Batch file: {\"label\": \"L\", \"cases\": [\"F11\", {...spec...}], \"phases_deg\": [0, "
      "180],\n"
      "             \"sweep\": {\"steepness\": [1, 1.2]}, \"fresh\": false}\n"
      "Examples:\n"
      "  basintwin batch --matrix paper --wait\n"
      "  basintwin batch --file campaign.json\n"
      "  basintwin batch --file f14.json --sweep steepness=1,1.2,1.44 --sweep spreading=0,20");
  auto* matrix =
      batch->add_option("--matrix", batch_options->matrix, "paper: the paper's test matrix");
  auto* file = batch->add_option("--file", batch_options->file, "Batch file (JSON, see below)");
  matrix->excludes(file);
  batch->add_option("--sweep", batch_options->sweeps,
                    "steepness=F,...  spreading=DEG,...  tp=S,...  (repeatable)");
  batch->add_flag("--four-phase", batch_options->four_phase,
                  "Four-phase sets (psi = 0, 90, 180, 270) instead of pairs");
  batch->add_flag("--wait", batch_options->wait, "Follow progress; exit with the outcome");
  batch->add_flag("--fresh", batch_options->fresh, "Ignore stored results");
  batch->add_option("--label", batch_options->label, "Label of the batch(es)");
  batch->callback([&session, batch_options] { run_batch(session, *batch_options); });
}

}  // namespace basintwin::cli
