#include "server/calibration/calibrate.hpp"

#include <ceres/ceres.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "engine/floaters/floater_parser.hpp"
#include "engine/sim/run.hpp"

namespace basintwin::calibration {

using nlohmann::json;

namespace {

using Clock = std::chrono::steady_clock;

// Runs fn(0) .. fn(count - 1) on up to `threads` threads; the first exception is rethrown.
void parallel_for(std::size_t count, int threads, const std::function<void(std::size_t)>& fn) {
  const std::size_t workers = std::min<std::size_t>(count, std::max(1, threads));
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex mutex;
  auto work = [&] {
    for (std::size_t i = next++; i < count; i = next++) {
      try {
        fn(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!error) error = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  for (std::size_t w = 1; w < workers; ++w) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

// One failed evaluation: which target's case, and why.
struct EvaluationError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// What one parameter vector gives: every residual, and each target's simulated feature.
struct Evaluation {
  std::vector<double> residuals;
  std::vector<double> features;  // per target (NaN for records)
};

class Evaluator {
 public:
  Evaluator(const CalibrationSpec& spec, const CalibrateControl& control)
      : spec_(spec), control_(control) {
    run_control_.cancelled = control.cancelled;
    for (const auto& t : spec.targets) {
      offsets_.push_back(count_);
      count_ += is_series(t.type) ? t.series.size() * t.measured.front().size() : 1;
    }
  }
  std::size_t residual_count() const { return count_; }
  std::size_t offset(std::size_t target) const { return offsets_[target]; }
  std::size_t case_count() const { return spec_.cases.size(); }
  bool cancelled() const { return control_.cancelled && control_.cancelled(); }
  const CalibrateControl& control() const { return control_; }

  // The floater for x [document units]; throws EvaluationError when the reader refuses it.
  floaters::FloaterSpec floater(const std::vector<double>& x) const {
    Candidate c = make_candidate(spec_, x);
    if (!c.floater.ok())
      throw EvaluationError("the floater reader refuses the trial values: " + c.floater.message());
    c.floater.value->id = spec_.calibrated_id;
    return *c.floater.value;
  }

  // One engine run: case i with floater f.
  sim::RunOutput run(std::size_t i, const floaters::FloaterSpec& f) const {
    cases::CaseSpec c = spec_.cases[i];
    c.floater = f.id;
    c.floater_definition = floaters::to_json(f).dump();
    try {
      return sim::run_case(c, run_control_);
    } catch (const std::exception& e) {
      throw EvaluationError("the run of case \"" + c.name + "\" failed: " + e.what());
    }
  }

  // The residuals of every target from the runs of every case.
  Evaluation residuals(const std::vector<sim::RunOutput>& runs) const {
    // The pairs' decompositions, each computed once for the targets that share it.
    std::map<std::pair<std::size_t, std::size_t>, PairAnalysis> pairs;
    Evaluation ev;
    ev.residuals.resize(count_);
    ev.features.assign(spec_.targets.size(), std::nan(""));
    for (std::size_t ti = 0; ti < spec_.targets.size(); ++ti) {
      const Target& t = spec_.targets[ti];
      const sim::RunOutput& out = runs[t.case_index];
      const double w = std::sqrt(t.weight);
      double* r = ev.residuals.data() + offsets_[ti];
      if (is_series(t.type)) {
        const std::size_t first = static_cast<std::size_t>(std::llround(t.window_start / out.dt));
        const std::size_t n = t.measured.front().size();
        const PairAnalysis* pa = t.type == TargetType::kPair ? &pair(runs, t, pairs) : nullptr;
        for (std::size_t c = 0; c < t.series.size(); ++c) {
          const Series& se = t.series[c];
          const auto* x = pa ? pa->series(se.channel, se.part) : out.find(se.channel);
          if (x == nullptr) {
            throw EvaluationError("targets \"" + t.name + "\": the run has no channel " +
                                  se.label());
          }
          if (first + n > x->size()) {
            throw EvaluationError("targets \"" + t.name + "\": the run is shorter than the window");
          }
          for (std::size_t k = 0; k < n; ++k) {
            r[c * n + k] = w * ((*x)[first + k] - t.measured[c][k]) / t.uncertainties[c];
          }
        }
      } else if (is_pair_feature(t.type)) {
        const PairAnalysis& pa = pair(runs, t, pairs);
        const double num = pa.peak(t.channel, t.part);
        const double den = pa.peak(t.reference_channel, t.reference_part);
        const double f = num / den;
        if (!std::isfinite(f)) {
          throw EvaluationError("targets \"" + t.name + "\": the peak ratio " + t.channel + "." +
                                to_string(t.part) + " / " + t.reference_channel + "." +
                                to_string(t.reference_part) + " is not finite (" +
                                std::to_string(num) + " / " + std::to_string(den) + ")");
        }
        ev.features[ti] = f;
        r[0] = w * (f - t.measured_value) / t.uncertainty;
      } else {
        const auto* x = out.find(t.channel);
        if (x == nullptr)
          throw EvaluationError("targets \"" + t.name + "\": the run has no channel " + t.channel);
        const auto d = analysis::analyse_decay(*x, out.dt, t.decay);
        if (!d.ok)
          throw EvaluationError("targets \"" + t.name + "\": decay analysis: " + d.message);
        const double f = t.type == TargetType::kNaturalPeriod ? d.natural_period
                         : t.amplitude ? d.zeta_intercept + d.zeta_slope * *t.amplitude
                                       : d.mean_damping_ratio;
        ev.features[ti] = f;
        r[0] = w * (f - t.measured_value) / t.uncertainty;
      }
    }
    for (double v : ev.residuals) {
      if (!std::isfinite(v)) throw EvaluationError("a residual is not finite (the run diverged)");
    }
    return ev;
  }

 private:
  using PairCache = std::map<std::pair<std::size_t, std::size_t>, PairAnalysis>;
  // The decomposition of a target's crest/trough runs (from the cache, or computed into it).
  static const PairAnalysis& pair(const std::vector<sim::RunOutput>& runs, const Target& t,
                                  PairCache& cache) {
    const auto key = std::make_pair(t.case_index, t.trough_case_index);
    auto it = cache.find(key);
    if (it != cache.end()) return it->second;
    try {
      return cache
          .emplace(key,
                   analyse_pair(table_of(runs[t.case_index]), table_of(runs[t.trough_case_index])))
          .first->second;
    } catch (const std::exception& e) {
      throw EvaluationError("targets \"" + t.name +
                            "\": the decomposition of the pair failed: " + e.what());
    }
  }
  const CalibrationSpec& spec_;
  const CalibrateControl& control_;
  sim::RunControl run_control_;
  std::vector<std::size_t> offsets_;
  std::size_t count_ = 0;
};

// Evaluates several parameter vectors, all their engine runs in parallel. Throws
// EvaluationError for the first that fails.
std::vector<Evaluation> evaluate_all(const Evaluator& ev,
                                     const std::vector<std::vector<double>>& xs, int threads,
                                     std::atomic<std::size_t>& runs_done) {
  std::vector<floaters::FloaterSpec> floaters;
  for (const auto& x : xs) floaters.push_back(ev.floater(x));
  const std::size_t nc = ev.case_count();
  std::vector<std::vector<sim::RunOutput>> outs(xs.size(), std::vector<sim::RunOutput>(nc));
  parallel_for(xs.size() * nc, threads, [&](std::size_t k) {
    if (ev.cancelled()) throw EvaluationError("cancelled");
    outs[k / nc][k % nc] = ev.run(k % nc, floaters[k / nc]);
    const std::size_t done = ++runs_done;
    if (ev.control().on_run) ev.control().on_run(done);
  });
  // The residuals (pair decompositions included) of the points side by side too.
  std::vector<Evaluation> result(xs.size());
  parallel_for(xs.size(), threads, [&](std::size_t k) { result[k] = ev.residuals(outs[k]); });
  return result;
}

// The cost function Ceres sees: one residual block over the scaled parameters u = x / scale.
class EngineCost : public ceres::CostFunction {
 public:
  EngineCost(const CalibrationSpec& spec, const Evaluator& ev, int threads,
             std::atomic<std::size_t>& runs)
      : spec_(spec), ev_(ev), threads_(threads), runs_(runs) {
    set_num_residuals(static_cast<int>(ev.residual_count()));
    mutable_parameter_block_sizes()->push_back(static_cast<int>(spec.parameters.size()));
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const std::size_t n = spec_.parameters.size(), m = ev_.residual_count();
    std::vector<double> x(n);
    for (std::size_t j = 0; j < n; ++j) x[j] = parameters[0][j] * spec_.parameters[j].scale;
    const bool want_j = jacobians != nullptr && jacobians[0] != nullptr;
    // Points: the base (unless cached), then per parameter its two difference points.
    std::vector<std::vector<double>> xs;
    const bool cached = cache_x_ == x;
    if (!cached) xs.push_back(x);
    std::vector<std::pair<double, double>> steps(n);  // (h_minus, h_plus) from x
    if (want_j) {
      for (std::size_t j = 0; j < n; ++j) {
        const Parameter& p = spec_.parameters[j];
        double lo = -p.step, hi = p.step;
        if (x[j] + hi > p.upper)
          hi = 0.0, lo = -p.step;  // backward difference
        else if (x[j] + lo < p.lower)
          lo = 0.0, hi = p.step;  // forward difference
        steps[j] = {lo, hi};
        for (double h : {lo, hi}) {
          if (h == 0.0) continue;
          auto xp = x;
          xp[j] += h;
          xs.push_back(xp);
        }
      }
    }
    std::vector<Evaluation> evs;
    try {
      evs = evaluate_all(ev_, xs, threads_, runs_);
    } catch (const std::exception& e) {
      if (ev_.cancelled()) return false;  // not a failure of the floater: the fit stops
      ++failures_;
      std::lock_guard<std::mutex> lock(mutex_);
      last_failure_ = e.what();
      return false;
    }
    std::size_t k = 0;
    if (!cached) {
      cache_x_ = x;
      cache_ = evs[k++];
    }
    std::copy(cache_.residuals.begin(), cache_.residuals.end(), residuals);
    if (want_j) {
      Eigen::MatrixXd jac(m, n);
      for (std::size_t j = 0; j < n; ++j) {
        const auto [lo, hi] = steps[j];
        const std::vector<double>* r_lo = &cache_.residuals;
        const std::vector<double>* r_hi = &cache_.residuals;
        if (lo != 0.0) r_lo = &evs[k++].residuals;
        if (hi != 0.0) r_hi = &evs[k++].residuals;
        for (std::size_t i = 0; i < m; ++i) {
          // d r / d u_j = d r / d x_j * scale_j
          jac(i, j) = ((*r_hi)[i] - (*r_lo)[i]) / (hi - lo) * spec_.parameters[j].scale;
        }
      }
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          jacobians[0], m, n) = jac;
      jacobian_x_ = x;
      jacobian_ = jac;
    }
    return true;
  }

  // Seeds the cache with an evaluation already made (the initial point).
  void seed(const std::vector<double>& x, const Evaluation& e) const {
    cache_x_ = x;
    cache_ = e;
  }
  std::size_t runs() const { return runs_; }
  std::size_t failures() const { return failures_; }
  std::string last_failure() const { return last_failure_; }
  // The Jacobian last computed, if it was at x.
  std::optional<Eigen::MatrixXd> jacobian_at(const std::vector<double>& x) const {
    if (jacobian_x_ == x) return jacobian_;
    return std::nullopt;
  }

 private:
  const CalibrationSpec& spec_;
  const Evaluator& ev_;
  int threads_;
  // Ceres calls Evaluate from one thread (num_threads = 1); the engine runs fan out inside.
  mutable std::vector<double> cache_x_;
  mutable Evaluation cache_;
  mutable std::vector<double> jacobian_x_;
  mutable Eigen::MatrixXd jacobian_;
  std::atomic<std::size_t>& runs_;  // every engine run of the fit
  mutable std::atomic<std::size_t> failures_{0};
  mutable std::mutex mutex_;
  mutable std::string last_failure_;
};

// A history row from Ceres's iteration summary; the parameter values are the caller's.
IterationRecord iteration_record(const ceres::IterationSummary& s) {
  IterationRecord rec;
  rec.iteration = s.iteration;
  rec.cost = s.cost;
  rec.gradient_max_norm = s.gradient_max_norm;
  rec.step_norm = s.step_norm;
  rec.step_accepted = s.step_is_successful;
  rec.wall_seconds = s.cumulative_time_in_seconds;
  rec.trust_region_radius = s.trust_region_radius;
  return rec;
}

class HistoryCallback : public ceres::IterationCallback {
 public:
  HistoryCallback(const CalibrationSpec& spec, const double* u, CalibrationResult& result,
                  const CalibrateControl& control, const std::atomic<std::size_t>& runs)
      : spec_(spec), u_(u), result_(result), control_(control), runs_(runs) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    IterationRecord rec = iteration_record(s);
    rec.engine_runs = runs_;
    for (std::size_t j = 0; j < spec_.parameters.size(); ++j) {
      rec.values.push_back(u_[j] * spec_.parameters[j].scale);
    }
    result_.history.push_back(rec);
    if (control_.cancelled && control_.cancelled()) return ceres::SOLVER_ABORT;
    if (control_.on_iteration) control_.on_iteration(rec);
    return ceres::SOLVER_CONTINUE;
  }

 private:
  const CalibrationSpec& spec_;
  const double* u_;
  CalibrationResult& result_;
  const CalibrateControl& control_;
  const std::atomic<std::size_t>& runs_;
};

// The record and pair targets' series from an evaluation: simulated = measured + r * u / w.
std::vector<std::vector<double>> simulated_series(const Target& t, const Evaluator& ev,
                                                  std::size_t ti, const Evaluation& e) {
  std::vector<std::vector<double>> out;
  const std::size_t n = t.measured.front().size();
  const double w = std::sqrt(t.weight);
  for (std::size_t c = 0; c < t.series.size(); ++c) {
    std::vector<double> x(n);
    for (std::size_t k = 0; k < n; ++k) {
      x[k] = t.measured[c][k] + e.residuals[ev.offset(ti) + c * n + k] * t.uncertainties[c] / w;
    }
    out.push_back(std::move(x));
  }
  return out;
}

// Per-target cost and rms from an evaluation.
void target_figures(const CalibrationSpec& spec, const Evaluator& ev, const Evaluation& e,
                    bool after, std::vector<TargetResult>& out) {
  for (std::size_t ti = 0; ti < spec.targets.size(); ++ti) {
    const Target& t = spec.targets[ti];
    TargetResult& tr = out[ti];
    const std::size_t n = tr.residuals;
    double cost = 0.0, sq = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double r = e.residuals[ev.offset(ti) + i];
      cost += 0.5 * r * r;
      // Undo weight and uncertainty for the rms in the channel's unit.
      const double u =
          is_series(t.type) ? t.uncertainties[i / t.measured.front().size()] : t.uncertainty;
      const double d = r * u / std::sqrt(t.weight);
      sq += d * d;
    }
    const double rms = n ? std::sqrt(sq / n) : 0.0;
    if (after) {
      tr.cost_after = cost;
      tr.rms_after = rms;
      if (!is_series(t.type)) tr.after = e.features[ti];
    } else {
      tr.cost_before = cost;
      tr.rms_before = rms;
      if (!is_series(t.type)) tr.before = e.features[ti];
    }
  }
}

std::string termination_name(ceres::TerminationType t) {
  switch (t) {
    case ceres::CONVERGENCE:
      return "CONVERGENCE";
    case ceres::NO_CONVERGENCE:
      return "NO_CONVERGENCE";
    case ceres::FAILURE:
      return "FAILURE";
    case ceres::USER_SUCCESS:
      return "USER_SUCCESS";
    case ceres::USER_FAILURE:
      return "USER_FAILURE";
  }
  return "UNKNOWN";
}

}  // namespace

CalibrationResult calibrate(const CalibrationSpec& spec, const CalibrateControl& control) {
  const auto t0 = Clock::now();
  const std::size_t n = spec.parameters.size();
  CalibrationResult result;
  result.name = spec.name;
  result.base_id = spec.base.id;
  result.calibrated_id = spec.calibrated_id;
  result.threads = spec.solver.threads > 0
                       ? spec.solver.threads
                       : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  Evaluator ev(spec, control);
  auto stop_if_cancelled = [&] {
    if (control.cancelled && control.cancelled()) throw CalibrationCancelled();
  };
  result.residual_count = ev.residual_count();
  for (const auto& t : spec.targets) {
    TargetResult tr;
    tr.name = t.name;
    tr.type = t.type;
    tr.residuals = is_series(t.type) ? t.series.size() * t.measured.front().size() : 1;
    if (!is_series(t.type)) tr.measured = t.measured_value;
    result.targets.push_back(tr);
  }

  // The initial point: its runs must succeed.
  std::vector<double> x0;
  for (const auto& p : spec.parameters) x0.push_back(p.initial);
  std::atomic<std::size_t> runs{0};
  Evaluation initial;
  try {
    initial = evaluate_all(ev, {x0}, result.threads, runs).front();
  } catch (const std::exception& e) {
    stop_if_cancelled();
    throw std::runtime_error(std::string("the initial parameters do not give a usable run: ") +
                             e.what());
  }
  target_figures(spec, ev, initial, false, result.targets);

  std::vector<double> u(n);
  for (std::size_t j = 0; j < n; ++j) u[j] = spec.parameters[j].initial / spec.parameters[j].scale;
  auto* cost = new EngineCost(spec, ev, result.threads, runs);
  cost->seed(x0, initial);
  ceres::Problem problem;  // owns cost
  problem.AddResidualBlock(cost, nullptr, u.data());
  for (std::size_t j = 0; j < n; ++j) {
    problem.SetParameterLowerBound(u.data(), static_cast<int>(j),
                                   spec.parameters[j].lower / spec.parameters[j].scale);
    problem.SetParameterUpperBound(u.data(), static_cast<int>(j),
                                   spec.parameters[j].upper / spec.parameters[j].scale);
  }
  ceres::Solver::Options options;
  options.minimizer_type = ceres::TRUST_REGION;
  options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = spec.solver.max_iterations;
  options.function_tolerance = spec.solver.function_tolerance;
  options.gradient_tolerance = spec.solver.gradient_tolerance;
  options.parameter_tolerance = spec.solver.parameter_tolerance;
  options.max_solver_time_in_seconds = spec.solver.max_wall_seconds;
  options.num_threads = 1;  // the engine runs are parallel inside Evaluate
  // With bounds, Ceres follows each trust-region step by a projected line search that asks
  // for the Jacobian at every trial point (2n + 1 runs per case instead of one); the trust
  // region's own accept/reject test is enough here.
  options.max_num_line_search_step_size_iterations = 0;
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  options.update_state_every_iteration = true;
  HistoryCallback history(spec, u.data(), result, control, runs);
  options.callbacks.push_back(&history);
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  stop_if_cancelled();

  result.initial_cost = summary.initial_cost;
  result.final_cost = summary.final_cost;
  // Ceres does not call the callbacks for the iteration that meets a stop rule on its step:
  // complete the history from the summary, so it has one row per iteration.
  std::vector<double> x_final(n);
  for (std::size_t j = 0; j < n; ++j) x_final[j] = u[j] * spec.parameters[j].scale;
  for (std::size_t k = result.history.size(); k < summary.iterations.size(); ++k) {
    const ceres::IterationSummary& s = summary.iterations[k];
    IterationRecord rec = iteration_record(s);
    rec.engine_runs = runs;
    rec.values = x_final;
    result.history.push_back(rec);
    if (control.on_iteration) control.on_iteration(rec);
  }
  result.iterations =
      summary.iterations.empty() ? 0 : static_cast<int>(summary.iterations.size()) - 1;
  result.termination = termination_name(summary.termination_type);
  result.message = summary.message;
  result.converged = summary.termination_type == ceres::CONVERGENCE;

  std::vector<double> x(n);
  for (std::size_t j = 0; j < n; ++j) x[j] = u[j] * spec.parameters[j].scale;

  // The final point's residuals and Jacobian (reused from the last accepted step when there).
  std::optional<Eigen::MatrixXd> jac = cost->jacobian_at(x);
  Evaluation final_eval;
  try {
    final_eval = evaluate_all(ev, {x}, result.threads, runs).front();
    if (!jac) {
      std::vector<double> r(ev.residual_count());
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> jr(ev.residual_count(),
                                                                                n);
      double* jp = jr.data();
      const double* up = u.data();
      if (cost->Evaluate(&up, r.data(), &jp)) jac = Eigen::MatrixXd(jr);
    }
  } catch (const std::exception& e) {
    stop_if_cancelled();
    result.warnings.push_back(std::string("the final point could not be re-run: ") + e.what());
  }
  if (!final_eval.residuals.empty()) {
    target_figures(spec, ev, final_eval, true, result.targets);
    for (std::size_t ti = 0; ti < spec.targets.size(); ++ti) {
      const Target& t = spec.targets[ti];
      if (!is_series(t.type)) continue;
      const auto before = simulated_series(t, ev, ti, initial);
      const auto after = simulated_series(t, ev, ti, final_eval);
      const double dt = 1.0 / spec.cases[t.case_index].output_rate_hz;
      for (std::size_t c = 0; c < t.series.size(); ++c) {
        result.curves.push_back(
            {t.name, t.series[c].label(), t.window_start, dt, t.measured[c], before[c], after[c]});
      }
    }
  }

  // Covariance: (J^T J)^-1 s^2 in u, through the eigen-decomposition of J^T J with its
  // columns normalised (a scale-free rank test), pseudo-inverse over the identified subspace.
  const std::size_t m = ev.residual_count();
  result.residual_variance =
      m > n ? 2.0 * result.final_cost / static_cast<double>(m - n) : std::nan("");
  result.covariance_method =
      "(J^T J)^+ s^2 with s^2 = 2 F / (m - n) (the residual variance at the optimum); J by central "
      "differences at the final parameters, columns normalised before the eigen-decomposition; "
      "eigenvalues below rank_tolerance times the largest are unidentified directions";
  for (std::size_t j = 0; j < n; ++j) {
    const Parameter& p = spec.parameters[j];
    ParameterResult pr;
    pr.path = p.path.text;
    for (const auto& t : p.tied) pr.tied.push_back(t.text);
    pr.initial = p.initial;
    pr.final = x[j];
    pr.lower = p.lower;
    pr.upper = p.upper;
    pr.scale = p.scale;
    pr.at_bound =
        std::abs(x[j] - p.lower) <= 1e-9 * p.scale || std::abs(x[j] - p.upper) <= 1e-9 * p.scale;
    if (pr.at_bound)
      result.warnings.push_back(p.path.text + " ended on a bound; its std_dev ignores the bound");
    result.parameters.push_back(pr);
  }
  if (jac) {
    const Eigen::MatrixXd& J = *jac;
    Eigen::VectorXd norms = J.colwise().norm().transpose();
    std::vector<bool> dead(n, false);
    Eigen::VectorXd d_inv(n);
    for (std::size_t j = 0; j < n; ++j) {
      dead[j] = !(norms[j] > 0.0);
      d_inv[j] = dead[j] ? 0.0 : 1.0 / norms[j];
    }
    const Eigen::MatrixXd jn = J * d_inv.asDiagonal();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(jn.transpose() * jn);
    const Eigen::VectorXd& lambda = eig.eigenvalues();
    const double lmax = lambda.maxCoeff();
    Eigen::MatrixXd pinv = Eigen::MatrixXd::Zero(n, n);
    std::vector<bool> weak(n, false);
    result.rank = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const Eigen::VectorXd v = eig.eigenvectors().col(k);
      if (lmax > 0.0 && lambda[k] > spec.solver.rank_tolerance * lmax) {
        pinv += v * v.transpose() / lambda[k];
        ++result.rank;
      } else {
        for (std::size_t j = 0; j < n; ++j) {
          if (!dead[j] && std::abs(v[j]) > 0.1) weak[j] = true;
        }
      }
    }
    const double s2 = std::isfinite(result.residual_variance) ? result.residual_variance : 1.0;
    for (std::size_t j = 0; j < n; ++j) {
      ParameterResult& pr = result.parameters[j];
      if (dead[j] || weak[j]) {
        pr.identifiable = false;
        result.not_identifiable.push_back(pr.path);
        continue;
      }
      const double var_u = pinv(j, j) * d_inv[j] * d_inv[j] * s2;
      pr.std_dev = std::sqrt(std::max(0.0, var_u)) * spec.parameters[j].scale;
    }
    if (!result.not_identifiable.empty()) {
      std::string names;
      for (const auto& p : result.not_identifiable) names += (names.empty() ? "" : ", ") + p;
      std::string dead_names;
      for (std::size_t j = 0; j < n; ++j)
        if (dead[j]) dead_names += (dead_names.empty() ? "" : ", ") + spec.parameters[j].path.text;
      result.warnings.push_back(
          "the covariance is rank deficient (rank " + std::to_string(result.rank) + " of " +
          std::to_string(n) + "): the targets cannot identify " + names +
          (dead_names.empty() ? " separately (they act together; fix all but one, or add a target "
                                "that separates them)"
                              : " (the targets do not depend on " + dead_names + ")"));
    }
  } else {
    result.warnings.push_back("no Jacobian at the final point: no standard deviations");
  }

