// `basintwin upload` (a measured record as a run that pairs like a simulation) and
// `basintwin compare` (comparison metrics of two runs, from the server's CompareRuns).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <memory>
#include <optional>

#include "client-cli/commands.hpp"
#include "client-cli/csv.hpp"
#include "client-cli/output.hpp"

namespace basintwin::cli {

namespace {

// Samples per UploadData message: 8192 float64 = 64 KiB, far below the message limit.
constexpr std::size_t kUploadChunkSamples = 8192;

struct UploadOptions {
  std::string file;
  double phase_deg = 0.0;
  std::string label;
  std::string pair_with;
  std::string kind = "pair";
};

struct CompareOptions {
  std::string a;
  std::string b;
  std::string channels;
  std::optional<double> from;
  std::optional<double> to;
  bool decompositions = false;
  std::string parts;
  bool series = false;
  int decimation = 1;
};

// "12" or "12:3": a batch id and its group (default 0).
v1::DecompositionRef parse_decomposition_ref(const std::string& argument, const std::string& text) {
  v1::DecompositionRef ref;
  const auto colon = text.find(':');
  ref.set_batch_id(parse_id(argument, text.substr(0, colon)));
  if (colon != std::string::npos) {
    const std::string group = text.substr(colon + 1);
    int value = -1;
    const auto [end, error] = std::from_chars(group.data(), group.data() + group.size(), value);
    if (group.empty() || error != std::errc() || end != group.data() + group.size() || value < 0) {
      throw invalid_input(argument, "\"" + text + "\"",
                          "must be BATCH or BATCH:GROUP (a batch id, a group index >= 0)");
    }
    ref.set_group_index(value);
  }
  return ref;
}

std::string ref_text(const v1::DecompositionRef& ref) {
  return "batch " + std::to_string(ref.batch_id()) + " group " + std::to_string(ref.group_index());
}

// The metrics of one compared channel or part in the stable JSON (docs/cli.md), without its
// name: `compare` adds "channel", `compare --decompositions` "part", "channel" and "kind".
nlohmann::json metrics_json(const v1::ChannelComparison& c) {
  return {{"samples", c.samples()},
          {"peak_a", c.peak_a()},
          {"peak_b", c.peak_b()},
          {"peak_ratio", c.peak_ratio()},
          {"rms_diff", c.rms_diff()},
          {"nrmse", c.nrmse()},
          {"correlation", c.correlation()},
          {"lag_s", c.lag_s()},
          {"correlation_at_lag", c.correlation_at_lag()},
          {"start_time_s", c.start_time_s()},
          {"end_time_s", c.end_time_s()},
          {"unit", c.unit()},
          {"negligible", c.negligible()}};
}

// CompareDecompositions on the server: decomposition B against A part by part.
void run_compare_decompositions(Session& session, const CompareOptions& o) {
  v1::CompareDecompositionsRequest request;
  *request.mutable_a() = parse_decomposition_ref("ID_A", o.a);
  *request.mutable_b() = parse_decomposition_ref("ID_B", o.b);
  if (o.from && o.to && *o.to <= *o.from) {
    throw invalid_input("--to", general(*o.to), "must be after --from = " + general(*o.from));
  }
  if (!o.parts.empty()) {
    for (const auto& p : parse_channel_list("--parts", o.parts)) request.add_parts(p);
  }
  if (o.from) request.set_from_s(*o.from);
  if (o.to) request.set_to_s(*o.to);
  if (o.decimation < 1) {
    throw invalid_input("--decimation", std::to_string(o.decimation), "must be >= 1");
  }
  request.set_include_series(o.series);
  request.set_decimation(o.decimation);
  Client client = connect(session);
  v1::CompareDecompositionsResponse response;
  client.check(
      client.runs().CompareDecompositions(client.context().get(), request, &response),
      "comparing the decompositions of " + ref_text(request.a()) + " and " + ref_text(request.b()));
  if (session.options.output == OutputFormat::kJson) {
    nlohmann::json parts = nlohmann::json::array();
    for (const auto& p : response.parts()) {
      nlohmann::json row = metrics_json(p.comparison());
      row["part"] = p.part();
      row["channel"] = p.channel();
      row["kind"] = p.kind();
      if (o.series) {
        row["series"] = {
            {"start_time_s", p.start_time_s()},
            {"dt_s", p.dt_s()},
            {"a", std::vector<double>(p.a().begin(), p.a().end())},
            {"b", std::vector<double>(p.b().begin(), p.b().end())},
            {"difference", std::vector<double>(p.difference().begin(), p.difference().end())}};
      }
      parts.push_back(std::move(row));
    }
    print_json(session.io.out,
               {{"a", {{"batch_id", request.a().batch_id()}, {"group", request.a().group_index()}}},
                {"b", {{"batch_id", request.b().batch_id()}, {"group", request.b().group_index()}}},
                {"parts", parts}});
    return;
  }
  session.io.out << "B = " << ref_text(request.b()) << " against A = " << ref_text(request.a())
                 << ", part by part\n";
  v1::CompareRunsResponse table;
  for (const auto& p : response.parts()) *table.add_comparisons() = p.comparison();
  print_comparison_table(session.io.out, table);
}

// The unit of a channel named as in docs/conventions.md; empty when the name is not one.
std::string unit_of(const std::string& name) {
  if (name.starts_with("eta.") || name == "paddle.stroke" || name == "surge" || name == "sway" ||
      name == "heave") {
    return "m";
  }
  if (name == "roll" || name == "pitch" || name == "yaw") return "deg";
  if (name.starts_with("tension.") || name.starts_with("force.F")) return "N";
  if (name.starts_with("force.M")) return "N m";
  return "";
}

void run_upload(Session& session, const UploadOptions& o) {
  if (!(o.phase_deg >= 0.0 && o.phase_deg < 360.0)) {
    throw invalid_input("--phase", general(o.phase_deg), "must be in [0, 360) deg");
  }
  if (o.label.empty()) throw invalid_input("--label", "\"\"", "must name the measured case");
  const auto series = read_csv(o.file);
  Client client = connect(session);
  v1::UploadChunk first;
  v1::UploadMetadata& metadata = *first.mutable_metadata();
  metadata.set_case_name(o.label);
  metadata.set_phase_deg(o.phase_deg);
  if (!o.pair_with.empty()) {
    // Join the batch (and group) of the run uploaded first, e.g. the crest of a pair.
    const v1::Run partner = client.get_run(parse_id("--pair-with", o.pair_with));
    if (partner.source() != v1::RUN_SOURCE_MEASURED) {
      throw invalid_input(
          "--pair-with", o.pair_with,
          "run " + o.pair_with + " is a simulation (batch " + std::to_string(partner.batch_id()) +
              "); --pair-with takes the id of the measured twin uploaded before. Upload the "
              "first record of the measured pair without --pair-with (--kind pair), then this "
              "one with --pair-with <its run id>; then set the measured pair beside the "
              "simulated one: `basintwin compare <measured run> " +
              o.pair_with + "` per run, or the dashboard's pair comparison (?view=compare&pairs=" +
              std::to_string(partner.batch_id()) + ",<measured batch>)");
    }
    metadata.set_batch_id(partner.batch_id());
    metadata.set_group_index(partner.group_index());
  } else if (o.kind == "single") {
    metadata.set_new_batch_kind(v1::BATCH_KIND_SINGLE);
  } else if (o.kind == "pair") {
    metadata.set_new_batch_kind(v1::BATCH_KIND_PAIR);
  } else {
    metadata.set_new_batch_kind(v1::BATCH_KIND_FOUR_PHASE);
  }
  for (const auto& s : series) {
    v1::ChannelInfo& info = *metadata.add_channels();
    info.set_name(s.name);
    info.set_start_time_s(s.start_time_s);
    info.set_dt_s(s.dt_s);
    info.set_sample_count(static_cast<std::int64_t>(s.values.size()));
    if (const std::string unit = unit_of(s.name); !unit.empty()) {
      (*metadata.mutable_units())[s.name] = unit;
    }
  }
  metadata.set_metadata_json(nlohmann::json{{"source_file", o.file}}.dump());

  auto context = client.context(Client::Deadline::kStream);
  v1::UploadResponse response;
  auto writer = client.runs().UploadMeasuredRun(context.get(), &response);
  bool open = writer->Write(first);
  for (const auto& s : series) {
    for (std::size_t begin = 0; open && begin < s.values.size(); begin += kUploadChunkSamples) {
      const std::size_t end = std::min(s.values.size(), begin + kUploadChunkSamples);
      v1::UploadChunk chunk;
      chunk.mutable_data()->set_channel(s.name);
      chunk.mutable_data()->mutable_values()->Add(s.values.begin() + static_cast<long>(begin),
                                                  s.values.begin() + static_cast<long>(end));
      open = writer->Write(chunk);
    }
  }
  writer->WritesDone();
  client.check(writer->Finish(), "uploading " + o.file);
  session.io.err << "basintwin: uploaded " << series.size() << " channel(s) of " << o.file
                 << " as run " << response.run().id() << " in batch " << response.batch().id()
                 << "\n";
  if (session.options.output == OutputFormat::kJson) {
    print_json(session.io.out,
               {{"run", to_json(response.run())}, {"batch", to_json(response.batch())}});
    return;
  }
  session.io.out << batch_line(response.batch()) << "\n";
  print_runs_table(session.io.out, {response.run()});
}

// CompareRuns on the server: run B against run A (the reference) per channel.
void run_compare(Session& session, const CompareOptions& o) {
  if (o.decompositions) {
    run_compare_decompositions(session, o);
    return;
  }
  if (!o.parts.empty() || o.series) {
    throw invalid_input(o.series ? "--series" : "--parts", o.series ? "set" : o.parts,
                        "goes with --decompositions (runs are compared by --channels)");
  }
  const std::int64_t id_a = parse_id("ID_A", o.a);
  const std::int64_t id_b = parse_id("ID_B", o.b);
  if (o.from && o.to && *o.to <= *o.from) {
    throw invalid_input("--to", general(*o.to), "must be after --from = " + general(*o.from));
  }
  v1::CompareRunsRequest request;
  request.set_run_a(id_a);
  request.set_run_b(id_b);
  if (!o.channels.empty()) {
    for (const auto& c : parse_channel_list("--channels", o.channels)) request.add_channels(c);
  }
  if (o.from) request.set_from_s(*o.from);
  if (o.to) request.set_to_s(*o.to);
  Client client = connect(session);
  v1::CompareRunsResponse response;
  client.check(client.runs().CompareRuns(client.context().get(), request, &response),
               "comparing runs " + std::to_string(id_a) + " and " + std::to_string(id_b));
  if (session.options.output == OutputFormat::kJson) {
    nlohmann::json channels = nlohmann::json::array();
    for (const auto& c : response.comparisons()) {
      nlohmann::json row = metrics_json(c);
      row["channel"] = c.channel();
      channels.push_back(std::move(row));
    }
    print_json(session.io.out, {{"run_a", id_a}, {"run_b", id_b}, {"channels", channels}});
    return;
  }
  print_comparison_table(session.io.out, response);
}

}  // namespace

void print_comparison_table(std::ostream& out, const v1::CompareRunsResponse& response) {
  Table table({"CHANNEL", "UNIT", "SAMPLES", "PEAK A", "PEAK B", "B/A", "RMS DIFF", "NRMSE", "CORR",
               "LAG[s]"},
              {false, false, true, true, true, true, true, true, true, true});
  for (const auto& c : response.comparisons()) {
    const std::string unit = c.unit().empty() ? "-" : c.unit();
    if (c.negligible()) {
      // Ratios of round-off (the sway of a unidirectional case) would read as a real misfit.
      table.add_row({c.channel(), unit, std::to_string(c.samples()), general(c.peak_a()),
                     general(c.peak_b()), "round-off", general(c.rms_diff()), "-", "-", "-"});
      continue;
    }
    table.add_row({c.channel(), unit, std::to_string(c.samples()), general(c.peak_a()),
                   general(c.peak_b()), fixed(c.peak_ratio(), 3), general(c.rms_diff()),
                   fixed(c.nrmse(), 3), fixed(c.correlation(), 3), general(c.lag_s())});
  }
  table.print(out);
}

void register_upload_commands(CLI::App& app, Session& session) {
  auto upload_options = std::make_shared<UploadOptions>();
  auto* upload = app.add_subcommand("upload", "Upload a measured record (CSV) as a run");
  upload->footer(
      "The CSV has a time column [s] first and one column per channel (docs/conventions.md names:\n"
      "eta.WG1, surge, pitch, tension.ML1, ...), uniformly sampled. The first record of a\n"
      "measured pair starts a new pair batch; upload its twin with --pair-with <run id> and\n"
      "the server decomposes the pair.\n"
      "Examples:\n"
      "  basintwin upload crest.csv --phase 0 --label F11-basin-42\n"
      "  basintwin upload trough.csv --phase 180 --label F11-basin-42 --pair-with 17");
  upload->add_option("FILE", upload_options->file, "CSV file")->required();
  upload->add_option("--phase", upload_options->phase_deg, "Phase shift psi of the record [deg]")
      ->required();
  upload->add_option("--label", upload_options->label, "Name of the measured case")->required();
  auto* pair_with = upload->add_option("--pair-with", upload_options->pair_with,
                                       "Run id of the uploaded twin whose batch this record joins");
  upload
      ->add_option("--kind", upload_options->kind,
                   "Batch a first record starts: single, pair or four-phase")
      ->check(CLI::IsMember({"single", "pair", "four-phase"}))
      ->capture_default_str()
      ->excludes(pair_with);
  upload->callback([&session, upload_options] { run_upload(session, *upload_options); });

  auto compare_options = std::make_shared<CompareOptions>();
  auto* compare = app.add_subcommand(
      "compare", "Compare two runs channel by channel, or two decompositions part by part");
  compare->footer(
      "The server compares run B with run A (the reference, e.g. the basin record) per channel\n"
      "over their common time span: B is linearly interpolated at A's sample times. Columns:\n"
      "peaks max|x| of A and B, B/A, the RMS of B - A, that RMS over the RMS of A (NRMSE), the\n"
      "correlation, and the lag of the best cross-correlation (> 0: B is late).\n"
      "With --decompositions, A and B are decomposed groups (BATCH or BATCH:GROUP) and each\n"
      "part (surge.odd, eta.WG9.even_super, ...) is compared the same way.\n"
      "Exit code 8 when the runs share no time span or no channel.\n"
      "Examples:\n"
      "  basintwin compare 17 12                       # measurement 17 vs simulation 12\n"
      "  basintwin compare 17 12 --channels eta.WG9,surge --from 20 --to 50 --output json\n"
      "  basintwin compare --decompositions 9 4:2      # measured pair 9 vs group 2 of batch 4\n"
      "  basintwin compare --decompositions 9 4:2 --parts surge.odd,surge.even_sub --series "
      "--output json");
  compare
      ->add_option("ID_A", compare_options->a,
                   "Reference run id (a batch id or BATCH:GROUP with --decompositions)")
      ->required();
  compare
      ->add_option("ID_B", compare_options->b,
                   "Compared run id (a batch id or BATCH:GROUP with --decompositions)")
      ->required();
  compare->add_flag("--decompositions", compare_options->decompositions,
                    "A and B are decomposed groups; compare their parts");
  compare->add_option("--parts", compare_options->parts,
                      "With --decompositions: comma-separated part names (default: every part "
                      "both have)");
  compare->add_flag("--series", compare_options->series,
                    "With --decompositions and --output json: include the two series and B - A");
  compare->add_option("--decimation", compare_options->decimation,
                      "With --series: keep every N-th sample of the series (default 1)");
  compare->add_option("--channels", compare_options->channels,
                      "Comma-separated channel names (default: every channel both runs have)");
  compare->add_option("--from", compare_options->from, "Start of the compared window [s]");
  compare->add_option("--to", compare_options->to, "End of the compared window [s]");
  compare->callback([&session, compare_options] { run_compare(session, *compare_options); });
}

}  // namespace basintwin::cli
