#include "concal/solver/scene.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <set>
#include <sstream>

#include "concal/analytic/errors.hpp"

namespace concal::solver {

double Shape::radius_at(double z) const {
  if (kind == ShapeKind::cylinder) return radius_bottom_m;
  const double span = z_max_m - z_min_m;
  const double t = span > 0 ? std::clamp((z - z_min_m) / span, 0.0, 1.0) : 0.0;
  return radius_bottom_m + t * (radius_top_m - radius_bottom_m);
}

namespace {

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t previous = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t current = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, previous + (a[i - 1] != b[j - 1])});
      previous = current;
    }
  }
  return row[b.size()];
}

// Typed, checked access to one TOML table; finish() rejects keys that were never read.
class TableReader {
 public:
  // `allowed`: every key this table may hold. Anything else is reported at once, before a
  // missing-key error could hide a misspelling.
  TableReader(const toml::table& table, std::string source, std::string where,
              const std::vector<std::string>& allowed)
      : table_(table), source_(std::move(source)), where_(std::move(where)) {
    allowed_.insert(allowed.begin(), allowed.end());
    for (auto&& [key, node] : table_) {
      const std::string name(key.str());
      if (allowed_.count(name)) continue;
      std::string best;
      std::size_t best_distance = 4;
      for (const auto& k : allowed_) {
        const std::size_t d = edit_distance(name, k);
        if (d < best_distance) {
          best_distance = d;
          best = k;
        }
      }
      fail(&node, name,
           best.empty() ? "unknown key" : fmt::format("unknown key (did you mean '{}'?)", best));
    }
  }

  [[noreturn]] void fail(const toml::node* node, const std::string& key,
                         const std::string& problem) const {
    const auto line = node ? node->source().begin.line : table_.source().begin.line;
    throw InputError(fmt::format("{}:{}: {}{}: {}", source_, line,
                                 where_.empty() ? "" : where_ + ".", key, problem));
  }

  const toml::node* get(const std::string& key) {
    known_.insert(key);
    return table_.get(key);
  }

  std::optional<double> optional_number(const std::string& key) {
    const toml::node* node = get(key);
    if (!node) return std::nullopt;
    if (auto v = node->value<double>()) {
      if (!std::isfinite(*v)) fail(node, key, "must be a finite number");
      return *v;
    }
    fail(node, key, "must be a number");
  }

  double number(const std::string& key) {
    auto v = optional_number(key);
    if (!v) fail(nullptr, key, "is required");
    return *v;
  }

  double number(const std::string& key, double fallback) {
    return optional_number(key).value_or(fallback);
  }

  double positive(const std::string& key, std::optional<double> fallback = std::nullopt) {
    const toml::node* node = table_.get(key);
    const double v = fallback ? number(key, *fallback) : number(key);
    if (!(v > 0)) fail(node, key, fmt::format("must be > 0 (got {})", v));
    return v;
  }

  long integer(const std::string& key, long fallback) {
    const toml::node* node = get(key);
    if (!node) return fallback;
    if (auto v = node->value<int64_t>()) return static_cast<long>(*v);
    fail(node, key, "must be an integer");
  }

  bool boolean(const std::string& key, bool fallback) {
    const toml::node* node = get(key);
    if (!node) return fallback;
    // value_exact: value<bool>() would also read an integer (wall_contact = 1) as a boolean.
    if (auto v = node->value_exact<bool>()) return *v;
    fail(node, key, "must be true or false");
  }

  std::string string(const std::string& key, std::optional<std::string> fallback = std::nullopt) {
    const toml::node* node = get(key);
    if (!node) {
      if (!fallback) fail(nullptr, key, "is required");
      return *fallback;
    }
    if (auto v = node->value<std::string>()) return *v;
    fail(node, key, "must be a string");
  }

