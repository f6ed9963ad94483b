#include "engine/hydro/morison.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace basintwin::hydro {

using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {
constexpr double kPi = 3.14159265358979323846;
}

MorisonModel::MorisonModel(MorisonParams params) : params_(std::move(params)) {
  if (!(params_.water_density > 0.0) || !std::isfinite(params_.water_density)) {
    throw std::invalid_argument("hydro.water_density must be finite and > 0 kg/m^3");
  }
  if (!(params_.gravity > 0.0) || !std::isfinite(params_.gravity)) {
    throw std::invalid_argument("hydro.gravity must be finite and > 0 m/s^2");
  }
  for (std::size_t i = 0; i < params_.members.size(); ++i) {
    const MemberParams& m = params_.members[i];
    const std::string what =
        "members[" + std::to_string(i) + "]" + (m.name.empty() ? "" : " (" + m.name + ")");
    if (auto e = validation_error(m, what)) throw std::invalid_argument(*e);
    const Vector3d ab = m.end_b - m.end_a;
    const double length = ab.norm();
    const Vector3d axis = ab / length;
    const int n = std::max(1, static_cast<int>(std::ceil(length / m.strip_length - 1e-9)));
    const double area = 0.25 * kPi * m.diameter * m.diameter;
    Member member;
    member.first = strips_.size();
    member.count = static_cast<std::size_t>(n);
    member.a = m.end_a;
    member.axis = axis;
    member.length = length;
    member.area = area;
    member.second_moment = kPi * std::pow(m.diameter, 4) / 64.0;
    member.diameter = m.diameter;
    member.cp = m.pressure;
    member.strip_half = 0.5 * ab / n;
    member.strip_volume = area * (length / n);
    member.inertia_coefficient = m.pressure + m.added_mass;
    member.drag_factor = 0.5 * params_.water_density * m.drag * m.diameter * (length / n);
    members_.push_back(member);
    for (int j = 0; j < n; ++j) {
      Strip s;
      s.a = m.end_a + ab * (static_cast<double>(j) / n);
      s.b = m.end_a + ab * (static_cast<double>(j + 1) / n);
      s.mid = 0.5 * (s.a + s.b);
      s.axis = axis;
      s.length = length / n;
      s.area = area;
      s.diameter = m.diameter;
      s.cd = m.drag;
      s.ca = m.added_mass;
      s.cp = m.pressure;
      strips_.push_back(s);
    }
    const double r = 0.5 * m.diameter;
    for (int end = 0; end < 2; ++end) {
      if (end == 0 ? !m.cap_a : !m.cap_b) continue;
      Cap c;
      c.center = end == 0 ? m.end_a : m.end_b;
      c.normal = end == 0 ? Vector3d(-axis) : axis;
      c.area = area;
      c.end_volume = 2.0 / 3.0 * kPi * r * r * r;
      c.cd = m.axial_drag;
      c.ca = m.axial_added_mass;
      c.cp = m.pressure;
      caps_.push_back(c);
    }
  }
  for (std::size_t i = 0; i < params_.plates.size(); ++i) {
    const HeavePlateParams& p = params_.plates[i];
    const std::string what =
        "heave_plates[" + std::to_string(i) + "]" + (p.name.empty() ? "" : " (" + p.name + ")");
    if (auto e = validation_error(p, what)) throw std::invalid_argument(*e);
    Plate q;
    q.center = p.center;
    q.normal = p.axis.normalized();
    q.area = 0.25 * kPi * p.diameter * p.diameter;
    q.volume = q.area * p.thickness;
    q.added_mass = p.axial_added_mass * params_.water_density * std::pow(p.diameter, 3) / 3.0;
    q.cd = p.axial_drag;
    plates_.push_back(q);
  }
}

double MorisonModel::wet_fraction(double za, double zb, double eta) {
  if (za < eta && zb < eta) return 1.0;
  if (za >= eta && zb >= eta) return 0.0;
  return za < eta ? (eta - za) / (zb - za) : (eta - zb) / (za - zb);
}

namespace {
// Wet part of a strip from a to b (basin frame) with wet fraction f: its centroid.
Vector3d wet_centroid(const Vector3d& a, const Vector3d& b, double f) {
  if (f >= 1.0) return 0.5 * (a + b);
  const bool a_low = a.z() < b.z();
  const Vector3d& low = a_low ? a : b;
  const Vector3d& high = a_low ? b : a;
  return low + 0.5 * f * (high - low);
}
}  // namespace

