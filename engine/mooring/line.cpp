#include "engine/mooring/line.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "engine/mooring/catenary.hpp"

namespace basintwin::mooring {

using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

std::string bad(const char* field, double value, const char* allowed) {
  std::ostringstream msg;
  msg << field << " = " << value << " is invalid; allowed: " << allowed;
  return msg.str();
}

bool finite3(const Vector3d& v) { return v.allFinite(); }

// Outer product q q^T of a unit vector.
Matrix3d outer(const Vector3d& q) { return q * q.transpose(); }

// m += a x x^T + b I, entry by entry (m symmetric stays symmetric).
inline void add_scaled_outer(Matrix3d& m, double a, const Vector3d& x, double b) {
  const double ax = a * x.x(), ay = a * x.y(), az = a * x.z();
  const double xy = ax * x.y(), xz = ax * x.z(), yz = ay * x.z();
  m(0, 0) += ax * x.x() + b;
  m(1, 1) += ay * x.y() + b;
  m(2, 2) += az * x.z() + b;
  m(0, 1) += xy;
  m(1, 0) += xy;
  m(0, 2) += xz;
  m(2, 0) += xz;
  m(1, 2) += yz;
  m(2, 1) += yz;
}

// Symmetric block-tridiagonal systems with diagonal blocks d[0..n-1] and off-diagonal
// blocks b[0..n-2] (b[k] couples unknowns k and k+1, both ways), by block Thomas
// elimination. The matrices met here are dominated by their diagonal blocks (mass / beta^2,
// or the stiffness of taut segments plus the pseudo-time term), so no pivoting across blocks
// is needed. factor() overwrites d with the inverses of the eliminated diagonal blocks and
// fills l with the elimination multipliers; substitute() then solves for any right-hand side.
void factor_block_tridiagonal(std::vector<Matrix3d>& d, const std::vector<Matrix3d>& b,
                              std::vector<Matrix3d>& l) {
  const size_t n = d.size();
  l.resize(n > 0 ? n - 1 : 0);
  d[0] = d[0].inverse().eval();
  for (size_t k = 1; k < n; ++k) {
    l[k - 1].noalias() = b[k - 1] * d[k - 1];  // b^T = b: symmetric coupling blocks
    d[k].noalias() -= l[k - 1] * b[k - 1];
    d[k] = d[k].inverse().eval();
  }
}

void substitute_block_tridiagonal(const std::vector<Matrix3d>& d_inv,
                                  const std::vector<Matrix3d>& b, const std::vector<Matrix3d>& l,
                                  std::vector<Vector3d>& rhs) {
  const int n = static_cast<int>(d_inv.size());
  for (int k = 1; k < n; ++k) rhs[k].noalias() -= l[k - 1] * rhs[k - 1];
  rhs[n - 1] = d_inv[n - 1] * rhs[n - 1];
  for (int k = n - 2; k >= 0; --k) {
    rhs[k] -= b[k] * rhs[k + 1];
    rhs[k] = d_inv[k] * rhs[k];
  }
}

void solve_block_tridiagonal(std::vector<Matrix3d>& d, const std::vector<Matrix3d>& b,
                             std::vector<Vector3d>& rhs) {
  std::vector<Matrix3d> l;
  factor_block_tridiagonal(d, b, l);
  substitute_block_tridiagonal(d, b, l, rhs);
}

}  // namespace

// Jacobian blocks of the node forces: seg_k[j] = d(force of segment j on node j)/d r_{j+1}
// (symmetric; the other three blocks follow by sign), seg_c[j] likewise for velocities,
// node_k[i] and node_c[i] the node-local derivatives dF_i/dr_i and dF_i/dv_i (seabed,
// spring, drag).
struct Line::Blocks {
  std::vector<Matrix3d> seg_k, seg_c, node_k, node_c;
  void reset(int segments) {
    seg_k.assign(segments, Matrix3d::Zero());
    seg_c.assign(segments, Matrix3d::Zero());
    node_k.assign(segments + 1, Matrix3d::Zero());
    node_c.assign(segments + 1, Matrix3d::Zero());
  }
};

// Work arrays of a step, kept between steps so that stepping does not allocate.
struct Line::Scratch {
  // Where the last failed step stopped (for the error message).
  struct Failure {
    double time = 0.0, dt = 0.0;  // start and length of the failed (sub-)step [s]
    double residual = 0.0;        // largest node residual |G_i| [N]
    int node = 0;                 // at this node
    int segment = 0;              // the segment beside it nearest the slack-taut switch
    double strain = 0.0;          // its strain l / l0 - 1 [-]
    double strain_rate = 0.0;     // (dl/dt) / l0 [1/s]
    double tension = 0.0;         // max(0, EA strain + BA (dl/dt) / l0) [N]
  } failure;
  std::vector<Vector3d> r, v, r_hat, v_hat, force, rhs, r_out, v_out, force_out;
  // Line search: the inertia centre r_hat + beta v_hat, the residual before the solve, a
  // trial iterate and its velocities, and what Pi freezes at the base iterate: per segment
  // q . (r_hat_{j+1} - r_hat_j), per node the tangent, the flow velocity and the fluid
  // inertia force.
  std::vector<Vector3d> r_tilde, residual, branch, r_try, v_try, node_q, node_u, node_f;
  std::vector<double> seg_ref;
  std::vector<char> taut_try;    // segment carries tension at the full Newton step
  std::vector<char> taut_base;   // segment taut at the last iterate
  std::vector<char> keep_stiff;  // segment stiff in the Jacobian (active-set prediction)
  std::vector<Matrix3d> mass, diag, off, lower;
  std::vector<char> taut;      // segment taut when the factors were built
  std::vector<char> taut_now;  // segment taut at the current iterate
  Blocks jac;
  void resize(int segments, int count) {
    const size_t nodes = static_cast<size_t>(segments) + 1;
    if (r.size() == nodes && v.size() == nodes && rhs.size() == static_cast<size_t>(count))
      return;  // already sized (r and v are swapped with the state, which may be empty)
    for (auto* a : {&r, &v, &r_hat, &v_hat}) a->resize(nodes);
    mass.resize(nodes);
    diag.resize(count);
    off.resize(std::max(count - 1, 0));
    rhs.resize(count);
    residual.resize(count);
    branch.resize(count);
    for (auto* a : {&r_tilde, &r_try, &v_try, &node_q, &node_u, &node_f}) a->resize(nodes);
    seg_ref.resize(segments);
    taut_try.resize(segments);
    taut_base.resize(segments);
    keep_stiff.resize(segments);
    taut.resize(segments);
    taut_now.resize(segments);
  }
};

Line::Line(const Line& other)
    : params_(other.params_),
      environment_(other.environment_),
      options_(other.options_),
      state_(other.state_),
      l0_(other.l0_),
      area_(other.area_),
      ba_(other.ba_),
      last_newton_iterations_(other.last_newton_iterations_),
      last_substeps_(other.last_substeps_),
      last_inputs_(other.last_inputs_),
      scratch_(std::make_unique<Scratch>()) {}

Line& Line::operator=(const Line& other) {
  if (this != &other) {
    Line copy(other);
    *this = std::move(copy);
  }
  return *this;
}