  Vec vec3(const std::string& key, std::optional<Vec> fallback = std::nullopt) {
    const toml::node* node = get(key);
    if (!node) {
      if (!fallback) fail(nullptr, key, "is required (an array of 3 numbers)");
      return *fallback;
    }
    const toml::array* array = node->as_array();
    if (!array || array->size() != 3) fail(node, key, "must be an array of 3 numbers [x, y, z]");
    Vec out{};
    for (std::size_t i = 0; i < 3; ++i) {
      auto v = (*array)[i].value<double>();
      if (!v || !std::isfinite(*v)) fail(node, key, "must be an array of 3 finite numbers");
      out[i] = *v;
    }
    return out;
  }

  const toml::table* table(const std::string& key) {
    const toml::node* node = get(key);
    if (!node) return nullptr;
    if (!node->is_table()) fail(node, key, "must be a table");
    return node->as_table();
  }

  const toml::array* array(const std::string& key) {
    const toml::node* node = get(key);
    if (!node) return nullptr;
    if (!node->is_array()) fail(node, key, "must be an array");
    return node->as_array();
  }

  // Keys that are valid somewhere but were not used here (tau_y_Pa for a Newtonian fluid, a
  // radius on a box): an error, so nothing a user wrote is silently ignored.
  void finish() const {
    for (auto&& [key, node] : table_) {
      const std::string name(key.str());
      if (!known_.count(name))
        fail(&node, name, "is not used here; remove it or check the model/shape");
    }
  }

 private:
  const toml::table& table_;
  std::string source_;
  std::string where_;
  std::set<std::string> known_;
  std::set<std::string> allowed_;
};

// The keys a fluid region or wall shape may hold.
const std::vector<std::string> kShapeKeys = {
    "shape",        "min_m",   "max_m",   "center_m", "radius_m", "radius_bottom_m",
    "radius_top_m", "z_min_m", "z_max_m", "point_m",  "normal"};

std::vector<std::string> with(std::vector<std::string> keys,
                              std::initializer_list<const char*> more) {
  keys.insert(keys.end(), more.begin(), more.end());
  return keys;
}

// The law's keys read from [material], as in the JSON of `concal fit`.
analytic::RheologyLaw<double> read_law(TableReader& m) {
  const std::string name = m.string("model", "newtonian");
  const auto kind = analytic::model_kind_from_string(name);
  if (!kind) {
    m.fail(m.get("model"), "model",
           fmt::format("unknown model '{}'; use newtonian, bingham, herschel-bulkley, "
                       "modified-bingham, hbp or bi-viscosity",
                       name));
  }
  analytic::RheologyLaw<double> law;
  law.kind = *kind;
  // The keys are the law's own parameter list (src/analytic), so scenes and fit results agree.
  for (const analytic::ParamInfo& p : analytic::parameter_list(*kind)) {
    const std::string key(p.key);
    // HBP's flow index defaults to 1 (Bingham–Papanastasiou, as the seed uses it).
    const double value =
        (*kind == analytic::ModelKind::hbp && key == "n") ? m.number(key, 1.0) : m.number(key);
    analytic::set_parameter(law, key, value);
  }
  law.shear_rate_floor_s = m.number("shear_rate_floor_s", analytic::kShearRateFloor_s);
  try {
    analytic::validate(law);
  } catch (const InvalidParameter& e) {
    m.fail(m.get("model"), "model", e.what());
  }
  return law;
}