  stop_if_cancelled();
  result.calibrated_document = make_candidate(spec, x).document;
  result.calibrated_document["id"] = spec.calibrated_id;
  result.engine_runs = runs;
  result.failed_evaluations = cost->failures();
  result.last_failure = cost->last_failure();
  if (result.failed_evaluations > 0) {
    result.warnings.push_back(
        std::to_string(result.failed_evaluations) +
        " trial step(s) were rejected because a run failed; the last: " + result.last_failure);
  }
  result.wall_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return result;
}

json to_json(const CalibrationResult& r) {
  auto opt = [](const std::optional<double>& v) { return v ? json(*v) : json(nullptr); };
  json params = json::array();
  for (const auto& p : r.parameters) {
    params.push_back({{"path", p.path},
                      {"tied", p.tied},
                      {"initial", p.initial},
                      {"final", p.final},
                      {"std_dev", opt(p.std_dev)},
                      {"lower", p.lower},
                      {"upper", p.upper},
                      {"scale", p.scale},
                      {"identifiable", p.identifiable},
                      {"at_bound", p.at_bound}});
  }
  json targets = json::array();
  for (const auto& t : r.targets) {
    json tj{{"name", t.name},
            {"type", to_string(t.type)},
            {"residuals", t.residuals},
            {"cost_before", t.cost_before},
            {"cost_after", t.cost_after},
            {"rms_before", t.rms_before},
            {"rms_after", t.rms_after}};
    if (!is_series(t.type)) {
      tj["measured"] = opt(t.measured);
      tj["before"] = opt(t.before);
      tj["after"] = opt(t.after);
    }
    targets.push_back(tj);
  }
  return {{"name", r.name},
          {"base_floater", r.base_id},
          {"calibrated_floater", r.calibrated_id},
          {"initial_cost", r.initial_cost},
          {"final_cost", r.final_cost},
          {"iterations", r.iterations},
          {"termination", r.termination},
          {"message", r.message},
          {"converged", r.converged},
          {"parameters", params},
          {"not_identifiable", r.not_identifiable},
          {"warnings", r.warnings},
          {"covariance",
           {{"method", r.covariance_method},
            {"residual_variance",
             std::isfinite(r.residual_variance) ? json(r.residual_variance) : json(nullptr)},
            {"rank", r.rank}}},
          {"targets", targets},
          {"residuals", r.residual_count},
          {"engine_runs", r.engine_runs},
          {"failed_evaluations", r.failed_evaluations},
          {"threads", r.threads},
          {"wall_seconds", r.wall_seconds}};
}

json history_json(const CalibrationResult& r) {
  json rows = json::array();
  for (const auto& h : r.history) {
    json values = json::object();
    for (std::size_t j = 0; j < r.parameters.size() && j < h.values.size(); ++j) {
      values[r.parameters[j].path] = h.values[j];
    }
    rows.push_back({{"iteration", h.iteration},
                    {"cost", h.cost},
                    {"gradient_max_norm", h.gradient_max_norm},
                    {"step_norm", h.step_norm},
                    {"step_accepted", h.step_accepted},
                    {"wall_s", h.wall_seconds},
                    {"trust_region_radius", h.trust_region_radius},
                    {"engine_runs", h.engine_runs},
                    {"values", values}});
  }
  return rows;
}

json curves_json(const CalibrationResult& r, std::size_t max_points) {
  json out = json::array();
  for (const auto& c : r.curves) {
    const std::size_t n = c.measured.size();
    const std::size_t step =
        max_points == 0 || n <= max_points ? 1 : (n + max_points - 1) / max_points;
    auto pick = [&](const std::vector<double>& v) {
      json a = json::array();
      for (std::size_t k = 0; k < v.size(); k += step) a.push_back(v[k]);
      return a;
    };
    out.push_back({{"target", c.target},
                   {"series", c.series},
                   {"t0", c.t0},
                   {"dt", c.dt * static_cast<double>(step)},
                   {"decimation", step},
                   {"samples", n},
                   {"measured", pick(c.measured)},
                   {"before", pick(c.before)},
                   {"after", pick(c.after)}});
  }
  return out;
}

void write_calibration_outputs(const CalibrationResult& r, const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create " + dir.string() + ": " + ec.message());
  auto write = [&](const std::string& name, const std::string& text) {
    const auto p = dir / name;
    std::ofstream out(p, std::ios::binary);
    out << text;
    out.close();
    if (!out) throw std::runtime_error("cannot write " + p.string());
  };
  write("result.json", to_json(r).dump(2) + "\n");
  std::string csv = "iteration,cost,gradient_max_norm,step_norm,step_accepted,wall_s";
  for (const auto& p : r.parameters) {
    std::string name = p.path;  // quoted: paths may hold commas or spaces
    csv += ",\"" + name + "\"";
  }
  csv += "\n";
  char buf[64];
  for (const auto& h : r.history) {
    csv += std::to_string(h.iteration);
    for (double v : {h.cost, h.gradient_max_norm, h.step_norm}) {
      std::snprintf(buf, sizeof buf, ",%.17g", v);
      csv += buf;
    }
    csv += h.step_accepted ? ",1" : ",0";
    std::snprintf(buf, sizeof buf, ",%.3f", h.wall_seconds);
    csv += buf;
    for (double v : h.values) {
      std::snprintf(buf, sizeof buf, ",%.17g", v);
      csv += buf;
    }
    csv += "\n";
  }
  write("history.csv", csv);
  write(r.calibrated_id + ".json", r.calibrated_document.dump(2) + "\n");
}

}  // namespace basintwin::calibration