Line::Line(Line&&) noexcept = default;
Line& Line::operator=(Line&&) noexcept = default;
Line::~Line() = default;

std::optional<std::string> validation_error(const LineParams& p) {
  if (!finite3(p.anchor)) return "anchor must be finite [m]";
  if (!(std::isfinite(p.length) && p.length > 0.0))
    return bad("length", p.length, "finite and > 0 [m]");
  if (!(std::isfinite(p.diameter) && p.diameter > 0.0))
    return bad("diameter", p.diameter, "finite and > 0 [m]");
  if (!(std::isfinite(p.mass_per_length) && p.mass_per_length > 0.0))
    return bad("mass_per_length", p.mass_per_length, "finite and > 0 [kg/m]");
  if (!(std::isfinite(p.axial_stiffness) && p.axial_stiffness > 0.0))
    return bad("axial_stiffness", p.axial_stiffness, "finite and > 0 [N]");
  if (!(std::isfinite(p.internal_damping) && p.internal_damping >= 0.0))
    return bad("internal_damping", p.internal_damping, "finite and >= 0 [N s]");
  if (!(std::isfinite(p.internal_damping_ratio) && p.internal_damping_ratio >= 0.0))
    return bad("internal_damping_ratio", p.internal_damping_ratio, "finite and >= 0 [-]");
  if (p.internal_damping > 0.0 && p.internal_damping_ratio > 0.0)
    return bad("internal_damping_ratio", p.internal_damping_ratio,
               "0 when internal_damping (BA) is given; set one of the two");
  if (!(std::isfinite(p.drag_normal) && p.drag_normal >= 0.0))
    return bad("drag_normal", p.drag_normal, "finite and >= 0 [-]");
  if (!(std::isfinite(p.drag_tangential) && p.drag_tangential >= 0.0))
    return bad("drag_tangential", p.drag_tangential, "finite and >= 0 [-]");
  if (!(std::isfinite(p.added_mass_normal) && p.added_mass_normal >= 0.0))
    return bad("added_mass_normal", p.added_mass_normal, "finite and >= 0 [-]");
  if (!(std::isfinite(p.added_mass_tangential) && p.added_mass_tangential >= 0.0))
    return bad("added_mass_tangential", p.added_mass_tangential, "finite and >= 0 [-]");
  if (!(p.seabed.depth > 0.0))  // +infinity (no seabed) is allowed
    return bad("seabed.depth", p.seabed.depth, "> 0 [m], or infinity for no seabed");
  if (!(std::isfinite(p.seabed.stiffness) && p.seabed.stiffness >= 0.0))
    return bad("seabed.stiffness", p.seabed.stiffness, "finite and >= 0 [Pa/m]");
  if (!(std::isfinite(p.seabed.damping) && p.seabed.damping >= 0.0))
    return bad("seabed.damping", p.seabed.damping, "finite and >= 0 [Pa s/m]");
  if (std::isfinite(p.seabed.depth) && p.anchor.z() < -p.seabed.depth - 1e-9 * p.seabed.depth)
    return bad("anchor.z", p.anchor.z(), "on or above the seabed z = -seabed.depth [m]");
  if (!(std::isfinite(p.spring_stiffness) && p.spring_stiffness >= 0.0))
    return bad("spring_stiffness", p.spring_stiffness, "finite and >= 0 [N/m] (0 = no spring)");
  if (!(std::isfinite(p.spring_length) && p.spring_length >= 0.0))
    return bad("spring_length", p.spring_length, "finite and >= 0 [m]");
  if (p.segments < 1 || p.segments > 1000)
    return bad("segments", p.segments, "an integer from 1 to 1000");
  if (p.segments == 1 && p.spring_stiffness == 0.0)
    return bad("segments", p.segments,
               ">= 2 without a series spring (a single segment between two fixed ends has "
               "no free node)");
  return std::nullopt;
}

std::optional<std::string> validation_error(const LineSolverOptions& o) {
  if (o.max_newton_iterations < 1)
    return bad("max_newton_iterations", o.max_newton_iterations, ">= 1");
  if (!(std::isfinite(o.newton_tolerance) && o.newton_tolerance > 0.0))
    return bad("newton_tolerance", o.newton_tolerance, "finite and > 0 [m]");
  if (o.max_static_iterations < 1)
    return bad("max_static_iterations", o.max_static_iterations, ">= 1");
  if (!(std::isfinite(o.static_tolerance) && o.static_tolerance > 0.0))
    return bad("static_tolerance", o.static_tolerance, "finite and > 0 [-]");
  return std::nullopt;
}

Line::Line(LineParams params, Environment environment, LineSolverOptions options)
    : params_(std::move(params)),
      environment_(std::move(environment)),
      options_(options),
      scratch_(std::make_unique<Scratch>()) {
  if (auto err = validation_error(params_)) throw std::invalid_argument("mooring line: " + *err);
  if (auto err = validation_error(options_))
    throw std::invalid_argument("mooring line options: " + *err);
  if (!(std::isfinite(environment_.water_density) && environment_.water_density >= 0.0))
    throw std::invalid_argument("mooring line: " + bad("water_density", environment_.water_density,
                                                       "finite and >= 0 [kg/m^3]"));
  if (!(std::isfinite(environment_.gravity) && environment_.gravity >= 0.0))
    throw std::invalid_argument("mooring line: " +
                                bad("gravity", environment_.gravity, "finite and >= 0 [m/s^2]"));
  const int n = params_.segments;
  l0_ = params_.length / n;
  area_ = std::numbers::pi * params_.diameter * params_.diameter / 4.0;
  ba_ = params_.internal_damping;
  if (params_.internal_damping_ratio > 0.0) {
    ba_ = params_.internal_damping_ratio * 2.0 * l0_ *
          std::sqrt(params_.axial_stiffness * params_.mass_per_length);
  }
  state_.positions.resize(n + 1);
  state_.velocities.assign(n + 1, Vector3d::Zero());
  const double reach = params_.length + params_.spring_length;
  for (int i = 0; i <= n; ++i) {
    state_.positions[i] = params_.anchor + Vector3d::UnitX() * (reach * i / n);
  }
}

double Line::wet_weight_per_length() const {
  return (params_.mass_per_length - environment_.water_density * area_) * environment_.gravity;
}

Vector3d Line::tangent(const std::vector<Vector3d>& r, int i) const {
  const int n = params_.segments;
  Vector3d e = i == 0 ? r[1] - r[0] : i == n ? r[n] - r[n - 1] : r[i + 1] - r[i - 1];
  const double len = e.norm();
  return len > 0.0 ? Vector3d(e / len) : Vector3d::UnitZ();
}

void Line::node_mass(const std::vector<Vector3d>& r, int i, Matrix3d& m) const {
  const int n = params_.segments;
  const double ln = (i == 0 || i == n) ? 0.5 * l0_ : l0_;
  const Vector3d q = tangent(r, i);
  const double added = environment_.water_density * area_ * ln;
  // w l I + added (Can (I - q q^T) + Cat q q^T)
  m.setZero();
  add_scaled_outer(m, added * (params_.added_mass_tangential - params_.added_mass_normal), q,
                   params_.mass_per_length * ln + added * params_.added_mass_normal);
}

