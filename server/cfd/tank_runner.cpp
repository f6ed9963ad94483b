#include "server/cfd/tank_runner.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "engine/cfd/case_tank.hpp"
#include "engine/cfd/tank.hpp"
#include "server/common/log.hpp"

extern char** environ;

namespace basintwin::server::cfd {
namespace fs = std::filesystem;
namespace tank = basintwin::cfd;

namespace {

// The solver's time step below which the run counts as diverged [s] (a wave tank at the
// basin's scale steps at 1e-3 to 5e-2 s; the adaptive step collapses by orders of magnitude
// before a blow-up).
constexpr double kCollapsedDeltaT = 1e-6;
// How long a killed process group gets between SIGTERM and SIGKILL.
constexpr auto kTermGrace = std::chrono::seconds(3);
// Lines of a failed program's log quoted in the run's error.
constexpr int kQuotedLogLines = 12;

std::atomic<int> anonymous_runs{0};

struct Cancelled : std::runtime_error {
  Cancelled() : std::runtime_error("run cancelled") {}
};

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string last_lines(const fs::path& p, int n) {
  const std::string text = read_text(p);
  std::size_t pos = text.size();
  while (pos > 0 && (text[pos - 1] == '\n' || text[pos - 1] == ' ')) --pos;
  const std::size_t end = pos;
  for (int i = 0; i < n && pos > 0; ++i) {
    const auto nl = text.rfind('\n', pos - 1);
    pos = nl == std::string::npos ? 0 : nl;
    if (pos == 0) break;
  }
  return text.substr(pos == 0 ? 0 : pos + 1, end - (pos == 0 ? 0 : pos + 1));
}

bool under(const fs::path& dir, const fs::path& p) {
  const std::string d = dir.string(), s = p.string();
  return s.size() >= d.size() && s.compare(0, d.size(), d) == 0 &&
         (s.size() == d.size() || s[d.size()] == '/');
}

// Processes (other than this one) whose working directory is in dir: what a tank's programs
// leave behind if an MPI launcher dies before its ranks.
std::vector<pid_t> processes_in(const fs::path& dir) {
  std::vector<pid_t> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator("/proc", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.empty() || name.find_first_not_of("0123456789") != std::string::npos) continue;
    const pid_t pid = static_cast<pid_t>(std::stol(name));
    if (pid == ::getpid()) continue;
    std::error_code e2;
    const fs::path cwd = fs::read_symlink(entry.path() / "cwd", e2);
    if (!e2 && under(dir, cwd)) out.push_back(pid);
  }
  return out;
}

void kill_all(pid_t group, const fs::path& dir) {
  ::kill(-group, SIGTERM);
  for (pid_t p : processes_in(dir)) ::kill(p, SIGTERM);
  const auto until = std::chrono::steady_clock::now() + kTermGrace;
  while (std::chrono::steady_clock::now() < until) {
    int status = 0;
    while (::waitpid(-group, &status, WNOHANG) > 0) {
    }
    if (::kill(-group, 0) != 0 && processes_in(dir).empty()) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ::kill(-group, SIGKILL);
  for (pid_t p : processes_in(dir)) ::kill(p, SIGKILL);
  int status = 0;
  while (::waitpid(-group, &status, 0) > 0) {
  }
}

struct Program {
  std::string name;               // log.<name>
  std::vector<std::string> argv;  // argv[0] looked up in PATH
  std::string subdir;             // working directory within the tank (empty: the tank's own)
};

class Runner {
 public:
  Runner(const cases::CaseSpec& spec, const RunContext& context, const TankRunOptions& options,
         fs::path dir)
      : spec_(spec), context_(context), options_(options), dir_(std::move(dir)) {
    for (char** e = environ; *e != nullptr; ++e) {
      if (std::strncmp(*e, "WM_PROJECT_DIR=", 15) == 0 && !options_.openfoam_dir.empty()) continue;
      env_.emplace_back(*e);
    }
    const char* set = std::getenv("WM_PROJECT_DIR");
    if (!options_.openfoam_dir.empty()) {
      env_.push_back("WM_PROJECT_DIR=" + options_.openfoam_dir);
    } else if (set == nullptr || *set == '\0') {
      env_.push_back("WM_PROJECT_DIR=/usr/share/openfoam");
    }
  }

  // Runs one program to its end; the solver's log is scanned as it grows.
  void run(const Program& program, bool solver) {
    const fs::path log = dir_ / ("log." + program.name);
    std::vector<char*> argv;
    for (const auto& a : program.argv) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    std::vector<char*> envp;
    for (const auto& e : env_) envp.push_back(const_cast<char*>(e.c_str()));
    envp.push_back(nullptr);
    const std::string dir = (program.subdir.empty() ? dir_ : dir_ / program.subdir).string();
    const std::string log_path = log.string();
    const pid_t parent = ::getpid();
    const pid_t pid = ::fork();
    if (pid < 0)
      throw std::runtime_error("fork failed for " + program.name + ": " + std::strerror(errno));
    if (pid == 0) {
      // The child: its own process group, the server's blocked signals unblocked (serve
      // blocks SIGINT and SIGTERM in every thread), output to the log.
      ::setpgid(0, 0);
      // The program dies with the server: its own process group does not get the signals
      // of the server's, and a server killed outright (kill -9) cannot stop it. mpirun
      // passes the SIGTERM on to its ranks.
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (::getppid() != parent) ::_exit(125);
      sigset_t none;
      sigemptyset(&none);
      ::sigprocmask(SIG_SETMASK, &none, nullptr);
      if (::chdir(dir.c_str()) != 0) ::_exit(126);
      const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd < 0) ::_exit(126);
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      const int null_in = ::open("/dev/null", O_RDONLY);
      if (null_in >= 0) ::dup2(null_in, 0);
      ::execvpe(argv[0], argv.data(), envp.data());
      ::_exit(127);
    }
    ::setpgid(pid, pid);  // also here, so that a kill right after fork reaches the group
    std::ifstream tail;
    tank::SolverLogScanner scanner;
    std::string buffer(1 << 16, '\0');
    int status = 0;
    bool exited = false;
    while (true) {
      const pid_t w = ::waitpid(pid, &status, WNOHANG);
      if (w == pid) exited = true;
      if (solver) {
        if (!tail.is_open()) tail.open(log, std::ios::binary);
        if (tail.is_open()) {
          tail.clear();
          while (tail.read(buffer.data(), static_cast<std::streamsize>(buffer.size())) ||
                 tail.gcount() > 0) {
            scanner.feed(std::string_view(buffer.data(), static_cast<std::size_t>(tail.gcount())));
            if (tail.gcount() < static_cast<std::streamsize>(buffer.size())) break;
          }
        }
        const auto& st = scanner.state();
        if (context_.report_progress && spec_.duration > 0.0) {
          context_.report_progress(std::min(1.0, st.time / spec_.duration));
        }
        if (st.fatal) {
          if (!exited) kill_all(pid, dir_);
          fail(program.name + " reported a fatal error at t = " + num(st.time) +
               " s: " + st.fatal_text);
        }
        if (st.delta_t > 0.0 && st.delta_t < kCollapsedDeltaT && st.time > 0.0) {
          if (!exited) kill_all(pid, dir_);
          fail(program.name + " diverged: the time step collapsed to " + num(st.delta_t) +
               " s at t = " + num(st.time) + " s (limit " + num(kCollapsedDeltaT) + " s)");
        }
      }
      if (exited) break;
      if (context_.cancelled && context_.cancelled()) {
        kill_all(pid, dir_);
        throw Cancelled();
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(options_.poll_ms));
    }
    // The group may hold children of the program (MPI ranks): none may outlive it.
    if (::kill(-pid, 0) == 0) kill_all(pid, dir_);
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return;
    std::string how = WIFEXITED(status) ? "exit status " + std::to_string(WEXITSTATUS(status))
                                        : "signal " + std::to_string(WTERMSIG(status));
    if (WIFEXITED(status) && WEXITSTATUS(status) == 127)
      how += " (program not found: is OpenFOAM installed?)";
    fail(program.name + " failed (" + how + "); the end of log." + program.name + ":\n" +
         last_lines(log, kQuotedLogLines));
  }

  [[noreturn]] void fail(const std::string& why) {
    throw std::runtime_error("OpenFOAM tank: " + why + "\n(the tank is kept in " + dir_.string() +
                             ")");
  }

  static std::string num(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%g", v);
    return b;
  }

 private:
  const cases::CaseSpec& spec_;
  const RunContext& context_;
  const TankRunOptions& options_;
  fs::path dir_;
  std::vector<std::string> env_;
};

void write_files(const tank::Tank& t, const fs::path& dir) {
  for (const auto& f : t.files) {
    const fs::path p = dir / f.path;
    fs::create_directories(p.parent_path());
    std::ofstream out(p, std::ios::binary);
    out << f.text;
    if (!out) throw std::runtime_error("cannot write " + p.string());
    out.close();
    if (f.executable) {
      fs::permissions(p, fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec,
                      fs::perm_options::add);
    }
  }
}

}  // namespace

