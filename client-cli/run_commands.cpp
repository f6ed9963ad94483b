// `basintwin runs`, `show`, `watch` and `cancel`: the state of runs and batches.
#include <memory>

#include "client-cli/commands.hpp"
#include "client-cli/output.hpp"
#include "client-cli/progress.hpp"

namespace basintwin::cli {

namespace {

struct RunsOptions {
  std::string state;
  std::string batch;
  std::string case_name;
  bool newest_first = false;
  std::string limit;
  std::string before;
};

struct IdOptions {
  std::string id;
  bool batch = false;
};

void show_run(Session& session, Client& client, std::int64_t run_id) {
  const v1::Run run = client.get_run(run_id);
  std::vector<v1::ChannelInfo> channels;
  if (run.state() == v1::RUN_STATE_SUCCEEDED) channels = client.list_channels(run_id);
  if (session.options.output == OutputFormat::kJson) {
    nlohmann::json json = to_json(run, true);
    json["channels"] = nlohmann::json::array();
    for (const auto& c : channels) json["channels"].push_back(to_json(c));
    print_json(session.io.out, json);
    return;
  }
  auto& out = session.io.out;
  out << "run        " << run.id() << "\n"
      << "case       " << run.case_name() << "\n"
      << "batch      " << run.batch_id() << " (group " << run.group_index() << ")\n"
      << "phase      " << general(run.phase_deg()) << " deg\n"
      << "source     " << source_name(run.source()) << "\n"
      << "state      " << state_name(run.state()) << " " << percent(run.progress()) << "\n";
  if (!run.error().empty()) out << "error      " << run.error() << "\n";
  out << "engine     " << run.engine_version() << "\n"
      << "spec hash  " << run.spec_hash() << "\n"
      << "created    " << utc_time(run.created_at_unix_ms()) << "\n"
      << "started    " << utc_time(run.started_at_unix_ms()) << "\n"
      << "finished   " << utc_time(run.finished_at_unix_ms()) << "\n";
  if (run.reused_from_run_id() > 0)
    out << "reused     from run " << run.reused_from_run_id() << "\n";
  if (!run.worker().empty()) out << "worker     " << run.worker() << "\n";
  if (run.attempts() > 1) out << "attempts   " << run.attempts() << "\n";
  if (!run.executor_job().empty()) out << "job        " << run.executor_job() << "\n";
  if (!channels.empty()) {
    out << "\n";
    Table table({"CHANNEL", "START[s]", "DT[s]", "SAMPLES", "CHECKSUM"},
                {false, true, true, true, false});
    for (const auto& c : channels) {
      table.add_row({c.name(), general(c.start_time_s()), general(c.dt_s()),
                     std::to_string(c.sample_count()), c.checksum()});
    }
    table.print(out);
  }
}

void show_batch(Session& session, Client& client, std::int64_t batch_id) {
  const v1::Batch batch = client.get_batch(batch_id);
  v1::ListRunsRequest filter;
  filter.set_batch_id(batch_id);
  const auto runs = client.list_runs(filter);
  if (session.options.output == OutputFormat::kJson) {
    nlohmann::json json = to_json(batch);
    json["runs"] = nlohmann::json::array();
    for (const auto& run : runs) json["runs"].push_back(to_json(run));
    print_json(session.io.out, json);
    return;
  }
  session.io.out << batch_line(batch) << "\n";
  print_runs_table(session.io.out, runs);
}

}  // namespace

void register_run_commands(CLI::App& app, Session& session) {
  auto runs_options = std::make_shared<RunsOptions>();
  auto* runs = app.add_subcommand("runs", "List runs, newest last (or first), with filters");
  runs->footer(
      "Examples:\n"
      "  basintwin runs\n"
      "  basintwin runs --newest-first --limit 20\n"
      "  basintwin runs --newest-first --limit 20 --before 4711   # the next 20, older\n"
      "  basintwin runs --state running\n"
      "  basintwin runs --batch 3 --output json | jq '.[].id'");
  runs->add_option("--state", runs_options->state,
                   "queued, running, succeeded, failed or cancelled");
  runs->add_option("--batch", runs_options->batch, "Only the runs of this batch id");
  runs->add_option("--case", runs_options->case_name, "Only runs of this case name");
  runs->add_flag("--newest-first", runs_options->newest_first,
                 "Newest run first (the server pages in that order)");
  runs->add_option("--limit", runs_options->limit, "At most N runs (the first N of the order)");
  runs->add_option("--before", runs_options->before, "Only runs with an id below ID");
  runs->callback([&session, runs_options] {
    v1::ListRunsRequest filter;
    std::optional<std::int64_t> limit;
    if (!runs_options->limit.empty()) limit = parse_count("--limit", runs_options->limit);
    if (!runs_options->before.empty()) {
      filter.set_before_id(parse_id("--before", runs_options->before));
    }
    if (runs_options->newest_first) filter.set_order(v1::LIST_ORDER_NEWEST_FIRST);
    if (!runs_options->state.empty()) filter.set_state(parse_run_state(runs_options->state));
    if (!runs_options->batch.empty()) filter.set_batch_id(parse_id("--batch", runs_options->batch));
    filter.set_case_name(runs_options->case_name);
    Client client = connect(session);
    const auto list = client.list_runs(filter, limit);
    if (session.options.output == OutputFormat::kJson) {
      nlohmann::json rows = nlohmann::json::array();
      for (const auto& run : list) rows.push_back(to_json(run));
      print_json(session.io.out, rows);
      return;
    }
    print_runs_table(session.io.out, list);
  });

  auto show_options = std::make_shared<IdOptions>();
  auto* show = app.add_subcommand("show", "Show one run (its spec hash, times, channels) or batch");
  show->footer(
      "Examples:\n"
      "  basintwin show 5\n"
      "  basintwin show 5 --output json | jq .spec\n"
      "  basintwin show --batch 3");
  show->add_option("ID", show_options->id, "Run id (batch id with --batch)")->required();
  show->add_flag("--batch", show_options->batch, "ID is a batch id");
  show->callback([&session, show_options] {
    Client client = connect(session);
    if (show_options->batch) {
      show_batch(session, client, parse_id("ID", show_options->id));
    } else {
      show_run(session, client, parse_id("ID", show_options->id));
    }
  });

  auto watch_options = std::make_shared<IdOptions>();
  auto* watch = app.add_subcommand("watch", "Follow a run or batch until it ends");
  watch->footer(
      "A live progress bar on a terminal, plain lines otherwise (on stderr). Exits with the\n"
      "outcome: 0 succeeded, 6 failed, 7 cancelled. The final record goes to stdout.\n"
      "Examples:\n"
      "  basintwin watch 5\n"
      "  basintwin watch --batch 3 2> progress.log");
  watch->add_option("ID", watch_options->id, "Run id (batch id with --batch)")->required();
  watch->add_flag("--batch", watch_options->batch, "ID is a batch id");
  watch->callback([&session, watch_options] {
    Client client = connect(session);
    const std::int64_t id = parse_id("ID", watch_options->id);
    if (watch_options->batch) {
      session.exit = wait_for_batch(client, session, id);
      show_batch(session, client, id);
      return;
    }
    v1::Run last;
    {
      ProgressDisplay display(session.io, "run " + std::to_string(id));
      last = client.watch_run(
          id, [&](const v1::Run& run) { display.update(run.state(), run.progress()); });
    }
    session.exit = outcome_code(last.state());
    if (session.exit == ExitCode::kUnavailable) {
      throw CliError(ExitCode::kUnavailable, "the server stopped sending updates of run " +
                                                 std::to_string(id) +
                                                 " before it finished (it may be restarting).");
    }
    if (last.state() == v1::RUN_STATE_FAILED) {
      session.io.err << "basintwin: run " << id << " failed: " << last.error() << "\n";
    }
    if (session.options.output == OutputFormat::kJson) {
      print_json(session.io.out, to_json(last));
    } else {
      print_runs_table(session.io.out, {last});
    }
  });

  auto cancel_options = std::make_shared<IdOptions>();
  auto* cancel = app.add_subcommand("cancel", "Cancel a queued or running run (or batch)");
  cancel->footer(
      "Exit code 8 when it already ended.\n"
      "Examples:\n"
      "  basintwin cancel 5\n"
      "  basintwin cancel --batch 3");
  cancel->add_option("ID", cancel_options->id, "Run id (batch id with --batch)")->required();
  cancel->add_flag("--batch", cancel_options->batch,
                   "ID is a batch id: cancel every active member");
  cancel->callback([&session, cancel_options] {
    Client client = connect(session);
    const std::int64_t id = parse_id("ID", cancel_options->id);
    const bool json = session.options.output == OutputFormat::kJson;
    if (cancel_options->batch) {
      v1::CancelBatchRequest request;
      request.set_batch_id(id);
      v1::Batch batch;
      client.check(client.runs().CancelBatch(client.context().get(), request, &batch),
                   "cancelling batch " + std::to_string(id));
      session.io.err << "basintwin: cancelled the active runs of batch " << id << "\n";
      if (json) {
        print_json(session.io.out, to_json(batch));
      } else {
        session.io.out << batch_line(batch) << "\n";
      }
      return;
    }
    v1::CancelRunRequest request;
    request.set_run_id(id);
    v1::Run run;
    client.check(client.runs().CancelRun(client.context().get(), request, &run),
                 "cancelling run " + std::to_string(id));
    session.io.err << "basintwin: cancelled run " << id << "\n";
    if (json) {
      print_json(session.io.out, to_json(run));
    } else {
      print_runs_table(session.io.out, {run});
    }
  });
}

}  // namespace basintwin::cli