inline bool Line::carries_tension(const std::vector<Vector3d>& r, const std::vector<Vector3d>& v,
                                  int j) const {
  const Vector3d e = r[j + 1] - r[j];
  const double len2 = e.squaredNorm();
  if (ba_ == 0.0 || len2 <= 0.0) return len2 > l0_ * l0_;
  // s l0 len = EA (len - l0) len + BA e . (v_{j+1} - v_j): the sign of s without a division.
  const double len = std::sqrt(len2);
  return params_.axial_stiffness * (len - l0_) * len + ba_ * e.dot(v[j + 1] - v[j]) > 0.0;
}

void Line::assemble(const std::vector<Vector3d>& r, const std::vector<Vector3d>& v,
                    const Vector3d& fair_r, const Vector3d& fair_v, double t, bool dynamic,
                    std::vector<Vector3d>& force, Blocks* jac, bool allow_compression) const {
  (void)fair_v;
  const int n = params_.segments;
  const double ea = params_.axial_stiffness;
  const double rho = environment_.water_density;
  const double d = params_.diameter;
  force.assign(n + 1, Vector3d::Zero());
  if (jac) jac->reset(n);

  // Segments: the Kelvin-Voigt axial force s = EA (l - l0) / l0 + BA (dl/dt) / l0, carried
  // only as tension, T = max(0, s) (docs/mooring.md, "The slack law"). The law is applied to
  // the total, slack or taut: T is continuous in (l, dl/dt), so the implicit step's residual
  // is too. (Damping only while l > l0 made T jump by BA (dl/dt) / l0 at l = l0, and the
  // step's equations then had no root when a damped segment went taut or slack.) Where every
  // segment is taut this is the law as before, to the bit. allow_compression continues the
  // elastic law into compression: the smooth problem the static solve starts with.
  for (int j = 0; j < n; ++j) {
    const Vector3d e = r[j + 1] - r[j];
    const double len = e.norm();
    const bool damped = dynamic && ba_ > 0.0;
    if (len <= 0.0 || (len <= l0_ && !allow_compression && !damped)) {
      // Static solve: a slack segment keeps its axial stiffness in the Jacobian (its force
      // stays zero), so that Newton aims it back at l0 instead of leaving it free.
      if (jac && !dynamic && len > 0.0) jac->seg_k[j] = (ea / l0_) * outer(e / len);
      continue;
    }
    const Vector3d q = e / len;
    double tension = ea * (len - l0_) / l0_;
    double rate = 0.0;
    if (damped) {
      rate = q.dot(v[j + 1] - v[j]);
      tension += ba_ * rate / l0_;
    }
    if (tension <= 0.0 && !allow_compression) continue;
    force[j] += tension * q;
    force[j + 1] -= tension * q;
    if (jac) {
      // (EA / l0) q q^T + (T / l) (I - q q^T), written as (T / l) I + (EA / l0 - T / l) q q^T.
      // A compressed segment's negative geometric stiffness is left out: it would make the
      // Jacobian indefinite, and an inexact Jacobian only slows Newton.
      const double geometric = std::max(tension, 0.0) / len;
      add_scaled_outer(jac->seg_k[j], ea / l0_ - geometric, q, geometric);
      if (dynamic) add_scaled_outer(jac->seg_c[j], ba_ / l0_, q, 0.0);
    }
  }

  // Series spring between the rope end (node N) and the body's fairlead point.
  if (has_spring()) {
    const double ks = params_.spring_stiffness;
    const Vector3d e = fair_r - r[n];
    if (params_.spring_length == 0.0) {
      force[n] += ks * e;
      if (jac) jac->node_k[n] -= ks * Matrix3d::Identity();
    } else {
      const double len = e.norm();
      if (len > params_.spring_length) {
        const Vector3d q = e / len;
        const double tension = ks * (len - params_.spring_length);
        force[n] += tension * q;
        if (jac) {
          const Matrix3d qq = outer(q);
          jac->node_k[n] -= ks * qq + (tension / len) * (Matrix3d::Identity() - qq);
        }
      }
    }
  }

  const double wet = wet_weight_per_length();
  const bool has_bed = std::isfinite(params_.seabed.depth);
  const double bed_z = -params_.seabed.depth;
  const auto& water = environment_.water;
  for (int i = 0; i <= n; ++i) {
    const double ln = (i == 0 || i == n) ? 0.5 * l0_ : l0_;
    // Weight in water (w - rho A) g per unit length, lumped on the node.
    force[i].z() -= wet * ln;
    // Seabed: vertical spring-damper on the contact area d l (MoorDyn's kBot, cBot). The
    // damping acts on a node that was on the bed at the start of the step (docs/mooring.md,
    // "The seabed"): so the force is continuous in the step's unknowns (damping switched on
    // at the touchdown point itself made it jump by c_b d l |v_z|, and the implicit step then
    // had no root). The spring acts at the iterate.
    if (has_bed && r[i].z() < bed_z) {
      const double area = d * ln;
      force[i].z() += area * params_.seabed.stiffness * (bed_z - r[i].z());
      if (jac) jac->node_k[i](2, 2) -= area * params_.seabed.stiffness;
    }
    if (has_bed && dynamic && state_.positions[i].z() < bed_z) {
      const double area = d * ln;
      force[i].z() -= area * params_.seabed.damping * v[i].z();
      if (jac) jac->node_c[i](2, 2) -= area * params_.seabed.damping;
    }
    if (!dynamic || rho == 0.0) continue;
    // Morison loads on the relative velocity, split normal / tangential to the line.
    const Vector3d q = tangent(r, i);
    const Vector3d u = water.velocity ? water.velocity(r[i], t) : Vector3d::Zero();
    const Vector3d vr = u - v[i];
    const Vector3d vt = q.dot(vr) * q;
    const Vector3d vn = vr - vt;
    const double cn = 0.5 * rho * params_.drag_normal * d * ln;
    const double ct = 0.5 * rho * params_.drag_tangential * std::numbers::pi * d * ln;
    const double vn_norm = vn.norm();
    const double vt_norm = vt.norm();
    force[i] += cn * vn_norm * vn + ct * vt_norm * vt;
    if (jac) {
      // d(|x| x)/dx = |x| I + x x^T / |x|, with x = P vr and d vr / d v = -I: for the normal
      // part |vn| (I - q q^T) + vn vn^T / |vn|, for the tangential part (vt = (q . vr) q)
      // 2 |vt| q q^T.
      Matrix3d& c = jac->node_c[i];
      add_scaled_outer(c, cn * vn_norm - 2.0 * ct * vt_norm, q, -cn * vn_norm);
      if (vn_norm > 0.0) add_scaled_outer(c, -cn / vn_norm, vn, 0.0);
    }
    if (water.acceleration) {
      // Fluid inertia (Froude-Krylov plus added mass) on the flow acceleration.
      const Vector3d a = water.acceleration(r[i], t);
      const Vector3d at = q.dot(a) * q;
      force[i] += rho * area_ * ln *
                  ((1.0 + params_.added_mass_normal) * (a - at) +
                   (1.0 + params_.added_mass_tangential) * at);
    }
  }
}

