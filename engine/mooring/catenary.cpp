#include "engine/mooring/catenary.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace basintwin::mooring {
namespace {

void require(bool ok, const char* field, double value, const char* allowed) {
  if (ok) return;
  std::ostringstream msg;
  msg << "catenary: " << field << " = " << value << " is invalid; allowed: " << allowed;
  throw std::invalid_argument(msg.str());
}

bool resting(const CatenaryProblem& p, double v) {
  return p.seabed && v < p.weight_per_length * p.length;
}

// Residual (computed - given spans) and its Jacobian with respect to (H, V).
void residual(const CatenaryProblem& p, double h_t, double v, Eigen::Vector2d& f,
              Eigen::Matrix2d& jac) {
  const double w = p.weight_per_length;
  const double big_l = p.length;
  const double ea = p.axial_stiffness;
  const double x = v / h_t;
  const double sx = std::sqrt(1.0 + x * x);
  if (resting(p, v)) {
    f(0) = big_l - v / w + h_t / w * std::asinh(x) + h_t * big_l / ea - p.horizontal_span;
    f(1) = h_t / w * (sx - 1.0) + v * v / (2.0 * ea * w) - p.vertical_span;
    jac(0, 0) = (std::asinh(x) - x / sx) / w + big_l / ea;
    jac(0, 1) = (1.0 / sx - 1.0) / w;
    jac(1, 0) = (1.0 / sx - 1.0) / w;
    jac(1, 1) = x / (sx * w) + v / (ea * w);
    return;
  }
  const double xa = (v - w * big_l) / h_t;
  const double sa = std::sqrt(1.0 + xa * xa);
  f(0) = h_t / w * (std::asinh(x) - std::asinh(xa)) + h_t * big_l / ea - p.horizontal_span;
  f(1) = h_t / w * (sx - sa) + (v * big_l - 0.5 * w * big_l * big_l) / ea - p.vertical_span;
  jac(0, 0) = (std::asinh(x) - x / sx - std::asinh(xa) + xa / sa) / w + big_l / ea;
  jac(0, 1) = (1.0 / sx - 1.0 / sa) / w;
  jac(1, 0) = (1.0 / sx - 1.0 / sa) / w;
  jac(1, 1) = (x / sx - xa / sa) / w + big_l / ea;
}

}  // namespace

double CatenarySolution::fairlead_tension() const {
  return std::hypot(horizontal_tension, fairlead_vertical);
}

