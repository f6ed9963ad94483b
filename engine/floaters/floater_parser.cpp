#include "engine/floaters/floater_parser.hpp"

#include <cmath>
#include <functional>
#include <set>
#include <sstream>

namespace basintwin::floaters {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using nlohmann::json;

double FroudeScale::time() const { return 1.0 / std::sqrt(lambda); }
double FroudeScale::velocity() const { return 1.0 / std::sqrt(lambda); }
double FroudeScale::mass() const { return density_ratio / std::pow(lambda, 3); }
double FroudeScale::force() const { return density_ratio / std::pow(lambda, 3); }
double FroudeScale::moment() const { return density_ratio / std::pow(lambda, 4); }
double FroudeScale::inertia() const { return density_ratio / std::pow(lambda, 5); }
double FroudeScale::mass_per_length() const { return density_ratio / std::pow(lambda, 2); }
double FroudeScale::stiffness() const { return density_ratio / std::pow(lambda, 2); }

std::string FloaterParseResult::message() const {
  std::string out;
  for (const auto& e : errors) out += (out.empty() ? "" : "\n") + e;
  return out;
}

namespace {

using Check = std::function<bool(double)>;
const Check kPositive = [](double v) { return v > 0.0; };
const Check kNonNegative = [](double v) { return v >= 0.0; };
const Check kAny = [](double) { return true; };

// Reads one JSON object, records every problem, and reports unknown keys on finish().
class Reader {
 public:
  Reader(const json& obj, std::string path, std::vector<std::string>& errors)
      : obj_(obj), path_(std::move(path)), errors_(errors) {
    if (!obj_.is_object()) error("", obj_.dump().substr(0, 60), "an object");
  }
  std::string field(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }
  void error(const std::string& key, const std::string& value, const std::string& allowed) {
    errors_.push_back((key.empty() ? path_ : field(key)) +
                      (value.empty() ? " is missing" : " = " + value) +
                      (value.empty() ? ": required, " : " is not allowed: must be ") + allowed);
  }
  const json* raw(const std::string& key) {
    used_.insert(key);
    if (!obj_.is_object()) return nullptr;
    auto it = obj_.find(key);
    return it == obj_.end() ? nullptr : &*it;
  }
  bool has(const std::string& key) const { return obj_.is_object() && obj_.contains(key); }
  double number(const std::string& key, std::optional<double> fallback, const Check& ok,
                const std::string& allowed, double scale = 1.0) {
    const json* v = raw(key);
    if (v == nullptr) {
      if (!fallback) error(key, "", allowed);
      return fallback.value_or(0.0) * scale;
    }
    if (!v->is_number() || !std::isfinite(v->get<double>()) || !ok(v->get<double>())) {
      error(key, v->dump(), allowed);
      return fallback.value_or(0.0) * scale;
    }
    return v->get<double>() * scale;
  }
  int integer(const std::string& key, int fallback, int lo, int hi) {
    const json* v = raw(key);
    if (v == nullptr) return fallback;
    if (!v->is_number_integer() || v->get<long long>() < lo || v->get<long long>() > hi) {
      error(key, v->dump(),
            "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
      return fallback;
    }
    return v->get<int>();
  }
  bool boolean(const std::string& key, bool fallback) {
    const json* v = raw(key);
    if (v == nullptr) return fallback;
    if (!v->is_boolean()) {
      error(key, v->dump(), "true or false");
      return fallback;
    }
    return v->get<bool>();
  }
  std::string string(const std::string& key, std::optional<std::string> fallback) {
    const json* v = raw(key);
    if (v == nullptr) {
      if (!fallback) error(key, "", "a string");
      return fallback.value_or("");
    }
    if (!v->is_string()) {
      error(key, v->dump(), "a string");
      return fallback.value_or("");
    }
    return v->get<std::string>();
  }
  // A fixed-size array of finite numbers.
  std::optional<Eigen::VectorXd> vector(const std::string& key, int n, bool required,
                                        double scale = 1.0) {
    const json* v = raw(key);
    if (v == nullptr) {
      if (required) error(key, "", "an array of " + std::to_string(n) + " numbers");
      return std::nullopt;
    }
    if (!v->is_array() || static_cast<int>(v->size()) != n) {
      error(key, v->dump(), "an array of " + std::to_string(n) + " numbers");
      return std::nullopt;
    }
    Eigen::VectorXd out(n);
    for (int i = 0; i < n; ++i) {
      const json& e = (*v)[i];
      if (!e.is_number() || !std::isfinite(e.get<double>())) {
        error(key, v->dump(), "an array of " + std::to_string(n) + " finite numbers");
        return std::nullopt;
      }
      out[i] = e.get<double>() * scale;
    }
    return out;
  }
  Vector3d vec3(const std::string& key, bool required, const Vector3d& fallback,
                double scale = 1.0) {
    auto v = vector(key, 3, required, scale);
    return v ? Vector3d(*v) : fallback;
  }
  void finish() {
    raw("note");  // free text allowed in every object (the reasoning behind the numbers)
    if (!obj_.is_object()) return;
    for (const auto& [key, value] : obj_.items()) {
      if (!used_.count(key)) errors_.push_back(field(key) + " is not a known field");
    }
  }

 private:
  const json& obj_;
  std::string path_;
  std::vector<std::string>& errors_;
  std::set<std::string> used_;
};

std::string idx(const std::string& path, std::size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

// A 3x3 symmetric inertia: [ixx, iyy, izz], or 6 numbers [ixx, iyy, izz, ixy, ixz, iyz].
std::optional<Matrix3d> inertia(Reader& r, const std::string& key, double scale, bool required) {
  const json* v = r.raw(key);
  if (v == nullptr) {
    if (required) r.error(key, "", "[ixx, iyy, izz] or [ixx, iyy, izz, ixy, ixz, iyz] kg m^2");
    return std::nullopt;
  }
  if (!v->is_array() || (v->size() != 3 && v->size() != 6)) {
    r.error(key, v->dump(), "[ixx, iyy, izz] or [ixx, iyy, izz, ixy, ixz, iyz] kg m^2");
    return std::nullopt;
  }
  double e[6] = {0, 0, 0, 0, 0, 0};
  for (std::size_t i = 0; i < v->size(); ++i) {
    if (!(*v)[i].is_number()) {
      r.error(key, v->dump(), "numbers");
      return std::nullopt;
    }
    e[i] = (*v)[i].get<double>() * scale;
  }
  Matrix3d m;
  m << e[0], e[3], e[4], e[3], e[1], e[5], e[4], e[5], e[2];
  return m;
}

// A 6x6 damping matrix: 6 numbers (diagonal) or 6 rows of 6. Entry (i, j) is scaled by
// force_or_moment(i) / velocity_power(j).
body::Matrix6d damping(Reader& r, const std::string& key, const FroudeScale& s, int power) {
  body::Matrix6d m = body::Matrix6d::Zero();
  const json* v = r.raw(key);
  if (v == nullptr) return m;
  auto bad = [&] {
    r.error(key, v->dump().substr(0, 80), "6 numbers (the diagonal) or 6 rows of 6 numbers");
  };
  if (!v->is_array() || v->size() != 6) {
    bad();
    return m;
  }
  const bool rows = (*v)[0].is_array();
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) {
      if (!rows && i != j) continue;
      const json& e = rows ? (*v)[i] : (*v)[i];
      const json* x = rows ? (e.is_array() && e.size() == 6 ? &e[j] : nullptr) : &e;
      if (x == nullptr || !x->is_number()) {
        bad();
        return body::Matrix6d::Zero();
      }
      const double load = i < 3 ? s.force() : s.moment();
      const double vel = j < 3 ? s.velocity() : 1.0 / s.time();
      m(i, j) = x->get<double>() * load / std::pow(vel, power);
    }
  }
  return m;
}

void read_line_fields(Reader& r, mooring::LineParams& p, const FroudeScale& s) {
  auto num = [&](const char* key, double& target, const Check& ok, const char* allowed,
                 double scale) {
    if (r.has(key))
      target = r.number(key, target, ok, allowed) * scale;
    else
      r.raw(key);
  };
  num("length", p.length, kPositive, "> 0 m (unstretched rope)", s.length());
  num("diameter", p.diameter, kPositive, "> 0 m", s.length());
  num("mass_per_length", p.mass_per_length, kPositive, "> 0 kg/m", s.mass_per_length());
  num("axial_stiffness", p.axial_stiffness, kPositive, "> 0 N (EA)", s.force());
  num("internal_damping", p.internal_damping, kNonNegative, ">= 0 N s (BA)", s.force() * s.time());
  num("internal_damping_ratio", p.internal_damping_ratio, kNonNegative,
      ">= 0 (zeta, fraction of a segment's critical damping)", 1.0);
  num("cdn", p.drag_normal, kNonNegative, ">= 0", 1.0);
  num("cdt", p.drag_tangential, kNonNegative, ">= 0", 1.0);
  num("can", p.added_mass_normal, kNonNegative, ">= 0", 1.0);
  num("cat", p.added_mass_tangential, kNonNegative, ">= 0", 1.0);
  num("spring_stiffness", p.spring_stiffness, kNonNegative, ">= 0 N/m (0 = no spring)",
      s.stiffness());
  num("spring_length", p.spring_length, kNonNegative, ">= 0 m", s.length());
  // Pa/m scales as lambda^0 and Pa s/m as lambda^1/2 (times the density ratio).
  num("seabed_stiffness", p.seabed.stiffness, kNonNegative, ">= 0 Pa/m", s.density_ratio);
  num("seabed_damping", p.seabed.damping, kNonNegative, ">= 0 Pa s/m",
      s.density_ratio / std::sqrt(s.lambda));
  p.segments = r.integer("segments", p.segments, 1, 1000);
}

}  // namespace

FloaterParseResult parse_floater(const json& doc, const std::string& path) {
  FloaterParseResult result;
  auto& errors = result.errors;
  Reader r(doc, path, errors);
  FloaterSpec f;
  f.id = r.string("id", std::string());
  f.description = r.string("description", std::string());
  f.source = r.string("source", std::string());

  FroudeScale s;
  if (const json* sc = r.raw("scale")) {
    Reader sr(*sc, r.field("scale"), errors);
    s.lambda = sr.number(
        "lambda", std::nullopt, [](double v) { return v >= 1.0; },
        ">= 1 (prototype / model length)");
    const double rho_p = sr.number("prototype_water_density", 1025.0, kPositive, "> 0 kg/m^3");
    const double rho_m = sr.number("model_water_density", 1000.0, kPositive, "> 0 kg/m^3");
    if (rho_p > 0.0) s.density_ratio = rho_m / rho_p;
    sr.finish();
  }
  f.design_depth = r.number("design_depth", 0.0, kNonNegative, ">= 0 m (0 = any)", s.length());

  // Mass properties: totals, or components combined with the parallel-axis theorem.
  if (const json* m = r.raw("mass")) {
    Reader mr(*m, r.field("mass"), errors);
    if (mr.has("components")) {
      const json* comps = mr.raw("components");
      double total = 0.0;
      Vector3d moment = Vector3d::Zero();
      struct Part {
        double m;
        Vector3d c;
        Matrix3d i;
      };
      std::vector<Part> parts;
      if (!comps->is_array() || comps->empty()) {
        mr.error("components", comps->dump().substr(0, 60),
                 "a non-empty array of {name, mass, cog, inertia}");
      } else {
        for (std::size_t i = 0; i < comps->size(); ++i) {
          Reader cr((*comps)[i], idx(mr.field("components"), i), errors);
          cr.string("name", std::string());
          Part p;
          p.m = cr.number("mass", std::nullopt, kPositive, "> 0 kg", s.mass());
          p.c = cr.vec3("cog", true, Vector3d::Zero(), s.length());
          p.i = inertia(cr, "inertia", s.inertia(), false).value_or(Matrix3d::Zero());
          cr.finish();
          total += p.m;
          moment += p.m * p.c;
          parts.push_back(p);
        }
      }
      if (total > 0.0) {
        f.body.mass = total;
        f.body.cog = moment / total;
        Matrix3d ig = Matrix3d::Zero();
        for (const Part& p : parts) {
          const Vector3d d = p.c - f.body.cog;
          ig += p.i + p.m * (d.squaredNorm() * Matrix3d::Identity() - d * d.transpose());
        }
        f.body.inertia = ig;
      }
    } else {
      f.body.mass = mr.number("mass", std::nullopt, kPositive, "> 0 kg", s.mass());
      f.body.cog = mr.vec3("cog", true, Vector3d::Zero(), s.length());
      f.body.inertia = inertia(mr, "inertia", s.inertia(), true).value_or(Matrix3d::Identity());
    }
    mr.finish();
  } else {
    r.error("mass", "", "an object {mass, cog, inertia} or {components: [...]}");
  }
  f.body.reference_point = r.vec3("reference_point", true, Vector3d::Zero(), s.length());
  if (const json* d = r.raw("damping")) {
    Reader dr(*d, r.field("damping"), errors);
    f.body.linear_damping = damping(dr, "linear", s, 1);
    f.body.quadratic_damping = damping(dr, "quadratic", s, 2);
    dr.finish();
  }

  if (const json* ms = r.raw("members")) {
    if (!ms->is_array()) r.error("members", ms->dump().substr(0, 60), "an array of members");
    for (std::size_t i = 0; ms->is_array() && i < ms->size(); ++i) {
      Reader mr((*ms)[i], idx(r.field("members"), i), errors);
      hydro::MemberParams m;
      m.name = mr.string("name", std::string());
      m.end_a = mr.vec3("a", true, m.end_a, s.length());
      m.end_b = mr.vec3("b", true, m.end_b, s.length());
      m.diameter = mr.number("diameter", std::nullopt, kPositive, "> 0 m", s.length());
      m.drag = mr.number("cd", m.drag, kNonNegative, ">= 0");
      m.added_mass = mr.number("ca", m.added_mass, kNonNegative, ">= 0");
      m.pressure = mr.number("cp", m.pressure, kNonNegative, ">= 0");
      m.axial_drag = mr.number("axial_cd", m.axial_drag, kNonNegative, ">= 0");
      m.axial_added_mass = mr.number("axial_ca", m.axial_added_mass, kNonNegative, ">= 0");
      m.cap_a = mr.boolean("cap_a", true);
      m.cap_b = mr.boolean("cap_b", true);
      m.strip_length =
          mr.number("strip_length", m.strip_length / s.length(), kPositive, "> 0 m", s.length());
      mr.finish();
      f.members.push_back(m);
    }
  } else {
    r.error("members", "", "an array of members");
  }
  if (const json* ps = r.raw("heave_plates")) {
    if (!ps->is_array()) r.error("heave_plates", ps->dump().substr(0, 60), "an array of plates");
    for (std::size_t i = 0; ps->is_array() && i < ps->size(); ++i) {
      Reader pr((*ps)[i], idx(r.field("heave_plates"), i), errors);
      hydro::HeavePlateParams p;
      p.name = pr.string("name", std::string());
      p.center = pr.vec3("center", true, p.center, s.length());
      p.axis = pr.vec3("axis", false, p.axis);
      p.diameter = pr.number("diameter", std::nullopt, kPositive, "> 0 m", s.length());
      p.thickness = pr.number("thickness", std::nullopt, kNonNegative, ">= 0 m", s.length());
      p.axial_drag = pr.number("axial_cd", p.axial_drag, kNonNegative, ">= 0");
      p.axial_added_mass = pr.number("axial_ca", p.axial_added_mass, kNonNegative, ">= 0");
      pr.finish();
      f.plates.push_back(p);
    }
  }

  if (const json* mo = r.raw("mooring")) {
    Reader mr(*mo, r.field("mooring"), errors);
    mooring::LineParams defaults;
    if (const json* d = mr.raw("defaults")) {
      Reader dr(*d, mr.field("defaults"), errors);
      read_line_fields(dr, defaults, s);
      dr.finish();
    }
    const json* lines = mr.raw("lines");
    if (lines == nullptr || !lines->is_array()) {
      mr.error("lines", lines ? lines->dump().substr(0, 60) : "", "an array of lines");
    }
    std::set<std::string> names;
    for (std::size_t i = 0; lines && lines->is_array() && i < lines->size(); ++i) {
      Reader lr((*lines)[i], idx(mr.field("lines"), i), errors);
      MooringLineSpec l;
      l.name = lr.string("name", "ML" + std::to_string(i + 1));
      if (!names.insert(l.name).second)
        lr.error("name", "\"" + l.name + "\"", "a name not used by another line");
      if (auto a =
              lr.vector("anchor", lr.has("anchor") && (*lines)[i]["anchor"].size() == 3 ? 3 : 2,
                        true, s.length())) {
        l.anchor_offset = a->head<2>();
        if (a->size() == 3) l.anchor_z = (*a)[2];
      }
      l.fairlead = lr.vec3("fairlead", true, Vector3d::Zero(), s.length());
      l.line = defaults;
      read_line_fields(lr, l.line, s);
      lr.finish();
      if (auto e = mooring::validation_error(l.line)) errors.push_back(lr.field("") + ": " + *e);
      f.lines.push_back(l);
    }
    mr.finish();
  }
  r.finish();
  if (errors.empty()) {
    for (auto& e : validation_errors(f)) errors.push_back(path + ": " + e);
  }
  if (errors.empty()) result.value = std::move(f);
  return result;
}

namespace {
json vec(const Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }
json mat6(const body::Matrix6d& m) {
  json rows = json::array();
  for (int i = 0; i < 6; ++i) {
    json row = json::array();
    for (int j = 0; j < 6; ++j) row.push_back(m(i, j));
    rows.push_back(row);
  }
  return rows;
}
}  // namespace

json to_json(const FloaterSpec& f) {
  const Matrix3d& in = f.body.inertia;
  json doc{
      {"id", f.id},
      {"description", f.description},
      {"source", f.source},
      {"design_depth", f.design_depth},
      {"mass",
       {{"mass", f.body.mass},
        {"cog", vec(f.body.cog)},
        {"inertia", {in(0, 0), in(1, 1), in(2, 2), in(0, 1), in(0, 2), in(1, 2)}}}},
      {"reference_point", vec(f.body.reference_point)},
      {"damping",
       {{"linear", mat6(f.body.linear_damping)}, {"quadratic", mat6(f.body.quadratic_damping)}}}};
  json members = json::array();
  for (const auto& m : f.members) {
    members.push_back({{"name", m.name},
                       {"a", vec(m.end_a)},
                       {"b", vec(m.end_b)},
                       {"diameter", m.diameter},
                       {"cd", m.drag},
                       {"ca", m.added_mass},
                       {"cp", m.pressure},
                       {"axial_cd", m.axial_drag},
                       {"axial_ca", m.axial_added_mass},
                       {"cap_a", m.cap_a},
                       {"cap_b", m.cap_b},
                       {"strip_length", m.strip_length}});
  }
  doc["members"] = members;
  json plates = json::array();
  for (const auto& p : f.plates) {
    plates.push_back({{"name", p.name},
                      {"center", vec(p.center)},
                      {"axis", vec(p.axis)},
                      {"diameter", p.diameter},
                      {"thickness", p.thickness},
                      {"axial_cd", p.axial_drag},
                      {"axial_ca", p.axial_added_mass}});
  }
  doc["heave_plates"] = plates;
  json lines = json::array();
  for (const auto& l : f.lines) {
    const auto& p = l.line;
    json anchor = json::array({l.anchor_offset.x(), l.anchor_offset.y()});
    if (l.anchor_z) anchor.push_back(*l.anchor_z);
    lines.push_back({{"name", l.name},
                     {"anchor", anchor},
                     {"fairlead", vec(l.fairlead)},
                     {"length", p.length},
                     {"diameter", p.diameter},
                     {"mass_per_length", p.mass_per_length},
                     {"axial_stiffness", p.axial_stiffness},
                     {"internal_damping", p.internal_damping},
                     {"internal_damping_ratio", p.internal_damping_ratio},
                     {"cdn", p.drag_normal},
                     {"cdt", p.drag_tangential},
                     {"can", p.added_mass_normal},
                     {"cat", p.added_mass_tangential},
                     {"spring_stiffness", p.spring_stiffness},
                     {"spring_length", p.spring_length},
                     {"seabed_stiffness", p.seabed.stiffness},
                     {"seabed_damping", p.seabed.damping},
                     {"segments", p.segments}});
  }
  doc["mooring"] = {{"lines", lines}};
  return doc;
}

}  // namespace basintwin::floaters