std::vector<Vector3d> MorisonModel::sample_points(const body::Pose& pose,
                                                  const FluidSamples* previous) const {
  std::vector<Vector3d> pts;
  pts.reserve(sample_count());
  const bool have_prev = previous != nullptr && previous->points.size() == sample_count();
  for (std::size_t i = 0; i < strips_.size(); ++i) {
    const Vector3d a = pose.to_basin(strips_[i].a);
    const Vector3d b = pose.to_basin(strips_[i].b);
    const double eta = have_prev ? previous->points[i].elevation : 0.0;
    const double f = wet_fraction(a.z(), b.z(), eta);
    pts.push_back(f > 0.0 && f < 1.0 ? wet_centroid(a, b, f) : Vector3d(0.5 * (a + b)));
  }
  for (const Cap& c : caps_) pts.push_back(pose.to_basin(c.center));
  for (const Plate& p : plates_) pts.push_back(pose.to_basin(p.center));
  return pts;
}

FluidSamples MorisonModel::still_water() const {
  FluidSamples s;
  s.points.assign(sample_count(), waves::KinematicsSample{});
  for (auto& p : s.points) p.wet = true;
  return s;
}

void MorisonModel::sample(const waves::WaveKinematics* waves, const body::Pose& pose, double t,
                          FluidSamples& samples, waves::PointTrack* track) const {
  if (waves == nullptr) {
    samples = still_water();
    samples.time = t;
    return;
  }
  const std::vector<Vector3d> pts = sample_points(pose, &samples);
  samples.points.resize(pts.size());
  waves->sample_tracked(pts, t, track, samples.points);
  samples.time = t;
}

HydroLoads MorisonModel::loads(const body::Pose& pose, const body::Twist& twist,
                               const FluidSamples& fluid, const LoadSelection& which) const {
  if (fluid.points.size() != sample_count()) {
    throw std::invalid_argument("hydro loads: " + std::to_string(fluid.points.size()) +
                                " fluid samples given, the model has " +
                                std::to_string(sample_count()) + " sample points");
  }
  const double rho = params_.water_density;
  const double g = params_.gravity;
  const Matrix3d rot = pose.rotation();
  const double z0 = pose.position.z();
  HydroLoads out;
  // Every load is summed about pose.position from its arm r (basin frame, from the origin):
  // the arm is rot times the body-frame point, not the basin point less the position.
  Vector3d f_inertia = Vector3d::Zero(), m_inertia = Vector3d::Zero();
  Vector3d f_drag = Vector3d::Zero(), m_drag = Vector3d::Zero();
  // Buoyancy of the wet strips, rho g V ez at the wet centroids: sum V and sum V r.
  double volume_sum = 0.0;
  Vector3d volume_moment = Vector3d::Zero();
  for (const Member& m : members_) {
    // The member's wetted axis length (each strip wet to its own sampled surface) and whether
    // the surface cuts it, for its waterline terms.
    double wet_length = 0.0;
    bool all_wet = true, all_dry = true;
    const Vector3d e = rot * m.axis;
    const Vector3d half = rot * m.strip_half;  // from a strip's centre to its end b
    const double k_inertia = rho * m.inertia_coefficient;
    const bool drag = which.drag && m.drag_factor > 0.0;
    for (std::size_t i = m.first; i < m.first + m.count; ++i) {
      const Strip& s = strips_[i];
      const waves::KinematicsSample& k = fluid.points[i];
      const Vector3d r_mid = rot * s.mid;
      const double za = z0 + (r_mid.z() - half.z()), zb = z0 + (r_mid.z() + half.z());
      const double f = wet_fraction(za, zb, k.elevation);
      wet_length += s.length * f;
      all_wet = all_wet && f == 1.0;
      all_dry = all_dry && f == 0.0;
      if (f <= 0.0) continue;
      // The wet part's centroid: the strip's centre, or half the wet part up from the low end.
      Vector3d r = r_mid;
      if (f < 1.0) r += (za < zb ? f - 1.0 : 1.0 - f) * half;
      const double volume = m.strip_volume * f;
      if (which.hydrostatic) {
        volume_sum += volume;
        volume_moment += volume * r;
      }
      if (which.fluid_inertia) {
        const Vector3d fi = (k_inertia * volume) * (k.acceleration - k.acceleration.dot(e) * e);
        f_inertia += fi;
        m_inertia += r.cross(fi);
      }
      if (drag) {
        const Vector3d ur = k.velocity - twist.point_velocity(r);
        const Vector3d un = ur - ur.dot(e) * e;
        const Vector3d fd = (m.drag_factor * f * un.norm()) * un;
        f_drag += fd;
        m_drag += r.cross(fd);
      }
    }
    if (!all_wet && !all_dry) add_waterline_terms(m, pose, rot, wet_length, which, out);
  }
  if (which.hydrostatic) {
    const double w = rho * g;
    out.hydrostatic.force.z() += w * volume_sum;
    out.hydrostatic.moment += Vector3d(w * volume_moment.y(), -w * volume_moment.x(), 0.0);
  }
  auto add = [&](body::Wrench& wr, const Vector3d& arm, const Vector3d& f) {
    wr.force += f;
    wr.moment += arm.cross(f);
  };
  for (std::size_t j = 0; j < caps_.size(); ++j) {
    const Cap& cap = caps_[j];
    const waves::KinematicsSample& k = fluid.points[strips_.size() + j];
    const Vector3d r = rot * cap.center;
    if (z0 + r.z() >= k.elevation) continue;
    const Vector3d n = rot * cap.normal;
    if (which.fluid_inertia) {
      // Dynamic pressure pushes on the end inward; axial diffraction inertia on the end volume.
      const Vector3d f = -cap.cp * k.dynamic_pressure * cap.area * n +
                         rho * cap.ca * cap.end_volume * k.acceleration.dot(n) * n;
      f_inertia += f;
      m_inertia += r.cross(f);
    }
    if (which.drag && cap.cd > 0.0) {
      const double ua = (k.velocity - twist.point_velocity(r)).dot(n);
      const Vector3d f = 0.5 * rho * cap.cd * cap.area * std::abs(ua) * ua * n;
      f_drag += f;
      m_drag += r.cross(f);
    }
  }
  for (std::size_t j = 0; j < plates_.size(); ++j) {
    const Plate& q = plates_[j];
    const waves::KinematicsSample& k = fluid.points[strips_.size() + caps_.size() + j];
    const Vector3d r = rot * q.center;
    if (z0 + r.z() >= k.elevation) continue;
    const Vector3d n = rot * q.normal;
    if (which.hydrostatic) add(out.hydrostatic, r, Vector3d(0.0, 0.0, rho * g * q.volume));
    if (which.fluid_inertia) {
      const Vector3d f = (rho * q.volume + q.added_mass) * k.acceleration.dot(n) * n;
      f_inertia += f;
      m_inertia += r.cross(f);
    }
    if (which.drag && q.cd > 0.0) {
      const double ua = (k.velocity - twist.point_velocity(r)).dot(n);
      const Vector3d f = 0.5 * rho * q.cd * q.area * std::abs(ua) * ua * n;
      f_drag += f;
      m_drag += r.cross(f);
    }
  }
  out.fluid_inertia.force += f_inertia;
  out.fluid_inertia.moment += m_inertia;
  out.drag.force += f_drag;
  out.drag.moment += m_drag;
  return out;
}