CatenarySolution solve_catenary(const CatenaryProblem& p) {
  require(std::isfinite(p.horizontal_span) && p.horizontal_span > 0.0, "horizontal_span",
          p.horizontal_span, "finite and > 0 [m]");
  require(std::isfinite(p.vertical_span) && (!p.seabed || p.vertical_span >= 0.0), "vertical_span",
          p.vertical_span, "finite, and >= 0 with a seabed [m]");
  require(std::isfinite(p.length) && p.length > 0.0, "length", p.length, "finite and > 0 [m]");
  require(std::isfinite(p.weight_per_length) && p.weight_per_length > 0.0, "weight_per_length",
          p.weight_per_length, "finite and > 0 [N/m]");
  require(std::isfinite(p.axial_stiffness) && p.axial_stiffness > 0.0, "axial_stiffness",
          p.axial_stiffness, "finite and > 0 [N]");

  const double l = p.horizontal_span;
  const double h = p.vertical_span;
  const double w = p.weight_per_length;
  // Starting guess of Peyrot & Goulois (1979), as in MAP++.
  double lambda = 0.2;
  const double chord2 = l * l + h * h;
  if (p.length * p.length > chord2) {
    lambda = std::sqrt(3.0 * ((p.length * p.length - h * h) / (l * l) - 1.0));
  } else {
    lambda = 0.2;
  }
  double h_t = std::max(std::abs(w * l / (2.0 * lambda)), 1e-6 * w * p.length);
  double v = 0.5 * w * (h / std::tanh(lambda) + p.length);

  CatenarySolution sol;
  const double span_scale = std::max({l, std::abs(h), p.length});
  Eigen::Vector2d f;
  Eigen::Matrix2d jac;
  residual(p, h_t, v, f, jac);
  for (int it = 1; it <= 200; ++it) {
    sol.iterations = it;
    const Eigen::Vector2d step = jac.fullPivLu().solve(-f);
    // Backtrack to keep H > 0 and reduce the residual.
    double factor = 1.0;
    double h_new = h_t;
    double v_new = v;
    Eigen::Vector2d f_new;
    Eigen::Matrix2d jac_new;
    for (int k = 0; k < 60; ++k) {
      h_new = h_t + factor * step(0);
      v_new = v + factor * step(1);
      if (h_new > 0.0 && std::isfinite(h_new) && std::isfinite(v_new)) {
        residual(p, h_new, v_new, f_new, jac_new);
        if (f_new.allFinite() && f_new.norm() < (1.0 - 1e-4 * factor) * f.norm()) break;
      }
      factor *= 0.5;
    }
    const bool tiny_step =
        std::abs(h_new - h_t) <= 1e-15 * h_t && std::abs(v_new - v) <= 1e-15 * std::abs(v) + 1e-300;
    if (!(h_new > 0.0) || !f_new.allFinite()) break;
    h_t = h_new;
    v = v_new;
    f = f_new;
    jac = jac_new;
    if (f.lpNorm<Eigen::Infinity>() <= 1e-13 * span_scale || tiny_step) {
      sol.converged = f.lpNorm<Eigen::Infinity>() <= 1e-9 * span_scale;
      break;
    }
  }
  sol.horizontal_tension = h_t;
  sol.fairlead_vertical = v;
  if (resting(p, v)) {
    sol.anchor_vertical = 0.0;
    sol.grounded_length = p.length - v / w;
  } else {
    sol.anchor_vertical = v - w * p.length;
    sol.grounded_length = 0.0;
  }
  if (!sol.converged) {
    std::ostringstream msg;
    msg << "catenary: Newton did not converge (span residual " << f.lpNorm<Eigen::Infinity>()
        << " m after " << sol.iterations << " iterations)";
    sol.message = msg.str();
  }
  return sol;
}

Eigen::Vector2d catenary_point(const CatenaryProblem& p, const CatenarySolution& sol, double s) {
  const double w = p.weight_per_length;
  const double ea = p.axial_stiffness;
  const double h_t = sol.horizontal_tension;
  s = std::clamp(s, 0.0, p.length);
  if (sol.grounded_length > 0.0) {
    const double lb = sol.grounded_length;
    if (s <= lb) return {s + h_t * s / ea, 0.0};
    const double vs = w * (s - lb);
    return {lb + h_t / w * std::asinh(vs / h_t) + h_t * s / ea,
            h_t / w * (std::sqrt(1.0 + (vs / h_t) * (vs / h_t)) - 1.0) +
                w * (s - lb) * (s - lb) / (2.0 * ea)};
  }
  const double va = sol.fairlead_vertical - w * p.length;
  const double vs = va + w * s;
  return {h_t / w * (std::asinh(vs / h_t) - std::asinh(va / h_t)) + h_t * s / ea,
          h_t / w *
                  (std::sqrt(1.0 + (vs / h_t) * (vs / h_t)) -
                   std::sqrt(1.0 + (va / h_t) * (va / h_t))) +
              (va * s + 0.5 * w * s * s) / ea};
}

double catenary_tension(const CatenaryProblem& p, const CatenarySolution& sol, double s) {
  const double w = p.weight_per_length;
  s = std::clamp(s, 0.0, p.length);
  double vs = 0.0;
  if (sol.grounded_length > 0.0) {
    vs = s <= sol.grounded_length ? 0.0 : w * (s - sol.grounded_length);
  } else {
    vs = sol.fairlead_vertical - w * p.length + w * s;
  }
  return std::hypot(sol.horizontal_tension, vs);
}

}  // namespace basintwin::mooring