fs::path tank_work_dir(const RunContext& context) {
  const fs::path root =
      context.work_root.empty() ? fs::temp_directory_path() / "basintwin-cfd" : context.work_root;
  if (context.run_id > 0) return root / ("run-" + std::to_string(context.run_id));
  return root / ("run-p" + std::to_string(::getpid()) + "-" + std::to_string(++anonymous_runs));
}

std::vector<std::string> solver_command(int ranks, int slurm_tasks, bool root) {
  if (ranks <= 1) return {"interIsoFoam"};
  std::vector<std::string> argv{"mpirun", "-np", std::to_string(ranks)};
  // Inside a Slurm job of at least `ranks` tasks, Open MPI's mpirun takes its slots from the
  // job's allocation (and starts its daemons on other nodes with srun): no oversubscription.
  // (srun --mpi=pmix would need the unversioned libpmix.so, which Debian 12 ships only in
  // libpmix-dev: Slurm's PMIx plugin cannot load without it.) Outside a job the machine's
  // cores may be fewer than the ranks.
  if (slurm_tasks < ranks) argv.push_back("--oversubscribe");
  if (root) argv.push_back("--allow-run-as-root");
  argv.insert(argv.end(), {"interIsoFoam", "-parallel"});
  return argv;
}

int slurm_tasks_from_environment() {
  const char* job = std::getenv("SLURM_JOB_ID");
  const char* tasks = std::getenv("SLURM_NTASKS");
  if (job == nullptr || *job == '\0' || tasks == nullptr) return 0;
  int n = 0;
  const auto r = std::from_chars(tasks, tasks + std::strlen(tasks), n);
  return r.ec == std::errc() && n > 0 ? n : 0;
}

