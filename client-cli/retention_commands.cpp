// `basintwin delete` and `basintwin prune`: retention, through the server's Delete and Prune
// (docs/server.md, "Retention"). The unit is the batch: a run goes with its whole batch.
#include <charconv>
#include <cmath>
#include <cstdio>
#include <memory>

#include "client-cli/commands.hpp"
#include "client-cli/output.hpp"

namespace basintwin::cli {

namespace {

struct DeleteOptions {
  std::vector<std::string> ids;
  bool batch = false;
  bool dry_run = false;
};

struct PruneOptions {
  std::string older_than;
  std::vector<std::string> states;
  std::vector<std::string> batches;
  bool dry_run = false;
};

std::string megabytes(std::int64_t bytes) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f MB", static_cast<double>(bytes) / 1e6);
  return text;
}

std::string ids_text(const google::protobuf::RepeatedField<std::int64_t>& ids) {
  std::string text;
  for (const auto id : ids) text += (text.empty() ? "" : ", ") + std::to_string(id);
  return text;
}

void print_report(Session& session, const v1::DeletionReport& report) {
  if (session.options.output == OutputFormat::kJson) {
    nlohmann::json kept = nlohmann::json::array();
    for (const auto& k : report.kept())
      kept.push_back({{"batch_id", k.batch_id()}, {"reason", k.reason()}});
    print_json(
        session.io.out,
        {{"dry_run", report.dry_run()},
         {"batch_ids",
          std::vector<std::int64_t>(report.batch_ids().begin(), report.batch_ids().end())},
         {"run_ids", std::vector<std::int64_t>(report.run_ids().begin(), report.run_ids().end())},
         {"decompositions", report.decompositions()},
         {"sample_bytes", report.sample_bytes()},
         {"file_bytes_before", report.file_bytes_before()},
         {"file_bytes_after", report.file_bytes_after()},
         {"kept", kept}});
    return;
  }
  auto& out = session.io.out;
  const std::string verb = report.dry_run() ? "would delete" : "deleted";
  if (report.batch_ids().empty()) {
    out << (report.dry_run() ? "nothing would be deleted\n" : "nothing was deleted\n");
  } else {
    out << verb << " " << report.batch_ids_size() << " batch(es) (" << ids_text(report.batch_ids())
        << "): " << report.run_ids_size() << " run(s) (" << ids_text(report.run_ids()) << "), "
        << report.decompositions() << " decomposition(s), " << megabytes(report.sample_bytes())
        << " of samples\n";
    if (!report.dry_run()) {
      out << "database file " << megabytes(report.file_bytes_before()) << " -> "
          << megabytes(report.file_bytes_after()) << "\n";
    }
  }
  for (const auto& k : report.kept())
    out << "kept batch " << k.batch_id() << ": " << k.reason() << "\n";
}

// "90" or "90s", "30m", "12h", "7d" -> seconds.
double parse_age(const std::string& text) {
  const std::string allowed =
      "must be an age: a number of seconds, or a number followed by s, m, h or d (e.g. 7d)";
  if (text.empty()) throw invalid_input("--older-than", "\"\"", allowed);
  double factor = 1.0;
  std::string number = text;
  switch (text.back()) {
    case 's':
      factor = 1.0;
      number.pop_back();
      break;
    case 'm':
      factor = 60.0;
      number.pop_back();
      break;
    case 'h':
      factor = 3600.0;
      number.pop_back();
      break;
    case 'd':
      factor = 86400.0;
      number.pop_back();
      break;
    default:
      break;
  }
  double value = 0.0;
  const auto [end, error] = std::from_chars(number.data(), number.data() + number.size(), value);
  if (number.empty() || error != std::errc() || end != number.data() + number.size() ||
      !std::isfinite(value) || value < 0.0) {
    throw invalid_input("--older-than", "\"" + text + "\"", allowed);
  }
  return value * factor;
}

}  // namespace

void register_retention_commands(CLI::App& app, Session& session) {
  auto delete_options = std::make_shared<DeleteOptions>();
  auto* remove = app.add_subcommand("delete", "Delete runs or batches and their stored data");
  remove->footer(
      "A run goes only with its whole batch (a pair is never split): name every run of the\n"
      "batch, or the batch with --batch. Active runs are refused (cancel them first), and so\n"
      "is a batch whose result a kept batch reuses. All or nothing: exit 8 naming why.\n"
      "Examples:\n"
      "  basintwin delete --batch 12 --dry-run      # what would go, and how many bytes\n"
      "  basintwin delete --batch 12 13\n"
      "  basintwin delete 41                        # a single run (its batch of one)");
  remove->add_option("ID", delete_options->ids, "Run ids (batch ids with --batch)")->required();
  remove->add_flag("--batch", delete_options->batch, "The ids are batch ids");
  remove->add_flag("--dry-run", delete_options->dry_run,
                   "Show what would be deleted; delete nothing");
  remove->callback([&session, delete_options] {
    v1::DeleteRequest request;
    for (const auto& text : delete_options->ids) {
      const std::int64_t id = parse_id("ID", text);
      if (delete_options->batch) {
        request.add_batch_ids(id);
      } else {
        request.add_run_ids(id);
      }
    }
    request.set_dry_run(delete_options->dry_run);
    Client client = connect(session);
    v1::DeletionReport report;
    client.check(client.runs().Delete(client.context().get(), request, &report), "deleting");
    print_report(session, report);
  });

  auto prune_options = std::make_shared<PruneOptions>();
  auto* prune = app.add_subcommand("prune", "Delete finished batches by age, state or id");
  prune->footer(
      "Deletes the finished batches that match every criterion given (at least one). Batches\n"
      "still needed are kept and listed with the reason: active ones, and those whose result a\n"
      "kept batch reuses.\n"
      "Examples:\n"
      "  basintwin prune --older-than 30d --dry-run\n"
      "  basintwin prune --state failed --state cancelled\n"
      "  basintwin prune --older-than 7d --state succeeded --batch 3 --batch 4");
  prune->add_option("--older-than", prune_options->older_than,
                    "Submitted longer ago than this: seconds, or 30m, 12h, 7d");
  prune->add_option("--state", prune_options->states,
                    "The batch's state: succeeded, failed or cancelled (repeatable)");
  prune->add_option("--batch", prune_options->batches, "Only this batch id (repeatable)");
  prune->add_flag("--dry-run", prune_options->dry_run,
                  "Show what would be deleted; delete nothing");
  prune->callback([&session, prune_options] {
    v1::PruneRequest request;
    if (!prune_options->older_than.empty()) {
      request.set_older_than_s(parse_age(prune_options->older_than));
    }
    for (const auto& state : prune_options->states) {
      const v1::RunState parsed = parse_run_state(state);
      if (parsed == v1::RUN_STATE_QUEUED || parsed == v1::RUN_STATE_RUNNING) {
        throw invalid_input("--state", state,
                            "must be succeeded, failed or cancelled: active batches are never "
                            "pruned (cancel them first)");
      }
      request.add_states(parsed);
    }
    for (const auto& batch : prune_options->batches)
      request.add_batch_ids(parse_id("--batch", batch));
    if (prune_options->older_than.empty() && prune_options->states.empty() &&
        prune_options->batches.empty()) {
      throw invalid_input("prune", "no criterion",
                          "give --older-than, --state or --batch (prune never deletes "
                          "everything unasked)");
    }
    request.set_dry_run(prune_options->dry_run);
    Client client = connect(session);
    v1::DeletionReport report;
    client.check(client.runs().Prune(client.context().get(), request, &report), "pruning");
    print_report(session, report);
  });
}

}  // namespace basintwin::cli
