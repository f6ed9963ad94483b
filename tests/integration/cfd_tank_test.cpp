// The OpenFOAM numerical wave tank (docs/cfd.md) as a user meets it: OpenFOAM v1912 (the
// Debian package `openfoam`, installed by scripts/dev) reads every file the generator writes
// (foamDictionary) and meshes the cell count the named resolution gives (blockMesh);
// through the shipped server on loopback, a tank run's progress, cancel and wall-time limit
// reach every solver process (none is left with its working directory in the tank, nor
// after the server is killed outright), a
// solver's FOAM FATAL ERROR is a FAILED run that says so and where the tank was kept; and
// the coarse F14 pair (M40H4, 40 s) decomposes like an engine pair:
//  - odd over total energy at WG9 above 0.85 (the criterion: a focused group in the
//    linear-plus-drag part, as in the paper's basin and the engine);
//  - the linear check: the pair at a fifth of F14's focus amplitude (and Hs, so that the tank
//    is meshed for the wave it runs) against the engine's own pair at that amplitude, the odd
//    parts at WG9 over the group (20-40 s): correlation above kLinearCorrelation and RMS
//    within kLinearAmplitudeTol (the 5 %). The source is linear wavemaker theory,
//    which both solvers obey in this limit (the engine's flap transfer function; the tank's
//    flap moves with the same signal). Measured on this machine: RMS ratio 0.979, correlation
//    0.9965 (with Hs unscaled, dz = 0.055 m against a 0.047 m crest: 0.913 and 0.997); with
//    tank revision 2 (converged mesh motion near the flap): 0.970 and 0.9969, odd/total 1.00.
// The strict figures at finer meshes are the convergence study (docs/cfd.md), behind the
// `cfd` label.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "basintwin/v1/catalog.grpc.pb.h"
#include "basintwin/v1/runs.grpc.pb.h"
#include "engine/cases/catalog.hpp"
#include "engine/cfd/case_tank.hpp"
#include "engine/cfd/tank.hpp"
#include "engine/sim/run.hpp"
#include "tests/testing/process.hpp"
#include "tests/testing/server_process.hpp"
#include "tests/testing/temp_dir.hpp"

namespace bt = basintwin::testing;
namespace v1 = basintwin::v1;
namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

// The criteria (issue 17): odd/total energy at WG9 and the linear check.
constexpr double kMinOddEnergyFraction = 0.85;
constexpr double kLinearAmplitudeTol = 0.05;
// The odd parts' shapes agree closely in the linear limit (0.9965 measured at M40H4 with
// the scaled Hs; a phase error of the coarse mesh over 7 m of travel would lower it).
constexpr double kLinearCorrelation = 0.99;
constexpr double kLinearScale = 0.2;

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

// The catalogue's F14 as a wave-only tank case of `duration` seconds.
nlohmann::json tank_case(const std::string& name, double duration, const nlohmann::json& solver,
                         double amplitude_scale = 1.0) {
  const auto& catalog = basintwin::cases::Catalog::builtin();
  nlohmann::json spec =
      nlohmann::json::parse(basintwin::cases::canonical_text(*catalog.find_case("F14")));
  spec.erase("floater");
  spec.erase("initial_offset");
  spec["name"] = name;
  spec["duration"] = duration;
  // The group's shape does not depend on Hs (NewWave normalises the spectrum), so scaling Hs
  // with the amplitude leaves the engine's wave as it is and meshes the tank for the wave it
  // runs ("H4": 4 cells per the scaled Hs).
  spec["wave"]["focus_amplitude"] = spec["wave"]["focus_amplitude"].get<double>() * amplitude_scale;
  spec["wave"]["hs"] = spec["wave"]["hs"].get<double>() * amplitude_scale;
  if (!solver.is_null()) spec["solver"] = solver;
  return spec;
}

// Processes whose working directory lies under dir.
int processes_under(const fs::path& dir) {
  int n = 0;
  const std::string d = fs::weakly_canonical(dir).string();
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator("/proc", ec)) {
    std::error_code e2;
    const auto cwd = fs::read_symlink(entry.path() / "cwd", e2).string();
    if (!e2 && cwd.compare(0, d.size(), d) == 0) ++n;
  }
  return n;
}