Shape read_shape(TableReader& t, bool wall) {
  Shape s;
  const std::string kind = t.string("shape");
  if (kind == "box") {
    s.kind = ShapeKind::box;
    s.min_m = t.vec3("min_m");
    s.max_m = t.vec3("max_m");
  } else if (kind == "cylinder" || kind == "cone") {
    s.kind = kind == "cylinder" ? ShapeKind::cylinder : ShapeKind::cone;
    s.center_m = t.vec3("center_m");
    if (s.kind == ShapeKind::cylinder) {
      s.radius_bottom_m = s.radius_top_m = t.positive("radius_m");
    } else {
      s.radius_bottom_m = t.positive("radius_bottom_m");
      s.radius_top_m = t.positive("radius_top_m");
    }
    s.z_min_m = t.number("z_min_m");
    s.z_max_m = t.number("z_max_m");
    if (!(s.z_max_m > s.z_min_m)) t.fail(t.get("z_max_m"), "z_max_m", "must exceed z_min_m");
  } else if (kind == "plane" && wall) {
    s.kind = ShapeKind::plane;
    s.point_m = t.vec3("point_m");
    s.normal = t.vec3("normal");
    const double norm = std::sqrt(s.normal[0] * s.normal[0] + s.normal[1] * s.normal[1] +
                                  s.normal[2] * s.normal[2]);
    if (!(norm > 0)) t.fail(t.get("normal"), "normal", "must not be zero");
    for (double& c : s.normal) c /= norm;
  } else {
    t.fail(t.get("shape"), "shape",
           fmt::format("unknown shape '{}'; use box, cylinder or cone{}", kind,
                       wall ? " (or plane, for walls)" : ""));
  }
  if (s.kind == ShapeKind::box) {
    for (int a = 0; a < 3; ++a) {
      if (s.max_m[a] < s.min_m[a])
        t.fail(t.get("max_m"), "max_m", "must be >= min_m on every axis");
    }
  }
  if (wall) {
    s.layers = static_cast<int>(t.integer("layers", 3));
    if (s.layers < 1 || s.layers > 10) t.fail(t.get("layers"), "layers", "must be 1..10");
  }
  return s;
}

Motion read_motion(TableReader& t) {
  Motion m;
  const std::string kind = t.string("type", "fixed");
  if (kind == "fixed") {
    m.kind = MotionKind::fixed;
  } else if (kind == "translate") {
    m.kind = MotionKind::translate;
    if (const toml::array* table = t.array("table")) {
      for (const auto& row : *table) {
        const toml::array* r = row.as_array();
        std::array<double, 4> v{};
        bool ok = r && r->size() == 4;
        for (std::size_t i = 0; ok && i < 4; ++i) {
          const auto x = (*r)[i].value<double>();
          ok = x && std::isfinite(*x);
          if (ok) v[i] = *x;
        }
        if (!ok) t.fail(&row, "table", "rows must be [time_s, vx_ms, vy_ms, vz_ms]");
        if (!m.table.empty() && !(v[0] > m.table.back().time_s)) {
          t.fail(&row, "table", "times must increase from row to row");
        }
        m.table.push_back({v[0], {v[1], v[2], v[3]}});
      }
      if (m.table.empty()) t.fail(t.get("table"), "table", "needs at least one row");
    } else {
      m.velocity_ms = t.vec3("velocity_ms");
    }
  } else if (kind == "rotate") {
    m.kind = MotionKind::rotate;
    m.axis_point_m = t.vec3("axis_point_m");
    m.axis = t.vec3("axis", Vec{0, 0, 1});
    const double norm =
        std::sqrt(m.axis[0] * m.axis[0] + m.axis[1] * m.axis[1] + m.axis[2] * m.axis[2]);
    if (!(norm > 0)) t.fail(t.get("axis"), "axis", "must not be zero");
    for (double& c : m.axis) c /= norm;
    m.omega_rads = t.number("omega_rads");
  } else {
    t.fail(t.get("type"), "type",
           fmt::format("unknown motion '{}'; use fixed, translate or rotate", kind));
  }
  m.start_s = t.number("start_s", 0.0);
  m.stop_s = t.number("stop_s", std::numeric_limits<double>::infinity());
  t.finish();
  return m;
}

}  // namespace