std::string tank_description(const cases::CaseSpec& spec) {
  const auto& s = spec.solver;
  return "OpenFOAM v1912 interIsoFoam, " + std::string(s.dimensions == 3 ? "3D, " : "") +
         std::string(s.flap == "emulated" ? "emulated flap (fallback)" : "moving flap") + ", " +
         s.mesh + ", " + std::to_string(s.ranks) + (s.ranks == 1 ? " rank" : " ranks");
}

std::string tank_cells_text(const tank::TankLayout& layout) {
  std::string s = std::to_string(layout.x.total_cells()) + " x ";
  if (layout.dimensions == 3) s += std::to_string(layout.ny) + " x ";
  return s + std::to_string(layout.z.total_cells());
}

RunOutput run_tank(const cases::CaseSpec& spec, const RunContext& context,
                   const TankRunOptions& options) {
  const tank::TankInput input = tank::tank_input(spec);
  const tank::Tank t = tank::generate_tank(input);
  const fs::path dir = fs::absolute(tank_work_dir(context));
  std::error_code ec;
  fs::remove_all(dir, ec);  // a run started again starts afresh
  fs::create_directories(dir);
  write_files(t, dir);
  const std::string who = context.run_id > 0 ? "run " + std::to_string(context.run_id) : "tank";
  log_line("cfd", who + ": " + tank_description(spec) + ", " + std::to_string(t.layout.cells) +
                      " cells (" + tank_cells_text(t.layout) + "), in " + dir.string());

  Runner runner(spec, context, options, dir);
  const auto started = std::chrono::steady_clock::now();
  try {
    runner.run({"blockMesh", {"blockMesh"}, ""}, false);
    runner.run({"topoSet", {"topoSet"}, ""}, false);
    runner.run({"setFields", {"setFields"}, ""}, false);
    if (spec.solver.ranks > 1) runner.run({"decomposePar", {"decomposePar", "-force"}, ""}, false);
    auto solver =
        solver_command(spec.solver.ranks, slurm_tasks_from_environment(), ::geteuid() == 0);
    // The 3D moving flap in parallel runs from a subdirectory (TankLayout::solver_subdir).
    if (!t.layout.solver_subdir.empty()) solver.insert(solver.end(), {"-case", dir.string()});
    std::string command;
    for (const auto& a : solver) command += (command.empty() ? "" : " ") + a;
    log_line("cfd",
             who + ": " + command +
                 (t.layout.solver_subdir.empty() ? "" : " (in " + t.layout.solver_subdir + ")"));
    runner.run({"interIsoFoam", solver, t.layout.solver_subdir}, true);
  } catch (const Cancelled&) {
    fs::remove_all(dir, ec);
    throw;
  }

  // The gauges.
  const double dt = 1.0 / spec.output_rate_hz;
  const std::size_t n = tank::tank_samples(spec);
  std::map<std::string, tank::ZoneHistory> zones;
  RunOutput out;
  out.engine_version = tank::tank_engine_version();
  try {
    for (const auto& zone : t.layout.zones) {
      const fs::path p = dir / "postProcessing" / zone / "0" / "volFieldValue.dat";
      if (!fs::exists(p))
        throw std::invalid_argument("gauge zone " + zone + ": " + p.string() + " is missing");
      zones[zone] = tank::parse_volfieldvalue(read_text(p), p.string());
    }
    for (const auto& g : t.layout.gauges) {
      out.channels.push_back(
          Channel{"eta." + g.name, 0.0, dt, tank::gauge_elevation(t.layout, g, zones, 0.0, dt, n)});
    }
  } catch (const std::invalid_argument& e) {
    runner.fail(std::string("its gauge output cannot be read: ") + e.what());
  }
  out.channels.push_back(Channel{"paddle.stroke", 0.0, dt, input.stroke});
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  log_line("cfd", who + ": " + std::to_string(t.layout.cells) + " cells, " +
                      Runner::num(spec.duration) + " s simulated in " + Runner::num(wall) +
                      " s wall");

  // Keep the logs, drop the rest.
  const fs::path logs = dir.parent_path() / "logs" / dir.filename();
  fs::remove_all(logs, ec);
  fs::create_directories(logs, ec);
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("log.", 0) == 0) fs::rename(entry.path(), logs / name, ec);
  }
  if (!options.keep_work_dir) fs::remove_all(dir, ec);
  return out;
}

}  // namespace basintwin::server::cfd