void MorisonModel::add_waterline_terms(const Member& m, const body::Pose& pose, const Matrix3d& rot,
                                       double wet, const LoadSelection& which,
                                       HydroLoads& out) const {
  if (!which.hydrostatic && !which.fluid_inertia) return;
  const Vector3d e = rot * m.axis;
  const Vector3d ez = Vector3d::UnitZ();
  const double ez_axial = e.dot(ez);
  if (std::abs(ez_axial) <= 1e-6) return;  // a level member has no waterline
  // The waterline is the axis point `wet` (the member's wetted axis length, summed over its
  // strips) up from its low end, and the surface height there is its z: one waterline per
  // member, continuous as the surface moves from strip to strip, even where neighbouring
  // strips sample slightly different elevations.
  const Vector3d e_up = ez_axial > 0.0 ? e : Vector3d(-e);
  // The waterline's arm from pose.position (basin frame) and its height.
  const Vector3d low = rot * (ez_axial > 0.0 ? m.a : Vector3d(m.a + m.length * m.axis));
  const Vector3d waterline = low + wet * e_up;
  const double eta = pose.position.z() + waterline.z();
  const double rho = params_.water_density, g = params_.gravity;
  // The elliptical cut, A / |e.z|, and the tilt alpha of the axis from the vertical. Both
  // formulas hold while the cut stays clear of the member's ends (r tan(alpha) below the wet
  // and the dry length); a member lying almost level in the surface is bounded by its
  // silhouette D L and by that tilt, so that nothing grows without bound as e.z -> 0.
  const double r = 0.5 * m.diameter;
  const double tan_alpha = std::min(std::sqrt(1.0 - ez_axial * ez_axial) / std::abs(ez_axial),
                                    std::max(0.0, std::min(wet, m.length - wet)) / r);
  const double lid_area = std::min(m.area / std::abs(ez_axial), m.diameter * m.length);
  auto add = [&](body::Wrench& w, const Vector3d& f) {
    w.force += f;
    w.moment += waterline.cross(f);
  };
  if (which.hydrostatic) {
    // The still-water pressure on the lid that closes the wetted surface: -rho g eta on
    // A / |e.z|. With the buoyancy of the wet strips this makes the hydrostatic part the
    // pressure -rho g z on the wetted surface (rho g A d for a vertical column, whatever eta).
    add(out.hydrostatic, -rho * g * eta * lid_area * ez);
    // The oblique cut shifts the wetted volume's centroid off the axis by -I tan(alpha) / V
    // toward the low side and along it by I tan^2(alpha) / (2 V) (I = pi D^4 / 64, alpha the
    // tilt of the axis from the vertical), exactly for a plane cut of a cylinder: each
    // surface-piercing member's own waterplane inertia in the restoring moment, and its
    // second-order correction.
    const Vector3d z_perp = ez - ez_axial * e;  // |z_perp| = sin(alpha)
    const double sin_alpha = z_perp.norm();
    if (sin_alpha > 0.0) {
      const Vector3d low_side = -z_perp / sin_alpha;  // normal to the axis, toward the low side
      out.hydrostatic.moment +=
          rho * g * m.second_moment *
          (tan_alpha * low_side.cross(ez) + 0.5 * tan_alpha * tan_alpha * e_up.cross(ez));
    }
  }
  if (which.fluid_inertia) {
    // The wave's dynamic pressure on the wetted surface, along the axis, is that on the exposed
    // ends (the caps) less its value where the axis leaves the water, p_d(eta) = rho g eta (the
    // total pressure is zero at the free surface); closing the surface with the lid adds
    // rho g eta A / |e.z| upward. Together: transverse, and zero for a vertical member.
    add(out.fluid_inertia, m.cp * rho * g * eta * (lid_area * ez - m.area * e_up));
  }
}