Scene parse_scene(const std::string& text, const std::string& source) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}:{}:{}: {}", source, e.source().begin.line,
                                 e.source().begin.column, e.description()));
  }
  Scene scene;
  scene.source = source;
  TableReader top(root, source, "", {"simulation", "domain", "material", "fluid", "wall"});

  const toml::table* sim = top.table("simulation");
  if (!sim) top.fail(nullptr, "simulation", "table is required");
  {
    TableReader t(*sim, source, "simulation",
                  {"dimension",
                   "particle_spacing_m",
                   "smoothing_factor",
                   "end_time_s",
                   "output_interval_s",
                   "cfl",
                   "max_dt_s",
                   "max_steps",
                   "cells_per_support",
                   "gravity_ms2",
                   "viscosity_integration",
                   "cg_tolerance",
                   "picard_tolerance",
                   "picard_max_iterations",
                   "cg_floor_c0",
                   "picard_floor_c0",
                   "position_jitter",
                   "wall_contact",
                   "force_evaluations_per_step",
                   "neighbour_lanes",
                   "neighbour_list",
                   "neighbour_skin",
                   "packed_neighbours",
                   "store_viscous_coefficients"});
    const long dimension = t.integer("dimension", 3);
    if (dimension != 2 && dimension != 3) t.fail(t.get("dimension"), "dimension", "must be 2 or 3");
    scene.dimension = static_cast<int>(dimension);
    scene.particle_spacing_m = t.positive("particle_spacing_m");
    scene.smoothing_factor = t.positive("smoothing_factor", 1.2);
    scene.end_time_s = t.positive("end_time_s");
    scene.output_interval_s = t.positive("output_interval_s", scene.end_time_s / 10);
    scene.cfl = t.positive("cfl", 0.2);
    scene.max_dt_s = t.positive("max_dt_s", scene.max_dt_s);
    scene.max_steps = t.integer("max_steps", scene.max_steps);
    const long cells = t.integer("cells_per_support", 0);
    if (cells < 0 || cells > 3) {
      t.fail(t.get("cells_per_support"), "cells_per_support",
             "must be 0 (the backend's choice), 1 (cells of 2h), 2 (cells of h) or 3 (cells of "
             "2h/3)");
    }
    scene.cells_per_support = static_cast<int>(cells);
    scene.gravity_ms2 = t.vec3("gravity_ms2", Vec{0, 0, 0});
    const std::string integration = t.string("viscosity_integration", "auto");
    if (integration == "auto") {
      scene.viscosity_integration = ViscosityIntegration::automatic;
    } else if (integration == "explicit") {
      scene.viscosity_integration = ViscosityIntegration::explicit_euler;
    } else if (integration == "implicit") {
      scene.viscosity_integration = ViscosityIntegration::implicit;
    } else {
      t.fail(t.get("viscosity_integration"), "viscosity_integration",
             fmt::format("'{}' is not one of auto, explicit, implicit", integration));
    }
    scene.implicit.cg_tolerance = t.positive("cg_tolerance", scene.implicit.cg_tolerance);
    scene.implicit.picard_tolerance = t.positive("picard_tolerance", 1e-4);
    const long picard_max =
        t.integer("picard_max_iterations", scene.implicit.picard_max_iterations);
    if (picard_max < 1) {
      t.fail(t.get("picard_max_iterations"), "picard_max_iterations", "must be at least 1");
    }
    scene.implicit.picard_max_iterations = static_cast<int>(picard_max);
    scene.implicit.cg_floor_c0 = t.positive("cg_floor_c0", scene.implicit.cg_floor_c0);
    scene.implicit.picard_floor_c0 = t.positive("picard_floor_c0", scene.implicit.picard_floor_c0);
    scene.position_jitter = t.number("position_jitter", 0.0);
    if (!(scene.position_jitter >= 0 && scene.position_jitter < 0.25)) {
      t.fail(t.get("position_jitter"), "position_jitter",
             "must be in [0, 0.25) (a fraction of the particle spacing)");
    }
    scene.wall_contact = t.boolean("wall_contact", true);
    const long evaluations =
        t.integer("force_evaluations_per_step", Scene{}.force_evaluations_per_step);
    if (evaluations != 1 && evaluations != 2) {
      t.fail(t.get("force_evaluations_per_step"), "force_evaluations_per_step",
             "must be 1 (the predictor reuses the last step's forces) or 2 (symplectic)");
    }
    scene.force_evaluations_per_step = static_cast<int>(evaluations);
    const long lanes = t.integer("neighbour_lanes", 0);
    if (lanes != 0 && lanes != 1 && lanes != 2 && lanes != 4 && lanes != 8) {
      t.fail(t.get("neighbour_lanes"), "neighbour_lanes",
             "must be 0 (chosen from the fluid count), 1, 2, 4 or 8 (threads per particle on the "
             "GPU)");
    }
    scene.neighbour_lanes = static_cast<int>(lanes);
    scene.neighbour_list = t.boolean("neighbour_list", true);
    scene.neighbour_skin = t.number("neighbour_skin", Scene{}.neighbour_skin);
    scene.store_viscous_coefficients = t.boolean("store_viscous_coefficients", true);
    if (t.get("packed_neighbours")) {
      scene.packed_neighbours = t.boolean("packed_neighbours", false) ? 1 : 0;
    }
    if (!(scene.neighbour_skin >= 0 && scene.neighbour_skin <= 1)) {
      t.fail(t.get("neighbour_skin"), "neighbour_skin",
             "must be in [0, 1] (a fraction of the kernel support 2h; 0: a new list every sort)");
    }
    t.finish();
  }

  const toml::table* domain = top.table("domain");
  if (!domain) top.fail(nullptr, "domain", "table is required");
  {
    TableReader t(*domain, source, "domain", {"min_m", "max_m", "periodic"});
    scene.domain_min_m = t.vec3("min_m");
    scene.domain_max_m = t.vec3("max_m");
    if (const toml::array* periodic = t.array("periodic")) {
      for (const auto& axis : *periodic) {
        const auto name = axis.value<std::string>();
        if (!name || (*name != "x" && *name != "y" && *name != "z")) {
          t.fail(t.get("periodic"), "periodic", "must list axes as \"x\", \"y\" or \"z\"");
        }
        scene.periodic[static_cast<std::size_t>((*name)[0] - 'x')] = true;
      }
    }
    t.finish();
  }

  const toml::table* material = top.table("material");
  if (!material) top.fail(nullptr, "material", "table is required");
  {
    TableReader t(
        *material, source, "material",
        {"density_kgm3", "sound_speed_ms", "sound_speed_factor", "reference_speed_ms",
         "artificial_viscosity", "density_diffusion", "inviscid", "model", "mu_Pas", "tau_y_Pa",
         "mu_p_Pas", "K_Pasn", "n", "m_s", "mu_max_Pas", "c_Pas2", "shear_rate_floor_s"});
    Material& m = scene.material;
    m.density_kgm3 = t.positive("density_kgm3");
    if (auto c = t.optional_number("sound_speed_ms")) {
      if (!(*c > 0)) t.fail(t.get("sound_speed_ms"), "sound_speed_ms", "must be > 0");
      m.sound_speed_ms = *c;
    } else {
      const double factor = t.positive("sound_speed_factor", 10.0);
      const double reference = t.positive("reference_speed_ms");
      m.sound_speed_ms = factor * reference;
    }
    m.artificial_viscosity = t.number("artificial_viscosity", 0.0);
    m.density_diffusion = t.number("density_diffusion", 0.1);
    m.inviscid = t.boolean("inviscid", false);
    if (m.artificial_viscosity < 0)
      t.fail(t.get("artificial_viscosity"), "artificial_viscosity", "must be >= 0");
    if (m.density_diffusion < 0 || m.density_diffusion > 1) {
      t.fail(t.get("density_diffusion"), "density_diffusion", "must be in [0, 1]");
    }
    if (!m.inviscid) {
      m.law = read_law(t);
    } else {
      t.get("model");
    }
    t.finish();
  }

  if (const toml::array* fluids = top.array("fluid")) {
    int index = 0;
    for (const auto& node : *fluids) {
      if (!node.is_table()) top.fail(&node, "fluid", "entries must be tables ([[fluid]])");
      TableReader t(*node.as_table(), source, fmt::format("fluid[{}]", index++), kShapeKeys);
      scene.fluid.push_back(read_shape(t, false));
      t.finish();
    }
  }
  if (const toml::array* walls = top.array("wall")) {
    int index = 0;
    for (const auto& node : *walls) {
      if (!node.is_table()) top.fail(&node, "wall", "entries must be tables ([[wall]])");
      TableReader t(*node.as_table(), source, fmt::format("wall[{}]", index),
                    with(kShapeKeys, {"name", "layers", "motion", "slip", "remove_when_clear"}));
      Wall w;
      w.name = t.string("name", fmt::format("wall{}", index));
      w.slip = t.boolean("slip", false);
      w.remove_when_clear = t.boolean("remove_when_clear", false);
      w.shape = read_shape(t, true);
      if (const toml::table* motion = t.table("motion")) {
        TableReader mt(
            *motion, source, fmt::format("wall[{}].motion", index),
            {"type", "velocity_ms", "axis_point_m", "axis", "omega_rads", "start_s", "stop_s"});
        w.motion = read_motion(mt);
      }
      t.finish();
      scene.walls.push_back(w);
      ++index;
    }
  }
  top.finish();
  try {
    validate(scene);
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}: {}", source, e.what()));
  }
  return scene;
}