class CfdServer : public bt::TempDirTest {
 protected:
  void start(std::vector<std::string> extra = {}) {
    std::vector<std::string> args{
        "serve",     "--data-dir", data().string(), "--grpc-listen", "127.0.0.1:{port}",
        "--workers", "2"};
    args.insert(args.end(), extra.begin(), extra.end());
    server_ = std::make_unique<bt::ServerProcess>(bt::project_binary("basintwin-server"), args,
                                                  temp_path() / "server.log");
    runs_ = v1::Runs::NewStub(
        grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials()));
  }
  void TearDown() override {
    if (!server_) return;
    if (HasFailure()) std::cerr << "server log:\n" << server_->log();
    EXPECT_EQ(server_->stop(), 0);
  }
  fs::path data() const { return temp_path() / "data"; }

  std::unique_ptr<grpc::ClientContext> context(std::chrono::seconds deadline = 60s) {
    auto c = std::make_unique<grpc::ClientContext>();
    c->set_deadline(std::chrono::system_clock::now() + deadline);
    return c;
  }

  v1::SubmitResponse submit(const nlohmann::json& spec, bool pair) {
    v1::SubmitResponse response;
    grpc::Status status;
    if (pair) {
      v1::SubmitPairRequest request;
      request.add_base_specs_json(spec.dump());
      status = runs_->SubmitPair(context().get(), request, &response);
    } else {
      v1::SubmitRunRequest request;
      request.set_spec_json(spec.dump());
      status = runs_->SubmitRun(context().get(), request, &response);
    }
    EXPECT_TRUE(status.ok()) << status.error_message();
    if (response.runs_size() == 0) {
      throw std::runtime_error("nothing submitted: " + status.error_message());
    }
    return response;
  }

  v1::Run get_run(std::int64_t id) {
    v1::GetRunRequest request;
    request.set_run_id(id);
    v1::Run run;
    EXPECT_TRUE(runs_->GetRun(context().get(), request, &run).ok());
    return run;
  }

  // Polls until pred(run) or the timeout; returns the last state seen.
  v1::Run wait_run(std::int64_t id, const std::function<bool(const v1::Run&)>& pred,
                   std::chrono::seconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    v1::Run run = get_run(id);
    while (!pred(run) && std::chrono::steady_clock::now() < until) {
      std::this_thread::sleep_for(200ms);
      run = get_run(id);
    }
    return run;
  }

  v1::Batch wait_batch(std::int64_t id, std::chrono::seconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    v1::GetBatchRequest request;
    request.set_batch_id(id);
    v1::Batch batch;
    while (std::chrono::steady_clock::now() < until) {
      EXPECT_TRUE(runs_->GetBatch(context().get(), request, &batch).ok());
      if (batch.state() >= v1::RUN_STATE_SUCCEEDED) break;
      std::this_thread::sleep_for(500ms);
    }
    return batch;
  }

  template <typename Request, typename Method>
  std::map<std::string, std::vector<double>> stream(Method method, const Request& request) {
    auto ctx = context();
    auto reader = ((*runs_).*method)(ctx.get(), request);
    std::map<std::string, std::vector<double>> data;
    v1::SeriesChunk chunk;
    while (reader->Read(&chunk)) {
      auto& values = data[chunk.channel()];
      values.insert(values.end(), chunk.values().begin(), chunk.values().end());
    }
    EXPECT_TRUE(reader->Finish().ok());
    return data;
  }

  std::map<std::string, std::vector<double>> parts(std::int64_t batch,
                                                   const std::vector<std::string>& names) {
    v1::StreamDecompositionRequest request;
    request.set_batch_id(batch);
    for (const auto& n : names) request.mutable_selection()->add_channels(n);
    return stream(&v1::Runs::Stub::StreamDecomposition, request);
  }

  std::map<std::string, std::vector<double>> series(std::int64_t run,
                                                    const std::vector<std::string>& names) {
    v1::StreamSeriesRequest request;
    request.set_run_id(run);
    for (const auto& n : names) request.mutable_selection()->add_channels(n);
    return stream(&v1::Runs::Stub::StreamSeries, request);
  }

  std::unique_ptr<bt::ServerProcess> server_;
  std::unique_ptr<v1::Runs::Stub> runs_;
};

double sum_squares(const std::vector<double>& v, std::size_t from, std::size_t to) {
  double s = 0.0;
  for (std::size_t i = from; i < to && i < v.size(); ++i) s += v[i] * v[i];
  return s;
}

double correlation(const std::vector<double>& a, const std::vector<double>& b, std::size_t from,
                   std::size_t to) {
  double sab = 0.0, saa = 0.0, sbb = 0.0;
  for (std::size_t i = from; i < to; ++i) {
    sab += a[i] * b[i];
    saa += a[i] * a[i];
    sbb += b[i] * b[i];
  }
  return sab / std::sqrt(saa * sbb);
}

}  // namespace