body::Matrix6d MorisonModel::added_mass_matrix(const body::Pose& pose,
                                               const Vector3d& about) const {
  const double rho = params_.water_density;
  body::Matrix6d a = body::Matrix6d::Zero();
  for (const Strip& s : strips_) {
    const double f = wet_fraction(pose.to_basin(s.a).z(), pose.to_basin(s.b).z(), 0.0);
    if (f <= 0.0 || s.ca == 0.0) continue;
    // The wet centroid in the body frame (wet_centroid is affine, so map the ends).
    const Vector3d wa = pose.to_basin(s.a), wb = pose.to_basin(s.b);
    const Vector3d c_basin = wet_centroid(wa, wb, f);
    const Vector3d c = pose.attitude.inverse() * (c_basin - pose.position);
    const Matrix3d mt =
        rho * s.ca * s.area * s.length * f * (Matrix3d::Identity() - s.axis * s.axis.transpose());
    a += body::point_mass_matrix(mt, c - about);
  }
  for (const Cap& cap : caps_) {
    if (pose.to_basin(cap.center).z() >= 0.0 || cap.ca == 0.0) continue;
    a += body::point_mass_matrix(
        rho * cap.ca * cap.end_volume * cap.normal * cap.normal.transpose(), cap.center - about);
  }
  for (const Plate& q : plates_) {
    if (pose.to_basin(q.center).z() >= 0.0) continue;
    a += body::point_mass_matrix(q.added_mass * q.normal * q.normal.transpose(), q.center - about);
  }
  return 0.5 * (a + a.transpose());
}

double MorisonModel::displaced_volume(const body::Pose& pose, Vector3d* centroid) const {
  double v = 0.0;
  Vector3d moment = Vector3d::Zero();
  for (const Strip& s : strips_) {
    const Vector3d a = pose.to_basin(s.a), b = pose.to_basin(s.b);
    const double f = wet_fraction(a.z(), b.z(), 0.0);
    if (f <= 0.0) continue;
    const double dv = s.area * s.length * f;
    v += dv;
    moment += dv * wet_centroid(a, b, f);
  }
  for (const Plate& q : plates_) {
    const Vector3d p = pose.to_basin(q.center);
    if (p.z() >= 0.0) continue;
    v += q.volume;
    moment += q.volume * p;
  }
  if (centroid != nullptr) *centroid = v > 0.0 ? Vector3d(moment / v) : Vector3d::Zero();
  return v;
}

}  // namespace basintwin::hydro