std::optional<std::string> span_error(const LineParams& p, const Vector3d& fair) {
  const Vector3d chord = fair - p.anchor;
  const double span = chord.norm();
  const double horizontal = std::hypot(chord.x(), chord.y());
  const double reach = p.length + p.spring_length;
  auto describe = [&](std::ostringstream& msg) {
    msg << "length = " << p.length << " m is far too ";
  };
  std::ostringstream msg;
  // Far too short: the line would have to double its unstretched reach.
  constexpr double kMaxReachRatio = 2.0;
  if (span > kMaxReachRatio * reach) {
    describe(msg);
    msg << "short for its span: the anchor is " << span << " m from the fairlead, more than "
        << kMaxReachRatio << " times the line's unstretched reach of " << reach << " m (rope "
        << p.length << " m + spring_length " << p.spring_length << " m)";
    return msg.str();
  }
  // Far too long: longer than the L-shaped path anchor - bed - along the bed - fairlead.
  if (std::isfinite(p.seabed.depth)) {
    const double bed = -p.seabed.depth;
    const double path = (p.anchor.z() - bed) + horizontal + std::max(fair.z() - bed, 0.0);
    if (reach >= path) {
      describe(msg);
      msg << "long for its span: the anchor is " << span << " m from the fairlead (" << horizontal
          << " m horizontally, the fairlead " << fair.z() - bed
          << " m above the bed), and a line of " << reach << " m (rope " << p.length
          << " m + spring_length " << p.spring_length << " m) reaches at least the " << path
          << " m down to the bed, along it and up to the fairlead: it cannot lift off the "
             "bed and would lie in a heap, which has no unique static shape";
      return msg.str();
    }
  }
  return std::nullopt;
}

StaticSummary Line::solve_static(const Vector3d& fair) {
  if (!finite3(fair)) throw std::invalid_argument("mooring line: fairlead position must be finite");
  if (auto why = span_error(params_, fair)) {
    StaticSummary refused;
    refused.refused = true;
    refused.message = *why;
    return refused;
  }
  const int n = params_.segments;
  const double ea = params_.axial_stiffness;
  const double ks = params_.spring_stiffness;
  const Vector3d& anchor = params_.anchor;
  std::vector<Vector3d> r(n + 1);

  // Starting shape. Taut chord: straight, stretched by the series tension. Slack: the
  // analytic catenary of the rope to the spring's unstretched end, where it exists.
  const Vector3d chord = fair - anchor;
  const double dist = chord.norm();
  const Vector3d u = dist > 0.0 ? Vector3d(chord / dist) : Vector3d::UnitZ();
  const double slack_reach = params_.length + (has_spring() ? params_.spring_length : 0.0);
  bool shaped = false;
  if (dist > slack_reach) {
    const double compliance = params_.length / ea + (has_spring() ? 1.0 / ks : 0.0);
    const double tension = (dist - slack_reach) / compliance;
    const double stretch = 1.0 + tension / ea;
    for (int i = 0; i <= n; ++i) r[i] = anchor + u * (l0_ * i * stretch);
    shaped = true;
  } else {
    const Vector3d end = fair - u * (has_spring() ? params_.spring_length : 0.0);
    const Vector3d span = end - anchor;
    const double horizontal = std::hypot(span.x(), span.y());
    const double wet = wet_weight_per_length();
    if (horizontal > 1e-6 * params_.length && wet > 0.0) {
      CatenaryProblem prob;
      prob.horizontal_span = horizontal;
      prob.vertical_span = span.z();
      prob.length = params_.length;
      prob.weight_per_length = wet;
      prob.axial_stiffness = ea;
      prob.seabed = std::isfinite(params_.seabed.depth) &&
                    anchor.z() <= -params_.seabed.depth + 1e-6 * params_.length && span.z() >= 0.0;
      if (prob.seabed || span.z() >= -params_.length) {
        try {
          const CatenarySolution sol = solve_catenary(prob);
          if (sol.converged) {
            const Vector3d hdir(span.x() / horizontal, span.y() / horizontal, 0.0);
            for (int i = 0; i <= n; ++i) {
              const Eigen::Vector2d p = catenary_point(prob, sol, l0_ * i);
              r[i] = anchor + hdir * p.x() + Vector3d::UnitZ() * p.y();
            }
            shaped = true;
          }
        } catch (const std::invalid_argument&) {
        }
      }
    }
    if (!shaped) {
      for (int i = 0; i <= n; ++i) r[i] = anchor + (end - anchor) * (static_cast<double>(i) / n);
    }
  }
  r[0] = anchor;
  if (!has_spring()) r[n] = fair;

  const int first = first_free();
  const int last = last_free();
  const int count = last - first + 1;
  std::vector<Vector3d> zero_v(n + 1, Vector3d::Zero());
  std::vector<Vector3d> force;
  Blocks jac;
  std::vector<Matrix3d> diag(count);
  std::vector<Matrix3d> off(std::max(count - 1, 0));
  std::vector<Vector3d> rhs(count);

  // Largest node force (the convergence test) and the 2-norm of the node forces (the merit
  // function of the step acceptance: for a positive-definite stiffness a short enough step
  // always lowers it, which the largest component need not do).
  auto residual_norm = [&](const std::vector<Vector3d>& f) {
    double worst = 0.0;
    for (int i = first; i <= last; ++i) worst = std::max(worst, f[i].lpNorm<Eigen::Infinity>());
    return worst;
  };
  auto merit = [&](const std::vector<Vector3d>& f) {
    double sum = 0.0;
    for (int i = first; i <= last; ++i) sum += f[i].squaredNorm();
    return std::sqrt(sum);
  };
  auto force_scale = [&](const std::vector<Vector3d>& pos) {
    double tmax = 0.0;
    for (int j = 0; j < n; ++j)
      tmax = std::max(tmax, ea * std::max((pos[j + 1] - pos[j]).norm() - l0_, 0.0) / l0_);
    return std::abs(wet_weight_per_length()) * params_.length + tmax + 1e-12;
  };

  // Pseudo-transient continuation: Newton on F(r) = 0 with a pseudo-mass term mu m I added
  // to the stiffness, mu shrinking while the residual falls and growing after a rejected
  // step. It regularises slack segments (no stiffness) and far-off starting shapes.
  // Two passes: first with the elastic law continued into compression, a smooth problem on
  // which Newton converges quadratically, then with the true no-compression law from there.
  // The first pass matters for a stiff rope at low tension, whose stretch (here 1e-7 m per
  // segment) is far below the error of any starting shape: from the catenary guess, whose
  // chords are all shorter than l0, every segment would start slack and no step could
  // lower the residual. Where every segment ends taut the passes agree and the second
  // returns at once.
  const double node_mass_value = params_.mass_per_length * l0_;
  const double k_seg = ea / l0_;
  const double mu_floor = 1e-14 * k_seg / node_mass_value;
  const double max_move = 0.25 * params_.length;

  // Round-off floor of the node forces: a position known to a few ulps, times the segment
  // stiffness. For a stiff rope at low tension it lies above static_tolerance * scale.
  const double extent = anchor.norm() + fair.norm() + params_.length;
  const double round_off = 64.0 * std::numeric_limits<double>::epsilon() * k_seg * extent;
  StaticSummary summary;
  double res = 0.0;
  for (const bool bilateral : {true, false}) {
    double mu = 1e-6 * k_seg / node_mass_value;
    assemble(r, zero_v, fair, Vector3d::Zero(), state_.time, false, force, &jac, bilateral);
    res = residual_norm(force);
    double res2 = merit(force);
    // The first pass only has to bring every segment out of compression; from there the two
    // laws are the same and the second pass carries on. It is capped, in case the answer
    // itself has slack segments.
    const int budget =
        summary.iterations + (bilateral ? std::min(200, options_.max_static_iterations)
                                        : options_.max_static_iterations);
    while (summary.iterations < budget) {
      if (bilateral) {
        bool all_taut = true;
        for (int j = 0; j < n && all_taut; ++j) all_taut = (r[j + 1] - r[j]).norm() > l0_;
        if (all_taut) break;
      }
      ++summary.iterations;
      if (res <= std::max(options_.static_tolerance * force_scale(r), round_off)) {
        summary.converged = !bilateral;
        break;
      }
      for (int k = 0; k < count; ++k) {
        const int i = first + k;
        Matrix3d dk = jac.seg_k[i - 1] - jac.node_k[i];
        if (i < n) dk += jac.seg_k[i];
        diag[k] = dk + mu * node_mass_value * Matrix3d::Identity();
        if (k + 1 < count) off[k] = -jac.seg_k[i];
        rhs[k] = force[i];
      }
      solve_block_tridiagonal(diag, off, rhs);
      double biggest = 0.0;
      for (const auto& dr : rhs) biggest = std::max(biggest, dr.norm());
      const double scale = biggest > max_move ? max_move / biggest : 1.0;
      std::vector<Vector3d> trial = r;
      for (int k = 0; k < count; ++k) trial[first + k] += scale * rhs[k];
      std::vector<Vector3d> trial_force;
      Blocks trial_jac;
      assemble(trial, zero_v, fair, Vector3d::Zero(), state_.time, false, trial_force, &trial_jac,
               bilateral);
      const double trial_res2 = merit(trial_force);
      if (std::isfinite(trial_res2) && trial_res2 < res2) {
        r = std::move(trial);
        force = std::move(trial_force);
        jac = std::move(trial_jac);
        mu = std::max(mu * std::max(trial_res2 / res2, 1e-3), mu_floor);
        res2 = trial_res2;
        res = residual_norm(force);
      } else {
        mu *= 10.0;
        if (mu > 1e30) break;
      }
    }
  }
  summary.residual = res;
  if (!summary.converged) {
    std::ostringstream msg;
    msg << "static equilibrium did not converge: largest node force residual " << res << " N after "
        << summary.iterations << " iterations";
    summary.message = msg.str();
  }
  state_.positions = std::move(r);
  state_.velocities.assign(n + 1, Vector3d::Zero());
  last_inputs_ = LineInputs{fair, Vector3d::Zero()};
  state_.previous_positions.clear();
  state_.previous_velocities.clear();
  state_.previous_step = 0.0;
  return summary;
}