TEST(CfdTankFiles, OpenFoamReadsEveryFileAndMeshesTheNamedCells) {
  bt::TempDir dir("basintwin-cfd-files");
  basintwin::cases::CaseSpec spec = *basintwin::cases::Catalog::builtin().find_case("F14");
  spec.floater.reset();
  spec.solver.kind = basintwin::cases::SolverKind::kOpenFoam;
  spec.solver.ranks = 2;
  spec.duration = 5.0;
  const auto tank = basintwin::cfd::generate_tank(basintwin::cfd::tank_input(spec));
  for (const auto& f : tank.files) write(dir.path() / f.path, f.text);
  ::setenv("WM_PROJECT_DIR", "/usr/share/openfoam", 0);
  const fs::path foam_dictionary = "/usr/bin/foamDictionary";
  ASSERT_TRUE(fs::exists(foam_dictionary))
      << "OpenFOAM is not installed (scripts/dev installs the Debian package openfoam)";
  int dictionaries = 0;
  for (const auto& f : tank.files) {
    if (f.path.find("boundaryData") != std::string::npos || f.path == "constant/paddle6DoF.dat" ||
        f.path == "run-tank.sh") {
      continue;
    }
    const auto r = bt::run_process(foam_dictionary, {"-keywords", (dir.path() / f.path).string()});
    EXPECT_EQ(r.exit_code, 0) << f.path << ":\n" << r.out << r.err;
    ++dictionaries;
  }
  EXPECT_GE(dictionaries, 15);
  // blockMesh builds exactly the cells the layout counts; decomposePar splits them in two.
  const auto mesh = bt::run_process("/usr/bin/blockMesh", {"-case", dir.path().string()});
  ASSERT_EQ(mesh.exit_code, 0) << mesh.out << mesh.err;
  EXPECT_NE(mesh.out.find("nCells: " + std::to_string(tank.layout.cells) + "\n"), std::string::npos)
      << mesh.out;
  const auto topo = bt::run_process("/usr/bin/topoSet", {"-case", dir.path().string()});
  ASSERT_EQ(topo.exit_code, 0) << topo.out << topo.err;
  const auto decompose =
      bt::run_process("/usr/bin/decomposePar", {"-case", dir.path().string(), "-force"});
  ASSERT_EQ(decompose.exit_code, 0) << decompose.out << decompose.err;
  EXPECT_TRUE(fs::exists(dir.path() / "processor1" / "constant" / "polyMesh"));
}

TEST(CfdTankFiles, TheEmulatedFlapRunsAndMakesWaves) {
  // The fallback: a static inlet with the flap's velocity. F14's group at a fifth of its
  // amplitude, focused at the flap at t = 2 s: the solver runs two seconds, and the water
  // column at the gauge nearest the flap (WG8, 1.74 m) rises and falls with the waves.
  bt::TempDir dir("basintwin-cfd-emulated");
  basintwin::cases::CaseSpec spec = *basintwin::cases::Catalog::builtin().find_case("F14");
  spec.floater.reset();
  spec.solver.kind = basintwin::cases::SolverKind::kOpenFoam;
  spec.solver.flap = "emulated";
  spec.duration = 2.0;
  spec.wave.focus_time = 2.0;  // the group focuses early, so the flap moves from the start
  spec.wave.focus_x = 0.0;
  spec.wave.focus_amplitude *= 0.2;  // a 5 cm group
  const auto tank = basintwin::cfd::generate_tank(basintwin::cfd::tank_input(spec));
  for (const auto& f : tank.files) write(dir.path() / f.path, f.text);
  ::setenv("WM_PROJECT_DIR", "/usr/share/openfoam", 0);
  for (const char* program : {"blockMesh", "topoSet", "setFields", "interIsoFoam"}) {
    const auto r =
        bt::run_process(std::string("/usr/bin/") + program, {"-case", dir.path().string()});
    ASSERT_EQ(r.exit_code, 0) << program << ":\n"
                              << r.out.substr(r.out.size() > 3000 ? r.out.size() - 3000 : 0)
                              << r.err;
  }
  const auto& g = tank.layout.gauges;
  const auto wg8 = std::find_if(g.begin(), g.end(), [](const auto& c) { return c.name == "WG8"; });
  ASSERT_NE(wg8, g.end());
  std::ifstream in(dir.path() / "postProcessing" / wg8->zones.front() / "0" / "volFieldValue.dat");
  std::stringstream text;
  text << in.rdbuf();
  const auto h = basintwin::cfd::parse_volfieldvalue(text.str(), "WG8");
  ASSERT_GT(h.time.size(), 10u);
  EXPECT_NEAR(h.time.back(), 2.0, 1e-6);
  double lo = 1.0, hi = 0.0;
  for (double v : h.value) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  // The column's water height moved by more than 1 mm (a wave) and less than the stroke.
  EXPECT_GT((hi - lo) * tank.layout.top, 1e-3);
  EXPECT_LT((hi - lo) * tank.layout.top, 0.25);
}

