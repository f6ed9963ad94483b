#include "server/slurm/slurm_client.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <set>
#include <sstream>

#include "server/slurm/command.hpp"

namespace basintwin::server::slurm {
namespace {

// The whole batch script: the job's command follows it as arguments.
constexpr const char* kBatchScript =
    "#!/bin/sh\n# basintwin: the command is in the arguments\nexec \"$@\"\n";

std::string trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return std::string(s);
}

std::vector<std::string_view> split(std::string_view s, char sep) {
  std::vector<std::string_view> parts;
  std::size_t start = 0;
  while (true) {
    const auto at = s.find(sep, start);
    parts.push_back(
        s.substr(start, at == std::string_view::npos ? std::string_view::npos : at - start));
    if (at == std::string_view::npos) break;
    start = at + 1;
  }
  return parts;
}

bool all_digits(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// Job ids are digits, or digits_digits for an array task (12_3) and digits+digits for a
// heterogeneous component.
bool valid_job_id(std::string_view id) {
  const auto sep = id.find_first_of("_+");
  if (sep == std::string_view::npos) return all_digits(id);
  return all_digits(id.substr(0, sep)) && all_digits(id.substr(sep + 1));
}

long long to_number(std::string_view s, std::string_view what) {
  long long value = 0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (ec != std::errc() || ptr != s.data() + s.size()) {
    throw std::invalid_argument(std::string(what) + " '" + std::string(s) + "' is not a number");
  }
  return value;
}

// Key=Value fields of one scontrol -o line (values with no spaces: the ones read here).
std::map<std::string, std::string> fields(std::string_view line) {
  std::map<std::string, std::string> out;
  std::istringstream in{std::string(line)};
  std::string token;
  while (in >> token) {
    const auto eq = token.find('=');
    if (eq == std::string::npos || eq == 0) continue;
    out.emplace(token.substr(0, eq), token.substr(eq + 1));
  }
  return out;
}

bool unknown_job_error(const std::string& err) {
  return err.find("Invalid job id specified") != std::string::npos;
}

}  // namespace

std::string parse_sbatch_parsable(std::string_view out) {
  const std::string text = trim(out);
  // The last line: sbatch may print warnings before it.
  const auto nl = text.rfind('\n');
  const std::string line =
      trim(nl == std::string::npos ? text : std::string_view(text).substr(nl + 1));
  const std::string id = line.substr(0, line.find(';'));
  if (!valid_job_id(id)) {
    throw SlurmError("sbatch --parsable printed '" + text + "', not a job id");
  }
  return id;
}

std::vector<JobStatus> parse_squeue(std::string_view out) {
  std::vector<JobStatus> jobs;
  for (auto line : split(out, '\n')) {
    const std::string l = trim(line);
    if (l.empty()) continue;
    const auto parts = split(l, '|');
    if (parts.size() < 3 || !valid_job_id(trim(parts[0]))) {
      throw SlurmError("squeue printed '" + l + "', not 'JOBID|STATE|REASON'");
    }
    JobStatus job;
    job.job_id = trim(parts[0]);
    job.state = trim(parts[1]);
    job.reason = trim(parts[2]);
    job.phase = phase_of_state(job.state);
    jobs.push_back(std::move(job));
  }
  return jobs;
}

JobStatus parse_scontrol_job(std::string_view out) {
  const auto f = fields(out);
  const auto id = f.find("JobId");
  const auto state = f.find("JobState");
  if (id == f.end() || state == f.end() || !valid_job_id(id->second)) {
    throw SlurmError("scontrol show job printed '" + trim(out) + "', with no JobId and JobState");
  }
  JobStatus job;
  job.job_id = id->second;
  job.state = state->second;
  if (auto r = f.find("Reason"); r != f.end()) job.reason = r->second;
  if (auto e = f.find("ExitCode"); e != f.end()) job.exit_code = e->second;
  job.phase = phase_of_state(job.state);
  return job;
}

PartitionInfo parse_scontrol_partition(std::string_view out) {
  const auto f = fields(out);
  const auto name = f.find("PartitionName");
  if (name == f.end()) {
    throw SlurmError("scontrol show partition printed '" + trim(out) + "', with no PartitionName");
  }
  PartitionInfo p;
  p.name = name->second;
  auto get = [&](const char* key) -> std::string {
    const auto it = f.find(key);
    return it == f.end() ? std::string() : it->second;
  };
  p.state = get("State");
  if (const auto v = get("TotalCPUs"); all_digits(v))
    p.total_cpus = static_cast<int>(to_number(v, "TotalCPUs"));
  if (const auto v = get("TotalNodes"); all_digits(v))
    p.total_nodes = static_cast<int>(to_number(v, "TotalNodes"));
  if (const auto v = get("MaxCPUsPerNode"); all_digits(v))
    p.max_cpus_per_node = static_cast<int>(to_number(v, "MaxCPUsPerNode"));
  p.max_time_text = get("MaxTime");
  if (!p.max_time_text.empty()) {
    try {
      p.max_time_seconds = parse_time_limit(p.max_time_text);
    } catch (const std::invalid_argument&) {
      p.max_time_seconds.reset();
    }
  }
  return p;
}

int parse_sinfo_max_cpus(std::string_view out) {
  int best = 0;
  for (auto line : split(out, '\n')) {
    std::string l = trim(line);
    if (!l.empty() && l.back() == '+') l.pop_back();
    if (!all_digits(l)) continue;
    best = std::max(best, static_cast<int>(to_number(l, "CPUs")));
  }
  return best;
}

std::optional<long long> parse_time_limit(std::string_view text) {
  const std::string t = trim(text);
  const std::string allowed =
      "allowed: MINUTES, MINUTES:SECONDS, HOURS:MINUTES:SECONDS, DAYS-HOURS, DAYS-HOURS:MINUTES, "
      "DAYS-HOURS:MINUTES:SECONDS, UNLIMITED";
  if (t == "UNLIMITED" || t == "INFINITE" || t == "unlimited" || t == "infinite")
    return std::nullopt;
  auto bad = [&]() {
    return std::invalid_argument("time limit '" + t + "' is not a Slurm time; " + allowed);
  };
  if (t.empty()) throw bad();
  long long days = 0;
  std::string_view rest = t;
  const bool has_days = rest.find('-') != std::string_view::npos;
  if (has_days) {
    const auto dash = rest.find('-');
    if (!all_digits(rest.substr(0, dash))) throw bad();
    days = to_number(rest.substr(0, dash), "days");
    rest = rest.substr(dash + 1);
  }
  const auto parts = split(rest, ':');
  std::vector<long long> v;
  for (auto p : parts) {
    if (!all_digits(p) || p.size() > 9) throw bad();
    v.push_back(to_number(p, "time"));
  }
  long long seconds = 0;
  if (has_days) {
    // days-hours[:minutes[:seconds]]
    if (v.size() > 3) throw bad();
    seconds =
        days * 86400 + v[0] * 3600 + (v.size() > 1 ? v[1] * 60 : 0) + (v.size() > 2 ? v[2] : 0);
  } else if (v.size() == 1) {
    seconds = v[0] * 60;
  } else if (v.size() == 2) {
    seconds = v[0] * 60 + v[1];
  } else if (v.size() == 3) {
    seconds = v[0] * 3600 + v[1] * 60 + v[2];
  } else {
    throw bad();
  }
  if (seconds <= 0) {
    throw std::invalid_argument("time limit '" + t +
                                "' is zero; give a positive limit or UNLIMITED");
  }
  return seconds;
}

SlurmClient::SlurmClient(SlurmCommands commands) : commands_(std::move(commands)) {}

std::string SlurmClient::run(const std::vector<std::string>& argv,
                             const std::string& stdin_data) const {
  CommandOptions options;
  options.timeout = commands_.timeout;
  options.stdin_data = stdin_data;
  const CommandResult r = run_command(argv, options);
  if (r.timed_out) {
    throw SlurmError(describe_command(argv) + " did not answer within " +
                     std::to_string(commands_.timeout.count()) + " ms" +
                     (r.err.empty() ? std::string() : ": " + trim(r.err)));
  }
  if (r.exit_code != 0) {
    throw SlurmError(describe_command(argv) + " failed with exit code " +
                     std::to_string(r.exit_code) + ": " +
                     (r.err.empty() ? trim(r.out) : trim(r.err)));
  }
  return r.out;
}

std::string SlurmClient::submit(const JobRequest& request) const {
  if (request.partition.empty()) throw std::invalid_argument("JobRequest.partition is empty");
  if (request.command.empty()) throw std::invalid_argument("JobRequest.command is empty");
  if (request.cpus < 1)
    throw std::invalid_argument("JobRequest.cpus = " + std::to_string(request.cpus) +
                                ": must be >= 1");
  if (request.tasks < 1)
    throw std::invalid_argument("JobRequest.tasks = " + std::to_string(request.tasks) +
                                ": must be >= 1");
  std::vector<std::string> argv{commands_.sbatch,
                                "--parsable",
                                "--partition=" + request.partition,
                                "--nodes=1",
                                "--ntasks=" + std::to_string(request.tasks),
                                "--cpus-per-task=" + std::to_string(request.cpus)};
  if (!request.account.empty()) argv.push_back("--account=" + request.account);
  if (!request.time_limit.empty()) argv.push_back("--time=" + request.time_limit);
  if (!request.job_name.empty()) argv.push_back("--job-name=" + request.job_name);
  if (!request.output.empty()) argv.push_back("--output=" + request.output.string());
  if (!request.work_dir.empty()) argv.push_back("--chdir=" + request.work_dir.string());
  if (request.hold) argv.push_back("--hold");
  // The script comes on standard input; the command is its arguments.
  argv.push_back("/dev/stdin");
  argv.insert(argv.end(), request.command.begin(), request.command.end());
  return parse_sbatch_parsable(run(argv, kBatchScript));
}

std::map<std::string, JobStatus> SlurmClient::query(const std::vector<std::string>& job_ids) const {
  std::map<std::string, JobStatus> out;
  if (job_ids.empty()) return out;
  std::string list;
  for (const auto& id : job_ids) {
    if (!valid_job_id(id)) throw std::invalid_argument("job id '" + id + "' is not a Slurm job id");
    list += (list.empty() ? "" : ",") + id;
    JobStatus gone;
    gone.job_id = id;
    gone.phase = JobPhase::kGone;
    out[id] = gone;
  }
  const std::vector<std::string> argv{commands_.squeue, "--noheader", "--states=all",
                                      "--format=%i|%T|%r", "--jobs=" + list};
  CommandOptions options;
  options.timeout = commands_.timeout;
  const CommandResult r = run_command(argv, options);
  if (!r.timed_out && r.exit_code != 0 && unknown_job_error(r.err)) return out;  // none known
  if (!r.ok()) {
    throw SlurmError(
        describe_command(argv) +
        (r.timed_out ? " timed out" : " failed with exit code " + std::to_string(r.exit_code)) +
        ": " + trim(r.err));
  }
  for (auto& job : parse_squeue(r.out)) {
    if (out.count(job.job_id) != 0) out[job.job_id] = std::move(job);
  }
  return out;
}

JobStatus SlurmClient::show(const std::string& job_id) const {
  if (!valid_job_id(job_id))
    throw std::invalid_argument("job id '" + job_id + "' is not a Slurm job id");
  const std::vector<std::string> argv{commands_.scontrol, "--oneliner", "show", "job", job_id};
  CommandOptions options;
  options.timeout = commands_.timeout;
  const CommandResult r = run_command(argv, options);
  if (!r.timed_out && r.exit_code != 0 && unknown_job_error(r.err)) {
    JobStatus gone;
    gone.job_id = job_id;
    return gone;
  }
  if (!r.ok()) {
    throw SlurmError(
        describe_command(argv) +
        (r.timed_out ? " timed out" : " failed with exit code " + std::to_string(r.exit_code)) +
        ": " + trim(r.err));
  }
  return parse_scontrol_job(r.out);
}

void SlurmClient::cancel(const std::string& job_id, const std::string& signal) const {
  if (!valid_job_id(job_id))
    throw std::invalid_argument("job id '" + job_id + "' is not a Slurm job id");
  std::vector<std::string> argv{commands_.scancel};
  if (!signal.empty()) {
    argv.push_back("--full");
    argv.push_back("--signal=" + signal);
  }
  argv.push_back(job_id);
  CommandOptions options;
  options.timeout = commands_.timeout;
  const CommandResult r = run_command(argv, options);
  if (r.ok()) return;
  // scancel of a job that already ended: "Job/step already completing or completed".
  if (!r.timed_out && (r.err.find("already completing or completed") != std::string::npos ||
                       unknown_job_error(r.err))) {
    return;
  }
  throw SlurmError(
      describe_command(argv) +
      (r.timed_out ? " timed out" : " failed with exit code " + std::to_string(r.exit_code)) +
      ": " + trim(r.err));
}

void SlurmClient::hold(const std::string& job_id) const {
  run({commands_.scontrol, "hold", job_id});
}

void SlurmClient::release(const std::string& job_id) const {
  run({commands_.scontrol, "release", job_id});
}

PartitionInfo SlurmClient::partition(const std::string& name) const {
  const std::vector<std::string> argv{commands_.scontrol, "--oneliner", "show", "partition", name};
  CommandOptions options;
  options.timeout = commands_.timeout;
  const CommandResult r = run_command(argv, options);
  if (!r.ok()) {
    const std::string said = trim(r.err.empty() ? r.out : r.err);
    if (said.find("not found") != std::string::npos) {
      throw SlurmError("Slurm has no partition '" + name + "' (" + said + ")");
    }
    throw SlurmError(
        describe_command(argv) +
        (r.timed_out ? " timed out" : " failed with exit code " + std::to_string(r.exit_code)) +
        ": " + said);
  }
  return parse_scontrol_partition(r.out);
}

int SlurmClient::max_cpus_per_node(const std::string& partition) const {
  return parse_sinfo_max_cpus(
      run({commands_.sinfo, "--noheader", "--partition=" + partition, "--format=%c"}));
}

}  // namespace basintwin::server::slurm
