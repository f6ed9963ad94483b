#include "engine/floaters/floater_parser.hpp"

#include <cmath>
#include <functional>
#include <set>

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

namespace {

using io::ObjectReader;
using Range = ObjectReader::Range;
const Range kPositive = [](double v) { return v > 0.0; };
const Range kNonNegative = [](double v) { return v >= 0.0; };

std::string idx(const std::string& path, std::size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

// The floater's objects: an error when the JSON is not an object, and free text in "note"
// (the reasoning behind the numbers) allowed everywhere.
ObjectReader object(const json& obj, std::string path, std::vector<io::FieldError>& errors) {
  ObjectReader r(obj, std::move(path), errors);
  r.require_object("must be an object");
  r.allow("note");
  return r;
}

// A fixed-size array of finite numbers, times scale.
std::optional<Eigen::VectorXd> vector(ObjectReader& r, const std::string& key, int n, bool required,
                                      double scale = 1.0) {
  const std::string allowed = "must be an array of " + std::to_string(n) + " numbers";
  const json* v = r.raw(key);
  if (v == nullptr) {
    if (required && !io::errors_touch(r.errors(), r.field(key))) {
      r.error(key, "", "required: " + allowed);
    }
    return std::nullopt;
  }
  if (!v->is_array() || static_cast<int>(v->size()) != n) {
    r.error(key, v->dump(), allowed);
    return std::nullopt;
  }
  Eigen::VectorXd out(n);
  for (int i = 0; i < n; ++i) {
    const json& e = (*v)[i];
    if (!e.is_number() || !std::isfinite(e.get<double>())) {
      if (!io::errors_touch(r.errors(), r.field(key))) {
        r.error(key, v->dump(), "must be an array of " + std::to_string(n) + " finite numbers");
      }
      return std::nullopt;
    }
    out[i] = e.get<double>() * scale;
  }
  return out;
}

Vector3d vec3(ObjectReader& r, const std::string& key, bool required, const Vector3d& fallback,
              double scale = 1.0) {
  auto v = vector(r, key, 3, required, scale);
  return v ? Vector3d(*v) : fallback;
}

// A number with a range, times scale; the fallback (unscaled) when absent or in error.
double number(ObjectReader& r, const std::string& key, std::optional<double> fallback,
              const Range& ok, const std::string& allowed, double scale = 1.0) {
  return r.number(key, fallback, allowed, ok).value_or(fallback.value_or(0.0)) * scale;
}

// A 3x3 symmetric inertia: [ixx, iyy, izz], or 6 numbers [ixx, iyy, izz, ixy, ixz, iyz].
std::optional<Matrix3d> inertia(ObjectReader& r, const std::string& key, double scale,
                                bool required) {
  const std::string allowed = "must be [ixx, iyy, izz] or [ixx, iyy, izz, ixy, ixz, iyz] kg m^2";
  const json* v = r.raw(key);
  if (v == nullptr) {
    if (required && !io::errors_touch(r.errors(), r.field(key))) {
      r.error(key, "", "required: " + allowed);
    }
    return std::nullopt;
  }
  if (!v->is_array() || (v->size() != 3 && v->size() != 6)) {
    r.error(key, v->dump(), allowed);
    return std::nullopt;
  }
  double e[6] = {0, 0, 0, 0, 0, 0};
  for (std::size_t i = 0; i < v->size(); ++i) {
    if (!(*v)[i].is_number()) {
      if (!io::errors_touch(r.errors(), r.field(key))) r.error(key, v->dump(), "must be numbers");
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
body::Matrix6d damping(ObjectReader& r, const std::string& key, const FroudeScale& s, int power) {
  body::Matrix6d m = body::Matrix6d::Zero();
  const json* v = r.raw(key);
  if (v == nullptr) return m;
  auto bad = [&] {
    if (!io::errors_touch(r.errors(), r.field(key))) {
      r.error(key, v->dump().substr(0, 80),
              "must be 6 numbers (the diagonal) or 6 rows of 6 numbers");
    }
  };
  if (!v->is_array() || v->size() != 6) {
    bad();
    return m;
  }
  const bool rows = (*v)[0].is_array();
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) {
      if (!rows && i != j) continue;
      const json& e = (*v)[i];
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

void read_line_fields(ObjectReader& r, mooring::LineParams& p, const FroudeScale& s) {
  // A field given here is at the definition's scale; one left out keeps its value (the
  // defaults block's, already scaled, or the model-scale default).
  auto given = [&](const char* key, double& target, const Range& ok, const char* allowed,
                   double scale) {
    if (auto v = r.number(key, 0.0, allowed, ok); v && r.has(key)) target = *v * scale;
  };
  given("length", p.length, kPositive, "must be > 0 m (unstretched rope)", s.length());
  given("diameter", p.diameter, kPositive, "must be > 0 m", s.length());
  given("mass_per_length", p.mass_per_length, kPositive, "must be > 0 kg/m", s.mass_per_length());
  given("axial_stiffness", p.axial_stiffness, kPositive, "must be > 0 N (EA)", s.force());
  given("internal_damping", p.internal_damping, kNonNegative, "must be >= 0 N s (BA)",
        s.force() * s.time());
  given("internal_damping_ratio", p.internal_damping_ratio, kNonNegative,
        "must be >= 0 (zeta, fraction of a segment's critical damping)", 1.0);
  given("cdn", p.drag_normal, kNonNegative, "must be >= 0", 1.0);
  given("cdt", p.drag_tangential, kNonNegative, "must be >= 0", 1.0);
  given("can", p.added_mass_normal, kNonNegative, "must be >= 0", 1.0);
  given("cat", p.added_mass_tangential, kNonNegative, "must be >= 0", 1.0);
  given("spring_stiffness", p.spring_stiffness, kNonNegative, "must be >= 0 N/m (0 = no spring)",
        s.stiffness());
  given("spring_length", p.spring_length, kNonNegative, "must be >= 0 m", s.length());
  // Pa/m scales as lambda^0 and Pa s/m as lambda^1/2 (times the density ratio).
  given("seabed_stiffness", p.seabed.stiffness, kNonNegative, "must be >= 0 Pa/m", s.density_ratio);
  given("seabed_damping", p.seabed.damping, kNonNegative, "must be >= 0 Pa s/m",
        s.density_ratio / std::sqrt(s.lambda));
  p.segments =
      r.integer("segments", p.segments, "must be in [1, 1000]", 1, 1000).value_or(p.segments);
}

}  // namespace

FloaterParseResult parse_floater(const json& doc, const std::string& path,
                                 const std::vector<io::FieldError>& prior) {
  FloaterParseResult result;
  auto& errors = result.errors;
  errors = prior;
  ObjectReader r = object(doc, path, errors);
  FloaterSpec f;
  f.id = r.string("id", std::string(), "free text").value_or("");
  f.description = r.string("description", std::string(), "free text").value_or("");
  f.source = r.string("source", std::string(), "free text").value_or("");

  FroudeScale s;
  if (const json* sc = r.raw("scale")) {
    ObjectReader sr = object(*sc, r.field("scale"), errors);
    s.lambda = number(
        sr, "lambda", std::nullopt, [](double v) { return v >= 1.0; },
        "must be >= 1 (prototype / model length)");
    const double rho_p =
        number(sr, "prototype_water_density", 1025.0, kPositive, "must be > 0 kg/m^3");
    const double rho_m = number(sr, "model_water_density", 1000.0, kPositive, "must be > 0 kg/m^3");
    if (rho_p > 0.0) s.density_ratio = rho_m / rho_p;
    if (!(s.lambda >= 1.0)) s.lambda = 1.0;  // in error: read the rest at model scale
    sr.finish();
  }
  f.design_depth =
      number(r, "design_depth", 0.0, kNonNegative, "must be >= 0 m (0 = any)", s.length());

  // Mass properties: totals, or components combined with the parallel-axis theorem.
  if (const json* m = r.raw("mass")) {
    ObjectReader mr = object(*m, r.field("mass"), errors);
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
                 "must be a non-empty array of {name, mass, cog, inertia}");
      } else {
        for (std::size_t i = 0; i < comps->size(); ++i) {
          ObjectReader cr = object((*comps)[i], idx(mr.field("components"), i), errors);
          cr.string("name", std::string(), "free text");
          Part p;
          p.m = number(cr, "mass", std::nullopt, kPositive, "must be > 0 kg", s.mass());
          p.c = vec3(cr, "cog", true, Vector3d::Zero(), s.length());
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
      f.body.mass = number(mr, "mass", std::nullopt, kPositive, "must be > 0 kg", s.mass());
      f.body.cog = vec3(mr, "cog", true, Vector3d::Zero(), s.length());
      f.body.inertia = inertia(mr, "inertia", s.inertia(), true).value_or(Matrix3d::Identity());
    }
    mr.finish();
  } else if (!io::errors_touch(errors, r.field("mass"))) {
    r.error("mass", "", "required: an object {mass, cog, inertia} or {components: [...]}");
  }
  f.body.reference_point = vec3(r, "reference_point", true, Vector3d::Zero(), s.length());
  if (const json* d = r.raw("damping")) {
    ObjectReader dr = object(*d, r.field("damping"), errors);
    f.body.linear_damping = damping(dr, "linear", s, 1);
    f.body.quadratic_damping = damping(dr, "quadratic", s, 2);
    dr.finish();
  }

  if (const json* ms = r.raw("members")) {
    if (!ms->is_array())
      r.error("members", ms->dump().substr(0, 60), "must be an array of members");
    for (std::size_t i = 0; ms->is_array() && i < ms->size(); ++i) {
      ObjectReader mr = object((*ms)[i], idx(r.field("members"), i), errors);
      hydro::MemberParams m;
      m.name = mr.string("name", std::string(), "free text").value_or("");
      m.end_a = vec3(mr, "a", true, m.end_a, s.length());
      m.end_b = vec3(mr, "b", true, m.end_b, s.length());
      m.diameter = number(mr, "diameter", std::nullopt, kPositive, "must be > 0 m", s.length());
      m.drag = number(mr, "cd", m.drag, kNonNegative, "must be >= 0");
      m.added_mass = number(mr, "ca", m.added_mass, kNonNegative, "must be >= 0");
      m.pressure = number(mr, "cp", m.pressure, kNonNegative, "must be >= 0");
      m.axial_drag = number(mr, "axial_cd", m.axial_drag, kNonNegative, "must be >= 0");
      m.axial_added_mass = number(mr, "axial_ca", m.axial_added_mass, kNonNegative, "must be >= 0");
      m.cap_a = mr.boolean("cap_a", true).value_or(true);
      m.cap_b = mr.boolean("cap_b", true).value_or(true);
      m.strip_length = number(mr, "strip_length", m.strip_length / s.length(), kPositive,
                              "must be > 0 m", s.length());
      mr.finish();
      f.members.push_back(m);
    }
  } else if (!io::errors_touch(errors, r.field("members"))) {
    r.error("members", "", "required: an array of members");
  }
  if (const json* ps = r.raw("heave_plates")) {
    if (!ps->is_array())
      r.error("heave_plates", ps->dump().substr(0, 60), "must be an array of plates");
    for (std::size_t i = 0; ps->is_array() && i < ps->size(); ++i) {
      ObjectReader pr = object((*ps)[i], idx(r.field("heave_plates"), i), errors);
      hydro::HeavePlateParams p;
      p.name = pr.string("name", std::string(), "free text").value_or("");
      p.center = vec3(pr, "center", true, p.center, s.length());
      p.axis = vec3(pr, "axis", false, p.axis);
      p.diameter = number(pr, "diameter", std::nullopt, kPositive, "must be > 0 m", s.length());
      p.thickness =
          number(pr, "thickness", std::nullopt, kNonNegative, "must be >= 0 m", s.length());
      p.axial_drag = number(pr, "axial_cd", p.axial_drag, kNonNegative, "must be >= 0");
      p.axial_added_mass = number(pr, "axial_ca", p.axial_added_mass, kNonNegative, "must be >= 0");
      pr.finish();
      f.plates.push_back(p);
    }
  }

  if (const json* mo = r.raw("mooring")) {
    ObjectReader mr = object(*mo, r.field("mooring"), errors);
    mooring::LineParams defaults;
    if (const json* d = mr.raw("defaults")) {
      ObjectReader dr = object(*d, mr.field("defaults"), errors);
      read_line_fields(dr, defaults, s);
      dr.finish();
    }
    const json* lines = mr.raw("lines");
    if ((lines == nullptr || !lines->is_array()) && !io::errors_touch(errors, mr.field("lines"))) {
      if (lines == nullptr) {
        mr.error("lines", "", "required: an array of lines");
      } else {
        mr.error("lines", lines->dump().substr(0, 60), "must be an array of lines");
      }
    }
    std::set<std::string> names;
    for (std::size_t i = 0; lines && lines->is_array() && i < lines->size(); ++i) {
      const json& line = (*lines)[i];
      ObjectReader lr = object(line, idx(mr.field("lines"), i), errors);
      MooringLineSpec l;
      l.name = lr.string("name", "ML" + std::to_string(i + 1), "free text")
                   .value_or("ML" + std::to_string(i + 1));
      if (!names.insert(l.name).second)
        lr.error("name", "\"" + l.name + "\"", "must be a name not used by another line");
      const bool anchor3 =
          lr.has("anchor") && line["anchor"].is_array() && line["anchor"].size() == 3;
      if (auto a = vector(lr, "anchor", anchor3 ? 3 : 2, true, s.length())) {
        l.anchor_offset = a->head<2>();
        if (a->size() == 3) l.anchor_z = (*a)[2];
      }
      l.fairlead = vec3(lr, "fairlead", true, Vector3d::Zero(), s.length());
      l.line = defaults;
      read_line_fields(lr, l.line, s);
      lr.finish();
      f.lines.push_back(l);
    }
    mr.finish();
  }
  r.finish();
  // The rules over the whole definition (positive-definite inertia, line geometry), on every
  // part whose fields read without error.
  for (auto& e : validation_errors(f)) {
    e.field = e.field.empty() ? path : path + "." + e.field;
    if (!io::errors_touch(errors, e.field)) errors.push_back(std::move(e));
  }
  if (errors.size() == prior.size()) result.value = std::move(f);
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