TEST_F(CfdServer, CancelStopsEverySolverProcess) {
  start();
  const auto submitted =
      submit(tank_case("cancel", 60.0, {{"kind", "openfoam"}, {"ranks", 2}}), false);
  const std::int64_t id = submitted.runs(0).id();
  // The solver reports its time: progress moves.
  const v1::Run running = wait_run(
      id,
      [](const v1::Run& r) { return r.progress() > 0.0 || r.state() >= v1::RUN_STATE_SUCCEEDED; },
      120s);
  ASSERT_EQ(running.state(), v1::RUN_STATE_RUNNING) << running.error();
  ASSERT_GT(running.progress(), 0.0);
  ASSERT_GT(processes_under(data() / "cfd"), 0) << "no solver process in the tank";
  v1::CancelRunRequest cancel;
  cancel.set_run_id(id);
  v1::Run after;
  ASSERT_TRUE(runs_->CancelRun(context().get(), cancel, &after).ok());
  const v1::Run ended = wait_run(
      id, [](const v1::Run& r) { return r.state() >= v1::RUN_STATE_SUCCEEDED; }, 30s);
  EXPECT_EQ(ended.state(), v1::RUN_STATE_CANCELLED);
  // The store says CANCELLED at once; the runner then stops the solver (SIGTERM, SIGKILL
  // after 3 s) and removes the tank.
  const fs::path tank = data() / "cfd" / ("run-" + std::to_string(id));
  const auto until = std::chrono::steady_clock::now() + 15s;
  while ((processes_under(data() / "cfd") > 0 || fs::exists(tank)) &&
         std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_EQ(processes_under(data() / "cfd"), 0);
  EXPECT_FALSE(fs::exists(tank));
}

TEST_F(CfdServer, AServerKilledOutrightTakesItsSolverProcessesWithIt) {
  start();
  const auto submitted =
      submit(tank_case("orphan", 60.0, {{"kind", "openfoam"}, {"ranks", 2}}), false);
  const std::int64_t id = submitted.runs(0).id();
  const v1::Run running = wait_run(
      id,
      [](const v1::Run& r) { return r.progress() > 0.0 || r.state() >= v1::RUN_STATE_SUCCEEDED; },
      120s);
  ASSERT_EQ(running.state(), v1::RUN_STATE_RUNNING) << running.error();
  ASSERT_GT(processes_under(data() / "cfd"), 0);
  server_->kill_now();  // no drain: the server cannot stop its children itself
  const auto until = std::chrono::steady_clock::now() + 15s;
  while (processes_under(data() / "cfd") > 0 && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_EQ(processes_under(data() / "cfd"), 0);
  if (HasFailure()) std::cerr << "server log:\n" << server_->log();
  server_.reset();
}

TEST_F(CfdServer, RunTimeLimitStopsEverySolverProcess) {
  start({"--run-time-limit", "4"});
  const auto submitted =
      submit(tank_case("limit", 60.0, {{"kind", "openfoam"}, {"ranks", 2}}), false);
  const std::int64_t id = submitted.runs(0).id();
  const v1::Run ended = wait_run(
      id, [](const v1::Run& r) { return r.state() >= v1::RUN_STATE_SUCCEEDED; }, 60s);
  EXPECT_EQ(ended.state(), v1::RUN_STATE_FAILED);
  EXPECT_NE(ended.error().find("wall-time limit of 4 s"), std::string::npos) << ended.error();
  EXPECT_EQ(processes_under(data() / "cfd"), 0);
}

TEST_F(CfdServer, FoamFatalErrorIsAFailedRunWithTheReason) {
  // A solver that fails as interIsoFoam does when it diverges, first in the PATH.
  const fs::path bin = temp_path() / "bin";
  write(bin / "interIsoFoam",
        "#!/bin/sh\necho 'Time = 0.5'\necho\necho '--> FOAM FATAL ERROR: '\n"
        "echo 'Maximum number of iterations exceeded: 1000'\nsleep 30\n");
  fs::permissions(bin / "interIsoFoam", fs::perms::owner_all);
  const std::string path = std::getenv("PATH") ? std::getenv("PATH") : "/usr/bin:/bin";
  ::setenv("PATH", (bin.string() + ":" + path).c_str(), 1);
  start();
  ::setenv("PATH", path.c_str(), 1);
  const auto submitted = submit(tank_case("fatal", 40.0, {{"kind", "openfoam"}}), false);
  const std::int64_t id = submitted.runs(0).id();
  const v1::Run ended = wait_run(
      id, [](const v1::Run& r) { return r.state() >= v1::RUN_STATE_SUCCEEDED; }, 60s);
  EXPECT_EQ(ended.state(), v1::RUN_STATE_FAILED);
  const std::string kept = (fs::absolute(data()) / "cfd" / ("run-" + std::to_string(id))).string();
  for (const std::string& fragment : std::vector<std::string>{
           "interIsoFoam reported a fatal error at t = 0.5 s",
           "Maximum number of iterations exceeded", "the tank is kept in " + kept}) {
    EXPECT_NE(ended.error().find(fragment), std::string::npos) << ended.error();
  }
  EXPECT_TRUE(fs::exists(fs::path(kept) / "log.interIsoFoam"));
  EXPECT_EQ(processes_under(data() / "cfd"), 0);
}

TEST_F(CfdServer, F14PairDecomposesAndMatchesTheEngineInTheLinearLimit) {
  start();
  const nlohmann::json solver{{"kind", "openfoam"}, {"mesh", "M40H4"}, {"ranks", 1}};
  constexpr double kDuration = 40.0;
  const auto full = submit(tank_case("F14tank", kDuration, solver), true);
  const auto linear = submit(tank_case("F14tank02", kDuration, solver, kLinearScale), true);
  const auto engine = submit(tank_case("F14eng02", kDuration, nullptr, kLinearScale), true);
  for (const auto* s : {&full, &linear, &engine}) {
    const v1::Batch b = wait_batch(s->batch().id(), 900s);
    ASSERT_EQ(b.state(), v1::RUN_STATE_SUCCEEDED) << get_run(s->runs(0).id()).error() << "\n"
                                                  << get_run(s->runs(1).id()).error();
    v1::GetDecompositionRequest request;
    request.set_batch_id(s->batch().id());
    v1::Decomposition d;
    ASSERT_TRUE(runs_->GetDecomposition(context().get(), request, &d).ok());
    ASSERT_EQ(d.state(), v1::DECOMPOSITION_STATE_SUCCEEDED) << d.error();
  }
  // A tank run's version names the engine (its paddle signal) and the tank generator's
  // revision, so a generator change does not reuse stored tank results; an engine run's is
  // the engine's alone. The same tank case again reuses the stored pair.
  EXPECT_EQ(get_run(full.runs(0).id()).engine_version(), basintwin::cfd::tank_engine_version());
  EXPECT_EQ(get_run(engine.runs(0).id()).engine_version(), basintwin::sim::engine_version());
  const auto again = submit(tank_case("F14tank", kDuration, solver), true);
  EXPECT_EQ(again.runs(0).reused_from_run_id(), full.runs(0).id());
  EXPECT_EQ(again.runs(1).reused_from_run_id(), full.runs(1).id());
  // The tank's runs carry the engine's channels: every gauge and the paddle signal.
  const auto crest = series(full.runs(0).id(), {"eta.WG9", "paddle.stroke"});
  ASSERT_EQ(crest.at("eta.WG9").size(), 8001u);
  ASSERT_EQ(crest.at("paddle.stroke").size(), 8001u);
  // Odd over total energy at WG9 (the whole record).
  const auto full_parts = parts(full.batch().id(), {"eta.WG9.odd"});
  const double odd = sum_squares(full_parts.at("eta.WG9.odd"), 0, 8001);
  const double total = sum_squares(crest.at("eta.WG9"), 0, 8001);
  std::cerr << "F14 M40H4 WG9: odd/total energy " << odd / total << "\n";
  EXPECT_GT(odd / total, kMinOddEnergyFraction);
  // The linear check over the group at WG9 (20-40 s).
  const auto tank_odd = parts(linear.batch().id(), {"eta.WG9.odd"}).at("eta.WG9.odd");
  const auto engine_odd = parts(engine.batch().id(), {"eta.WG9.odd"}).at("eta.WG9.odd");
  const std::size_t from = 4000, to = 8001;
  const double rms_ratio =
      std::sqrt(sum_squares(tank_odd, from, to) / sum_squares(engine_odd, from, to));
  const double corr = correlation(tank_odd, engine_odd, from, to);
  std::cerr << "F14 x 0.2 M40H4 WG9 odd: rms ratio " << rms_ratio << ", correlation " << corr
            << "\n";
  EXPECT_NEAR(rms_ratio, 1.0, kLinearAmplitudeTol);
  EXPECT_GT(corr, kLinearCorrelation);
}