LineOutputs Line::step(const LineInputs& inputs, double dt) {
  if (!(std::isfinite(dt) && dt > 0.0))
    throw std::invalid_argument(bad("mooring line step dt", dt, "finite and > 0 [s]"));
  if (!finite3(inputs.fairlead_position) || !finite3(inputs.fairlead_velocity))
    throw std::invalid_argument("mooring line step: fairlead position and velocity must be finite");
  last_newton_iterations_ = 0;
  last_substeps_ = 1;
  const LineInputs start = last_inputs_;
  if (!advance(inputs, dt)) {
    // Fallback for violent events (a slack rope jerked taut without a spring): split the
    // step into 2, 4, ... 64 sub-steps with the fairlead interpolated linearly between the
    // start and the end of the step. The state is only written by a converged sub-step.
    const LineState saved = state_;
    bool ok = false;
    for (int level = 1; level <= 6 && !ok; ++level) {
      const int parts = 1 << level;
      state_ = saved;
      ok = true;
      for (int k = 1; k <= parts && ok; ++k) {
        const double f = static_cast<double>(k) / parts;
        LineInputs in;
        in.fairlead_position = (1.0 - f) * start.fairlead_position + f * inputs.fairlead_position;
        in.fairlead_velocity = (1.0 - f) * start.fairlead_velocity + f * inputs.fairlead_velocity;
        ok = advance(in, dt / parts);
      }
      last_substeps_ = parts;
    }
    if (!ok) {
      state_ = saved;
      std::ostringstream msg;
      const Scratch::Failure& f = scratch_->failure;
      msg << "mooring line: implicit step from t = " << state_.time << " s with dt = " << dt
          << " s did not converge, even in 64 sub-steps of " << options_.max_newton_iterations
          << " Newton iterations; the last sub-step (from t = " << f.time << " s, dt = " << f.dt
          << " s) left a residual of " << f.residual << " N at node " << f.node << " of "
          << params_.segments << ", segment " << f.segment << " (nodes " << f.segment << "-"
          << f.segment + 1 << ") at strain " << f.strain << ", strain rate " << f.strain_rate
          << " 1/s, tension " << f.tension << " N; fairlead at ("
          << inputs.fairlead_position.transpose() << ") m moving at ("
          << inputs.fairlead_velocity.transpose() << ") m/s";
      throw std::runtime_error(msg.str());
    }
  }
  last_inputs_ = inputs;
  return outputs(inputs);
}