Scene load_scene(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("{}: cannot open the scene file", path));
  std::stringstream buffer;
  buffer << in.rdbuf();
  return parse_scene(buffer.str(), path);
}

void validate(const Scene& s) {
  auto fail = [](const std::string& problem) { throw InputError(problem); };
  if (s.fluid.empty()) fail("the scene has no [[fluid]] region");
  // The values a command line may override after load are checked here again.
  if (!(std::isfinite(s.particle_spacing_m) && s.particle_spacing_m > 0)) {
    fail(fmt::format("simulation: particle_spacing_m {} must be > 0", s.particle_spacing_m));
  }
  // h below dp leaves a particle a handful of neighbours (the sums stop being integrals); above
  // 4 dp the neighbour count (~(2h/dp)³) costs memory and time for no accuracy the scenes need.
  const double h_over_dp = s.smoothing_length_m() / s.particle_spacing_m;
  if (!(h_over_dp >= 1.0 && h_over_dp <= 4.0)) {
    fail(fmt::format(
        "simulation: smoothing_factor {} gives h = {:.3g} dp; it must give h in [1, 4] dp "
        "(smoothing_factor in [{:.3g}, {:.3g}] in {}-D)",
        s.smoothing_factor, h_over_dp, 1.0 / std::sqrt(double(s.dimension)),
        4.0 / std::sqrt(double(s.dimension)), s.dimension));
  }
  // The symplectic step's acoustic bound is about 0.4–0.5 (docs/solver.md, "Time step").
  if (!(s.cfl > 0 && s.cfl <= 1)) fail(fmt::format("simulation: cfl {} must be in (0, 1]", s.cfl));
  if (!(std::isfinite(s.end_time_s) && s.end_time_s > 0)) {
    fail(fmt::format("simulation: end_time_s {} must be > 0", s.end_time_s));
  }
  if (!(std::isfinite(s.material.density_kgm3) && s.material.density_kgm3 > 0)) {
    fail(fmt::format("material: density_kgm3 {} must be > 0", s.material.density_kgm3));
  }
  if (!(s.position_jitter >= 0 && s.position_jitter < 0.25)) {
    fail(fmt::format("simulation: position_jitter {} must be in [0, 0.25)", s.position_jitter));
  }
  const double support = 2 * s.smoothing_length_m();
  for (int a = 0; a < 3; ++a) {
    const bool flat = s.dimension == 2 && a == 1;
    const double length = s.domain_max_m[a] - s.domain_min_m[a];
    if (!flat && !(length > 0))
      fail(fmt::format("domain: max_m must exceed min_m along {}", "xyz"[a]));
    if (s.periodic[a] && flat) fail("domain: a 2-D scene cannot be periodic in y");
    if (s.periodic[a] && length < 3 * support) {
      fail(
          fmt::format("domain: the periodic length along {} ({} m) must be at least 3 kernel "
                      "supports ({} m) for the neighbour search",
                      "xyz"[a], length, 3 * support));
    }
  }
  if (s.dimension == 2 && s.gravity_ms2[1] != 0)
    fail("gravity_ms2: a 2-D scene lives in x-z; y must be 0");
  if (!(s.material.sound_speed_ms > 0)) fail("material: sound speed must be > 0");
}

}  // namespace concal::solver
