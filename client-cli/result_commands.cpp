// `basintwin series` and `basintwin decomposition`: downloading a run's time series and
// the harmonic parts of a pair or four-phase set, and the summary table of those parts.
#include <algorithm>
#include <memory>
#include <optional>

#include "client-cli/commands.hpp"
#include "client-cli/csv.hpp"
#include "client-cli/decomposition_summary.hpp"
#include "client-cli/output.hpp"

namespace basintwin::cli {

namespace {

struct SeriesOptions {
  std::string id;
  std::string channels;
  std::optional<double> from;
  std::optional<double> to;
  int decimation = 1;
  std::string out = "-";
};

struct DecompositionOptions {
  std::string id;
  int group = 0;
  std::string channels;
  std::string out;
  bool summary = false;
};

v1::SeriesSelection selection_of(const std::vector<std::string>& channels,
                                 std::optional<double> from, std::optional<double> to,
                                 int decimation) {
  if (from && to && *to < *from) {
    throw invalid_input("--to", general(*to), "must not be before --from = " + general(*from));
  }
  v1::SeriesSelection selection;
  for (const auto& c : channels) selection.add_channels(c);
  if (from) selection.set_start_time_s(*from);
  if (to) selection.set_end_time_s(*to);
  selection.set_decimation(decimation);
  return selection;
}

void report_written(Session& session, const std::string& path, const std::vector<Series>& series) {
  if (path == "-") return;
  std::size_t samples = 0;
  for (const auto& s : series) samples = std::max(samples, s.values.size());
  session.io.err << "basintwin: wrote " << series.size() << " channel(s) x " << samples
                 << " sample(s) to " << path << "\n";
}

// Channel names select parts: a name with a part suffix ("surge.odd") as it is, a bare
// channel ("surge") as every part of it the decomposition has.
std::vector<std::string> expand_parts(const std::vector<std::string>& names,
                                      const v1::Decomposition& decomposition) {
  std::vector<std::string> selected;
  for (const auto& name : names) {
    bool any = false;
    for (const auto& part : decomposition.parts()) {
      if (part.name() == name || part.name().starts_with(name + ".")) {
        if (std::find(selected.begin(), selected.end(), part.name()) == selected.end()) {
          selected.push_back(part.name());
        }
        any = true;
      }
    }
    if (!any) {
      std::string known;
      for (const auto& part : decomposition.parts())
        known += (known.empty() ? "" : ", ") + part.name();
      throw CliError(ExitCode::kNotFound, "--channels " + name +
                                              ": the decomposition has no such "
                                              "part; it has " +
                                              known + ".");
    }
  }
  return selected;
}

// "group 2 of 8 (m2F11)": which member of a multi-group batch a view shows.
std::string group_phrase(const v1::Decomposition& d, const BatchGroups& groups) {
  std::string text = "group " + std::to_string(d.group_index());
  if (groups.cases.size() > 1) text += " of " + std::to_string(groups.cases.size());
  const auto g = static_cast<std::size_t>(d.group_index());
  if (g < groups.cases.size() && !groups.cases[g].empty()) text += " (" + groups.cases[g] + ")";
  return text;
}

void print_decomposition(Session& session, const v1::Decomposition& d, const BatchGroups& groups) {
  if (session.options.output == OutputFormat::kJson) {
    nlohmann::json json = to_json(d);
    const auto g = static_cast<std::size_t>(d.group_index());
    json["group_count"] = groups.cases.size();
    json["case_name"] = g < groups.cases.size() ? groups.cases[g] : "";
    print_json(session.io.out, json);
    return;
  }
  auto& out = session.io.out;
  out << "batch      " << d.batch_id() << " (" << group_phrase(d, groups) << ")\n";
  const nlohmann::json json = to_json(d);
  out << "state      " << json["state"].get<std::string>() << "\n";
  out << "runs      ";
  for (int i = 0; i < d.run_ids_size(); ++i) {
    out << " " << d.run_ids(i) << " (" << general(d.phases_deg(i)) << " deg)";
  }
  out << "\n"
      << "analyzer   " << d.analyzer_version() << "\n"
      << "finished   " << utc_time(d.finished_at_unix_ms()) << "\n\n";
  Table table({"PART", "START[s]", "DT[s]", "SAMPLES"}, {false, true, true, true});
  for (const auto& p : d.parts()) {
    table.add_row(
        {p.name(), general(p.start_time_s()), general(p.dt_s()), std::to_string(p.sample_count())});
  }
  table.print(out);
}

}  // namespace

std::string BatchGroups::listing() const {
  constexpr std::size_t kShown = 12;
  std::string text;
  for (std::size_t g = 0; g < cases.size() && g < kShown; ++g) {
    text += (g == 0 ? "" : ", ") + std::to_string(g) + " " + (cases[g].empty() ? "?" : cases[g]);
  }
  if (cases.size() > kShown) text += ", ... and " + std::to_string(cases.size() - kShown) + " more";
  return text;
}

BatchGroups batch_groups(Client& client, std::int64_t batch_id) {
  const v1::Batch batch = client.get_batch(batch_id);
  BatchGroups groups;
  groups.cases.resize(static_cast<std::size_t>(std::max(batch.group_count(), 0)));
  v1::ListRunsRequest filter;
  filter.set_batch_id(batch_id);
  for (const auto& run : client.list_runs(filter)) {
    const auto g = static_cast<std::size_t>(run.group_index());
    if (g < groups.cases.size() && groups.cases[g].empty()) groups.cases[g] = run.case_name();
  }
  return groups;
}

void register_result_commands(CLI::App& app, Session& session) {
  auto series_options = std::make_shared<SeriesOptions>();
  auto* series = app.add_subcommand("series", "Download the time series of a finished run as CSV");
  series->footer(
      "CSV: a header row, time [s] first, one column per channel (docs/conventions.md),\n"
      "values written exactly as stored. Without --out the CSV goes to stdout.\n"
      "Examples:\n"
      "  basintwin series 5 --out f11-crest.csv\n"
      "  basintwin series 5 --channels eta.WG9,surge,pitch --from 25 --to 45 --out window.csv\n"
      "  basintwin series 5 --channels eta.WG1 --decimation 10 | head");
  series->add_option("ID", series_options->id, "Run id")->required();
  series->add_option("--channels", series_options->channels,
                     "Comma-separated channel names (default: every channel)");
  series->add_option("--from", series_options->from, "Start of the time window [s]");
  series->add_option("--to", series_options->to, "End of the time window [s]");
  series->add_option("--decimation", series_options->decimation, "Keep every n-th sample")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  series->add_option("--out", series_options->out, "CSV file to write ('-' for stdout)")
      ->capture_default_str();
  series->callback([&session, series_options] {
    const auto& o = *series_options;
    const std::int64_t id = parse_id("ID", o.id);
    std::vector<std::string> channels;
    if (!o.channels.empty()) channels = parse_channel_list("--channels", o.channels);
    const auto selection = selection_of(channels, o.from, o.to, o.decimation);
    Client client = connect(session);
    const auto data = client.stream_series(id, selection);
    write_csv_file(o.out, data, session.io.out);
    report_written(session, o.out, data);
  });

  auto d_options = std::make_shared<DecompositionOptions>();
  auto* decomposition = app.add_subcommand(
      "decomposition", "The harmonic parts of a pair or four-phase set, and their summary");
  decomposition->footer(
      "ID is the batch id of a pair or four-phase batch (`submit --paired` prints it); --group\n"
      "picks the group of a multi-case or sweep batch. Parts: <channel>.odd, .even, .even_sub,\n"
      ".even_super; four-phase sets .h0 to .h3. --summary: per channel the peak of each part\n"
      "relative to the peak of the odd part, as the paper quotes them: the server's summary,\n"
      "computed when it decomposed the pair (--channels keeps the rows and columns of the\n"
      "parts named).\n"
      "Exit code 8 while a member is unfinished, 6 when the analysis failed (its error is\n"
      "printed).\n"
      "Examples:\n"
      "  basintwin decomposition 3 --summary\n"
      "  basintwin decomposition 3 --channels eta.WG9,surge.odd --out parts.csv\n"
      "  basintwin decomposition 7 --group 2 --output json");
  decomposition->add_option("ID", d_options->id, "Batch id")->required();
  auto* group_option =
      decomposition->add_option("--group", d_options->group, "Group within the batch, from 0")
          ->check(CLI::NonNegativeNumber)
          ->capture_default_str();
  decomposition->add_option("--channels", d_options->channels,
                            "Channels (all their parts) or parts, comma-separated");
  decomposition->add_option("--out", d_options->out, "Write the parts as CSV ('-' for stdout)");
  decomposition->add_flag("--summary", d_options->summary,
                          "Print each part's peak relative to the odd peak, per channel");
  decomposition->callback([&session, d_options, group_option] {
    const auto& o = *d_options;
    const std::int64_t batch_id = parse_id("ID", o.id);
    std::vector<std::string> names;
    if (!o.channels.empty()) names = parse_channel_list("--channels", o.channels);
    Client client = connect(session);
    const BatchGroups groups = batch_groups(client, batch_id);
    if (o.group >= static_cast<int>(groups.cases.size()) && !groups.cases.empty()) {
      throw invalid_input("--group", std::to_string(o.group),
                          "batch " + std::to_string(batch_id) + " has groups 0 to " +
                              std::to_string(groups.cases.size() - 1) + " (" + groups.listing() +
                              ")");
    }
    if (groups.cases.size() > 1 && group_option->count() == 0) {
      // Group 0 of a matrix or sweep is one case of several: say so, and how to pick another.
      session.io.err << "basintwin: batch " << batch_id << " has " << groups.cases.size()
                     << " groups (" << groups.listing() << "); showing group 0"
                     << (groups.cases[0].empty() ? "" : " (" + groups.cases[0] + ")")
                     << ". Pick another with --group N.\n";
    }
    const v1::Decomposition d = client.get_decomposition(batch_id, o.group);
    if (d.state() == v1::DECOMPOSITION_STATE_PENDING) {
      throw CliError(ExitCode::kNotReady, "the decomposition of batch " + std::to_string(batch_id) +
                                              " is still being computed; try again shortly.");
    }
    if (d.state() == v1::DECOMPOSITION_STATE_FAILED) {
      // The server returns a failed analysis as a record with its error (and no parts).
      throw CliError(ExitCode::kRunFailed, "the decomposition of batch " +
                                               std::to_string(batch_id) + " failed: " + d.error());
    }
    if (o.out.empty() && !o.summary) {
      print_decomposition(session, d, groups);
      return;
    }
    std::vector<std::string> parts;
    if (!names.empty()) parts = expand_parts(names, d);
    if (!o.out.empty()) {
      const auto data =
          client.stream_decomposition(batch_id, o.group, selection_of(parts, {}, {}, 1));
      write_csv_file(o.out, data, session.io.out);
      report_written(session, o.out, data);
    }
    if (!o.summary) return;
    // The server's summary, computed when it decomposed the pair: nothing is downloaded or
    // recomputed for it.
    if (d.summary().channels_size() == 0) {
      throw CliError(ExitCode::kNotFound,
                     "the decomposition of batch " + std::to_string(batch_id) +
                         " has no per-channel summary on this server (its analyzer gives "
                         "none); its parts are there: --out parts.csv");
    }
    const auto summary = summary_rows(d.summary(), parts);
    if (session.options.output == OutputFormat::kJson) {
      const auto g = static_cast<std::size_t>(d.group_index());
      print_json(session.io.out,
                 {{"batch_id", d.batch_id()},
                  {"group_index", d.group_index()},
                  {"group_count", groups.cases.size()},
                  {"case_name", g < groups.cases.size() ? groups.cases[g] : ""},
                  {"run_ids", std::vector<std::int64_t>(d.run_ids().begin(), d.run_ids().end())},
                  {"channels", to_json(summary)},
                  {"server_summary", summary_of(d)}});
      return;
    }
    session.io.out << "batch " << d.batch_id() << " " << group_phrase(d, groups)
                   << ": peak of each part relative to the odd peak\n";
    print_summary_table(session.io.out, summary);
  });
}

}  // namespace basintwin::cli