bool Line::advance(const LineInputs& inputs, double dt) {
  const int n = params_.segments;
  const int first = first_free();
  const int last = last_free();
  const int count = last - first + 1;
  const auto& r_n = state_.positions;
  const auto& v_n = state_.velocities;
  Scratch& sc = *scratch_;
  sc.resize(n, count);

  // The update r = r_hat + beta v, v = v_hat + beta a:
  //  backward Euler: beta = dt, r_hat = r^n, v_hat = v^n;
  //  BDF2 (constant step): beta = 2/3 dt, r_hat = 4/3 r^n - 1/3 r^{n-1}, likewise v_hat.
  // Both are A-stable: no step limit from the rope. (An explicit scheme would need
  // dt < 2 / omega_max with omega_max = 2 sqrt(k_seg / m_node), k_seg = EA / l0: about
  // 4e-5 s for 2 mm Dyneema in 20 segments.)
  const bool bdf2 = options_.integrator == LineIntegrator::kBdf2 && state_.previous_step > 0.0 &&
                    std::abs(state_.previous_step - dt) <= 1e-9 * dt &&
                    state_.previous_positions.size() == r_n.size();
  const double beta = bdf2 ? 2.0 * dt / 3.0 : dt;
  for (int i = 0; i <= n; ++i) {
    if (bdf2) {
      sc.r_hat[i] = (4.0 * r_n[i] - state_.previous_positions[i]) / 3.0;
      sc.v_hat[i] = (4.0 * v_n[i] - state_.previous_velocities[i]) / 3.0;
    } else {
      sc.r_hat[i] = r_n[i];
      sc.v_hat[i] = v_n[i];
    }
  }

  // Mass matrices (with added mass) at the start of the step: the line's orientation
  // changes little in one step.
  for (int i = first; i <= last; ++i) node_mass(r_n, i, sc.mass[i]);

  auto& r = sc.r;
  auto& v = sc.v;
  for (int i = 0; i <= n; ++i) {
    r[i] = r_n[i] + dt * v_n[i];
    v[i] = v_n[i];
  }
  r[0] = params_.anchor;
  v[0].setZero();
  if (!has_spring()) {
    r[n] = inputs.fairlead_position;
    v[n] = inputs.fairlead_velocity;
  }

  const double t_new = state_.time + dt;
  const double inv_beta = 1.0 / beta;
  const bool has_bed = std::isfinite(params_.seabed.depth);
  const double bed_z = -params_.seabed.depth;
  // The block-tridiagonal factors of the step's Jacobian at the current iterate (used by the
  // Newton iteration and by the rare path that retakes a crossing step).
  auto build_factors = [&] {
    for (int k = 0; k < count; ++k) {
      const int i = first + k;
      Matrix3d dk = sc.jac.seg_k[i - 1] - sc.jac.node_k[i] +
                    (sc.jac.seg_c[i - 1] - sc.jac.node_c[i]) * inv_beta;
      if (i < n) dk += sc.jac.seg_k[i] + sc.jac.seg_c[i] * inv_beta;
      sc.diag[k] = dk + sc.mass[i] * (inv_beta * inv_beta);
      if (k + 1 < count) sc.off[k] = -(sc.jac.seg_k[i] + sc.jac.seg_c[i] * inv_beta);
    }
    factor_block_tridiagonal(sc.diag, sc.off, sc.lower);
  };

  // The residual -G = F - M a at the iterate r (forces from assemble in sc.force).
  auto residual = [&](std::vector<Vector3d>& out) {
    for (int k = 0; k < count; ++k) {
      const int i = first + k;
      out[k] = sc.force[i] - sc.mass[i] * ((v[i] - sc.v_hat[i]) * inv_beta);
    }
  };
  // The full Newton step d (in sc.rhs) from r as a trial: its iterate, and whether it
  // changes which segments carry tension (sc.taut_try against sc.taut_now) or which nodes
  // touch the bed.
  auto full_trial = [&] {
    for (int k = 0; k < count; ++k) {
      const int i = first + k;
      sc.r_try[i] = r[i] + sc.rhs[k];
      sc.v_try[i] = (sc.r_try[i] - sc.r_hat[i]) * inv_beta;
    }
    bool switched = false;
    for (int j = 0; j < n; ++j) {
      sc.taut_try[j] = carries_tension(sc.r_try, sc.v_try, j);
      switched = switched || sc.taut_try[j] != sc.taut_now[j];
    }
    for (int i = first; has_bed && !switched && i <= last; ++i)
      switched = (sc.r_try[i].z() < bed_z) != (r[i].z() < bed_z);
    return switched;
  };
  // A step d from the iterate r that crossed l = l0 or the bed, vetted (the rare path).
  // Active-set prediction first (as primal-dual active-set methods do; only with factors
  // built at r): a segment slack at r that the step puts in tension is given its taut
  // branch, the linearisation of EA strain + BA (dl/dt) / l0 about r (its stiffness in the
  // Jacobian, its negative force in the right-hand side), and the step is solved again,
  // until the set stops growing; without it a slack chain jerked taut gains one taut
  // segment per iteration. Then the globalisation: the step is accepted if it lowers the
  // step's incremental energy Pi (Armijo), else halved until it does (line_search).
  // Returns the fraction of d (left in sc.rhs) to take.
  constexpr int kMaxPredictions = 4;
  auto vet_step = [&](bool predict) {
    for (int i = first; i <= last; ++i) v[i] = (r[i] - sc.r_hat[i]) * inv_beta;
    for (int j = 0; j < n; ++j) sc.taut_now[j] = carries_tension(r, v, j);
    assemble(r, v, inputs.fairlead_position, inputs.fairlead_velocity, t_new, true, sc.force,
             nullptr);
    residual(sc.residual);
    for (int i = first; i <= last; ++i) sc.r_tilde[i] = sc.r_hat[i] + beta * sc.v_hat[i];
    sc.r_try = r;
    sc.v_try = v;
    bool switched = full_trial();
    if (predict && switched) {
      sc.branch = sc.residual;
      sc.keep_stiff = sc.taut_now;  // the segments stiff in the factors built at r
    }
    for (int pass = 0; predict && switched && pass < kMaxPredictions; ++pass) {
      bool grew = false;
      for (int j = 0; j < n; ++j) {
        if (sc.keep_stiff[j] || !sc.taut_try[j]) continue;
        const Vector3d e = r[j + 1] - r[j];
        const double len = e.norm();
        if (!(len > 0.0)) continue;
        const Vector3d q = e / len;
        const Matrix3d qq = outer(q);
        sc.jac.seg_k[j] = (params_.axial_stiffness / l0_) * qq;
        sc.jac.seg_c[j] = (ba_ / l0_) * qq;
        sc.keep_stiff[j] = 1;
        const double s_j =
            params_.axial_stiffness * (len - l0_) / l0_ + ba_ * q.dot(v[j + 1] - v[j]) / l0_;
        if (j + 1 >= first && j + 1 <= last) sc.branch[j + 1 - first] -= s_j * q;
        if (j >= first && j <= last) sc.branch[j - first] += s_j * q;
        grew = true;
      }
      if (!grew) break;
      build_factors();
      sc.rhs = sc.branch;
      substitute_block_tridiagonal(sc.diag, sc.off, sc.lower, sc.rhs);
      switched = full_trial();
    }
    return switched ? line_search(inputs, t_new, beta) : 1.0;
  };

  bool converged = false;
  int it = 0;
  double previous_update = 0.0;
  bool refresh = true;    // build and factor the Jacobian in this iteration
  bool unvetted = false;  // the last step d (still in sc.rhs) was taken whole, untried
  bool fresh = false;     // the factors of that step were built at its base
  for (it = 1; it <= options_.max_newton_iterations; ++it) {
    // Did the last step, taken whole (unvetted), move a segment across l = l0 or a node
    // across the bed? Then it is taken again from its base, with the active-set prediction
    // and the line search (vet_step). A step that crosses nothing, the taut line's every
    // step, costs only these comparisons.
    bool crossed = false;
    for (int k = 0; k < count; ++k) {
      const int i = first + k;
      v[i] = (r[i] - sc.r_hat[i]) * inv_beta;
      if (has_bed && unvetted) {
        const double z = r[i].z();
        crossed = crossed || (z < bed_z) != (z - sc.rhs[k].z() < bed_z);
      }
    }
    // Rebuild the factors when a segment changed between taut and slack since they were
    // built (the Jacobian jumps by EA / l0 there: semi-smooth Newton).
    std::swap(sc.taut_now, sc.taut_base);  // the last iterate's set, for the check
    for (int j = 0; j < n; ++j) {
      const char taut = (r[j + 1] - r[j]).squaredNorm() > l0_ * l0_;
      if (taut != sc.taut[j]) refresh = true;
      crossed = crossed || taut != sc.taut_base[j];
      sc.taut_now[j] = taut;
    }
    if (unvetted) {
      unvetted = false;
      if (crossed) {
        for (int k = 0; k < count; ++k) r[first + k] -= sc.rhs[k];
        const double alpha = vet_step(fresh);
        for (int k = 0; k < count; ++k) r[first + k] += alpha * sc.rhs[k];
        refresh = true;
        previous_update = 0.0;                 // no contraction estimate across a vetted step
        std::swap(sc.taut_now, sc.taut_base);  // (taut_now is recomputed next iteration)
        --it;                                  // the redone step counts once
        continue;
      }
    }
    assemble(r, v, inputs.fairlead_position, inputs.fairlead_velocity, t_new, true, sc.force,
             refresh ? &sc.jac : nullptr);
    // Residual G = M a - F with a = (v - v_hat) / beta; Jacobian dG/dr =
    // M / beta^2 - dF/dr - dF/dv / beta (block tridiagonal: segments couple neighbours).
    // Modified Newton: the Jacobian is factored at the first iteration and its factors
    // reused for the second, since it barely changes over the step's sub-millimetre
    // updates; it is rebuilt when a segment switches between taut and slack, and at every
    // iteration from the third on (full Newton, for the rare hard steps).
    for (int k = 0; k < count; ++k) {
      const int i = first + k;
      sc.rhs[k] = sc.force[i] - sc.mass[i] * ((v[i] - sc.v_hat[i]) * inv_beta);
    }
    fresh = refresh;
    if (refresh) {
      build_factors();
      sc.taut = sc.taut_now;
      refresh = false;
    }
    substitute_block_tridiagonal(sc.diag, sc.off, sc.lower, sc.rhs);
    double update = 0.0;
    for (int k = 0; k < count; ++k) {
      r[first + k] += sc.rhs[k];
      update = std::max(update, sc.rhs[k].lpNorm<Eigen::Infinity>());
    }
    if (!std::isfinite(update)) break;
    // Stop when the update, or the error left after it, is below the tolerance. The error
    // left is estimated from the contraction of two successive updates,
    // e ~ q / (1 - q) |dr| with q = |dr_k| / |dr_{k-1}|, which saves the iteration that
    // would only confirm convergence.
    if (update <= options_.newton_tolerance) {
      converged = true;
      break;
    }
    if (it > 1 && previous_update > 0.0) {
      const double q = update / previous_update;
      if (q < 0.5 && q / (1.0 - q) * update <= options_.newton_tolerance) {
        converged = true;
        break;
      }
    }
    if (it > 1) refresh = true;  // a third iteration: full Newton from here
    previous_update = update;
    unvetted = true;
  }
  last_newton_iterations_ += std::min(it, options_.max_newton_iterations);
  if (!converged) {
    // Where it failed, for the error message: the node with the largest residual and the
    // segment beside it that is closest to the slack-taut switch.
    for (int i = first; i <= last; ++i) v[i] = (r[i] - sc.r_hat[i]) * inv_beta;
    assemble(r, v, inputs.fairlead_position, inputs.fairlead_velocity, t_new, true, sc.force,
             nullptr);
    residual(sc.residual);
    Scratch::Failure& f = sc.failure;
    f = Scratch::Failure{};
    f.time = state_.time;
    f.dt = dt;
    for (int k = 0; k < count; ++k) {
      const double g = sc.residual[k].norm();
      if (!(g <= f.residual)) {
        f.residual = g;
        f.node = first + k;
      }
    }
    int j = std::min(f.node, n - 1);
    if (f.node > 0 && f.node < n) {
      const double s0 = std::abs((r[f.node] - r[f.node - 1]).norm() / l0_ - 1.0);
      const double s1 = std::abs((r[f.node + 1] - r[f.node]).norm() / l0_ - 1.0);
      if (s0 < s1) j = f.node - 1;
    }
    for (int i = first; i <= last; ++i) v[i] = (r[i] - sc.r_hat[i]) * inv_beta;
    const Vector3d e = r[j + 1] - r[j];
    const double len = e.norm();
    f.segment = j;
    f.strain = len / l0_ - 1.0;
    f.strain_rate = len > 0.0 ? (e / len).dot(v[j + 1] - v[j]) / l0_ : 0.0;
    f.tension = std::max(0.0, params_.axial_stiffness * f.strain + ba_ * f.strain_rate);
    return false;
  }
  for (int i = first; i <= last; ++i) v[i] = (r[i] - sc.r_hat[i]) * inv_beta;

  // Rotate the history without reallocating: previous <- current <- new.
  std::swap(state_.previous_positions, state_.positions);
  std::swap(state_.previous_velocities, state_.velocities);
  std::swap(state_.positions, r);
  std::swap(state_.velocities, v);
  state_.previous_step = dt;
  state_.time = t_new;
  return true;
}

void Line::freeze_energy_terms(const std::vector<Vector3d>& r, const std::vector<Vector3d>& v,
                               double t, double beta) const {
  Scratch& sc = *scratch_;
  const int n = params_.segments;
  // p_i = r_i - beta v_i: r_hat_i for a free node, a constant for a held one, so that
  // v_{j+1} - v_j = (e_j - (p_{j+1} - p_j)) / beta for every segment.
  for (int j = 0; j < n; ++j) {
    const Vector3d e = r[j + 1] - r[j];
    const double len = e.norm();
    const Vector3d dp = (r[j + 1] - beta * v[j + 1]) - (r[j] - beta * v[j]);
    sc.seg_ref[j] = len > 0.0 ? (e / len).dot(dp) : 0.0;
  }
  const auto& water = environment_.water;
  const double rho = environment_.water_density;
  for (int i = first_free(); i <= last_free(); ++i) {
    const double ln = (i == 0 || i == n) ? 0.5 * l0_ : l0_;
    sc.node_q[i] = tangent(r, i);
    sc.node_u[i] = water.velocity ? water.velocity(r[i], t) : Vector3d::Zero();
    sc.node_f[i].setZero();
    if (water.acceleration) {
      const Vector3d a = water.acceleration(r[i], t);
      const Vector3d at = sc.node_q[i].dot(a) * sc.node_q[i];
      sc.node_f[i] = rho * area_ * ln *
                     ((1.0 + params_.added_mass_normal) * (a - at) +
                      (1.0 + params_.added_mass_tangential) * at);
    }
  }
}

double Line::incremental_energy(const std::vector<Vector3d>& r, const std::vector<Vector3d>& v,
                                const Vector3d& fair_r, double beta) const {
  const Scratch& sc = *scratch_;
  const int n = params_.segments;
  const double a = params_.axial_stiffness / l0_;
  const double b = ba_ / (beta * l0_);
  double energy = 0.0;
  for (int j = 0; j < n; ++j) {
    const double len = (r[j + 1] - r[j]).norm();
    const double s = a * (len - l0_) + b * (len - sc.seg_ref[j]);
    if (s > 0.0) energy += 0.5 * s * s / (a + b);
  }
  if (has_spring()) {
    const Vector3d e = fair_r - r[n];
    if (params_.spring_length == 0.0) {
      energy += 0.5 * params_.spring_stiffness * e.squaredNorm();
    } else {
      const double stretch = e.norm() - params_.spring_length;
      if (stretch > 0.0) energy += 0.5 * params_.spring_stiffness * stretch * stretch;
    }
  }
  const double wet = wet_weight_per_length();
  const bool has_bed = std::isfinite(params_.seabed.depth);
  const double bed_z = -params_.seabed.depth;
  const double rho = environment_.water_density;
  const double d = params_.diameter;
  for (int i = first_free(); i <= last_free(); ++i) {
    const double ln = i == n ? 0.5 * l0_ : l0_;
    const Vector3d dr = r[i] - sc.r_tilde[i];
    energy += 0.5 * dr.dot(sc.mass[i] * dr) / (beta * beta);
    energy += wet * ln * r[i].z();
    if (has_bed && r[i].z() < bed_z) {
      const double pen = bed_z - r[i].z();
      energy += 0.5 * d * ln * params_.seabed.stiffness * pen * pen;
    }
    if (has_bed && state_.positions[i].z() < bed_z)
      energy += 0.5 * d * ln * beta * params_.seabed.damping * v[i].z() * v[i].z();
    energy -= sc.node_f[i].dot(r[i]);
    if (rho == 0.0) continue;
    // Drag: the potential beta / 3 (cn |w_n|^3 + ct |w_t|^3) of w = v - u, tangent frozen.
    const Vector3d& q = sc.node_q[i];
    const Vector3d w = v[i] - sc.node_u[i];
    const Vector3d wt = q.dot(w) * q;
    const double cn = 0.5 * rho * params_.drag_normal * d * ln;
    const double ct = 0.5 * rho * params_.drag_tangential * std::numbers::pi * d * ln;
    energy += beta / 3.0 * (cn * std::pow((w - wt).norm(), 3) + ct * std::pow(wt.norm(), 3));
  }
  return energy;
}

double Line::line_search(const LineInputs& inputs, double t, double beta) const {
  Scratch& sc = *scratch_;
  const int first = first_free();
  const int last = last_free();
  const double inv_beta = 1.0 / beta;
  auto trial = [&](double alpha) {
    for (int i = first; i <= last; ++i) {
      sc.r_try[i] = sc.r[i] + alpha * sc.rhs[i - first];
      sc.v_try[i] = (sc.r_try[i] - sc.r_hat[i]) * inv_beta;
    }
  };
  // Slope of Pi along the step: grad Pi = G = -residual.
  double slope = 0.0;
  for (int i = first; i <= last; ++i) slope -= sc.residual[i - first].dot(sc.rhs[i - first]);
  if (!(slope < 0.0)) return 1.0;  // not a descent direction (inexact Jacobian): plain Newton
  freeze_energy_terms(sc.r, sc.v, t, beta);
  const double base = incremental_energy(sc.r, sc.v, inputs.fairlead_position, beta);
  constexpr double kArmijo = 1e-4;
  constexpr int kMaxHalvings = 30;
  double alpha = 1.0;
  for (int h = 0; h <= kMaxHalvings; ++h, alpha *= 0.5) {
    if (h > 0) trial(alpha);
    const double e = incremental_energy(sc.r_try, sc.v_try, inputs.fairlead_position, beta);
    if (std::isfinite(e) && e <= base + kArmijo * alpha * slope) return alpha;
  }
  return 1.0;
}

Vector3d Line::fairlead_force(const LineInputs& inputs) const {
  const int n = params_.segments;
  if (has_spring()) {
    const Vector3d e = inputs.fairlead_position - state_.positions[n];
    if (params_.spring_length == 0.0) return -params_.spring_stiffness * e;
    const double len = e.norm();
    if (len > params_.spring_length) {
      return -params_.spring_stiffness * (len - params_.spring_length) * (e / len);
    }
    return Vector3d::Zero();
  }
  // The fairlead node rides with the body: the body carries everything acting on it.
  Scratch& sc = *scratch_;
  sc.r_out = state_.positions;
  sc.v_out = state_.velocities;
  sc.r_out[n] = inputs.fairlead_position;
  sc.v_out[n] = inputs.fairlead_velocity;
  assemble(sc.r_out, sc.v_out, inputs.fairlead_position, inputs.fairlead_velocity, state_.time,
           true, sc.force_out, nullptr);
  return sc.force_out[n];
}

LineOutputs Line::outputs(const LineInputs& inputs) const {
  LineOutputs out;
  out.node_positions = state_.positions;
  out.fairlead_force = fairlead_force(inputs);
  out.fairlead_tension = out.fairlead_force.norm();
  out.anchor_tension = segment_tension(0);
  return out;
}

double Line::segment_tension(int j) const {
  const auto& r = state_.positions;
  const auto& v = state_.velocities;
  const Vector3d e = r[j + 1] - r[j];
  const double len = e.norm();
  if (len <= 0.0 || (len <= l0_ && ba_ == 0.0)) return 0.0;
  const Vector3d q = e / len;
  const double tension =
      params_.axial_stiffness * (len - l0_) / l0_ + ba_ * q.dot(v[j + 1] - v[j]) / l0_;
  return std::max(tension, 0.0);
}

std::vector<double> Line::segment_tensions() const {
  std::vector<double> t(params_.segments, 0.0);
  for (int j = 0; j < params_.segments; ++j) t[j] = segment_tension(j);
  return t;
}

double Line::mechanical_energy(const Vector3d& fair) const {
  const int n = params_.segments;
  const auto& r = state_.positions;
  const auto& v = state_.velocities;
  double energy = 0.0;
  for (int i = first_free(); i <= last_free(); ++i) {
    Matrix3d m;
    node_mass(r, i, m);
    energy += 0.5 * v[i].dot(m * v[i]);
  }
  for (int j = 0; j < n; ++j) {
    const double stretch = (r[j + 1] - r[j]).norm() - l0_;
    if (stretch > 0.0) energy += 0.5 * params_.axial_stiffness / l0_ * stretch * stretch;
  }
  if (has_spring()) {
    const double len = (fair - r[n]).norm();
    const double stretch = len - params_.spring_length;
    if (stretch > 0.0) energy += 0.5 * params_.spring_stiffness * stretch * stretch;
  }
  const double wet = wet_weight_per_length();
  const bool has_bed = std::isfinite(params_.seabed.depth);
  for (int i = 0; i <= n; ++i) {
    const double ln = (i == 0 || i == n) ? 0.5 * l0_ : l0_;
    energy += wet * ln * r[i].z();
    if (has_bed && r[i].z() < -params_.seabed.depth) {
      const double pen = -params_.seabed.depth - r[i].z();
      energy += 0.5 * params_.diameter * ln * params_.seabed.stiffness * pen * pen;
    }
  }
  return energy;
}

void Line::set_state(LineState state) {
  const size_t nodes = static_cast<size_t>(params_.segments) + 1;
  if (state.positions.size() != nodes || state.velocities.size() != nodes) {
    std::ostringstream msg;
    msg << "mooring line set_state: positions and velocities need " << nodes
        << " nodes (segments + 1); got " << state.positions.size() << " and "
        << state.velocities.size();
    throw std::invalid_argument(msg.str());
  }
  if (!state.previous_positions.empty() &&
      (state.previous_positions.size() != nodes || state.previous_velocities.size() != nodes)) {
    throw std::invalid_argument(
        "mooring line set_state: previous_positions and previous_velocities must be empty or "
        "hold segments + 1 nodes");
  }
  state_ = std::move(state);
}

}  // namespace basintwin::mooring
