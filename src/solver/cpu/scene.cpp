#include "concal/solver/scene.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <numbers>
#include <set>
#include <sstream>

#include "concal/analytic/errors.hpp"
#include "concal/analytic/files.hpp"
#include "concal/analytic/toml_text.hpp"
#include "concal/solver/scene_schema.hpp"

namespace concal::solver {

std::vector<analytic::ClumpSphere> Aggregate::world_spheres() const {
  std::vector<analytic::ClumpSphere> out;
  for (const auto& sp : body_clump().spheres) {
    const analytic::Point3 r = analytic::rotated(orientation, sp.center_m);
    out.push_back({{center_m[0] + r[0], center_m[1] + r[1], center_m[2] + r[2]}, sp.radius_m});
  }
  return out;
}

double Shape::radius_at(double z) const {
  if (kind == ShapeKind::cylinder || kind == ShapeKind::vane || kind == ShapeKind::disc) {
    return radius_bottom_m;
  }
  const double span = z_max_m - z_min_m;
  const double t = span > 0 ? std::clamp((z - z_min_m) / span, 0.0, 1.0) : 0.0;
  return radius_bottom_m + t * (radius_top_m - radius_bottom_m);
}

void Shape::bounds(double grow_m, Vec* lo, Vec* hi) const {
  if (kind == ShapeKind::box) {
    *lo = min_m;
    *hi = max_m;
    return;
  }
  const double r = std::max(radius_bottom_m, radius_top_m) + grow_m;
  *lo = {center_m[0] - r, center_m[1] - r, z_min_m};
  *hi = {center_m[0] + r, center_m[1] + r, z_max_m};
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

// "a, b or c"
std::string listed(const std::vector<std::string>& values) {
  std::string out;
  for (std::size_t k = 0; k < values.size(); ++k) {
    out += (k == 0 ? "" : k + 1 == values.size() ? " or " : ", ") + values[k];
  }
  return out;
}

// Reads one table of a scene file by its section of the schema (scene_schema.hpp) into `object`.
class SectionReader {
 public:
  SectionReader(const toml::table& table, const SectionSpec& section, std::string source,
                std::string where)
      : table_(table), section_(section), source_(std::move(source)), where_(std::move(where)) {}

  [[noreturn]] void fail(const toml::node* node, const std::string& key,
                         const std::string& problem) const {
    const auto line = node ? node->source().begin.line : table_.source().begin.line;
    throw InputError(fmt::format("{}:{}: {}{}: {}", source_, line,
                                 where_.empty() ? "" : where_ + ".", key, problem));
  }
  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    fail(table_.get(key), key, problem);
  }
  const toml::node* node(const std::string& key) const { return table_.get(key); }
  bool given(const std::string& key) const { return table_.contains(key); }

  // Every key of the table: unknown ones refused first (with the nearest key, or the table the
  // key belongs in), then each known one read in the schema's order, where it applies.
  void read(void* object, const std::function<void*(const KeySpec&)>& child = {}) {
    for (auto&& [name_view, value] : table_) {
      const std::string name(name_view.str());
      if (find(name)) continue;
      fail(&value, name, unknown_key_problem(name));
    }
    for (const KeySpec& k : section_.keys) {
      const toml::node* n = table_.get(k.key);
      const bool applies = holds(k.applies, object);
      if (!n) {
        if (applies && holds(k.required, object)) fail(nullptr, k.key, "is required");
        continue;
      }
      if (!applies) {
        fail(n, k.key,
             fmt::format("is not used here ({} only; here {} = {}); remove it or check the {}",
                         k.applies.describe(), k.applies.key, value_of(k.applies.key, object),
                         k.applies.key));
      }
      if (k.type == KeyType::table) {
        if (!n->is_table()) fail(n, k.key, "must be a table");
        if (child) {
          SectionReader sub(*n->as_table(), scene_section(section_.name + "." + k.key), source_,
                            (where_.empty() ? "" : where_ + ".") + k.key);
          sub.read(child(k));
        }
        continue;
      }
      k.store(object, value(k, *n, object));
    }
  }

 private:
  const KeySpec* find(const std::string& name) const {
    for (const KeySpec& k : section_.keys) {
      if (k.key == name) return &k;
    }
    return nullptr;
  }

  std::string unknown_key_problem(const std::string& name) const {
    std::string best;
    std::size_t best_distance = 4;
    for (const KeySpec& k : section_.keys) {
      const std::size_t d = edit_distance(name, k.key);
      if (d < best_distance) {
        best_distance = d;
        best = k.key;
      }
    }
    if (!best.empty()) return fmt::format("unknown key (did you mean '{}'?)", best);
    for (const SectionSpec& other : scene_schema()) {
      if (other.name == section_.name) continue;
      for (const KeySpec& k : other.keys) {
        if (k.key == name) {
          return fmt::format("unknown key here; it belongs in {}",
                             other.array ? "[[" + other.name + "]]" : "[" + other.name + "]");
        }
      }
    }
    return "unknown key";
  }

  // The value a choice key has in this table: given, else its default.
  std::string value_of(std::string_view key, const void* object) const {
    const std::string name(key);
    if (const toml::node* n = table_.get(name)) {
      if (auto v = n->value<std::string>()) return *v;
    }
    const KeySpec* k = find(name);
    return k ? k->show(object) : std::string();
  }

  bool holds(const KeyCondition& c, const void* object) const {
    if (c.kind != KeyCondition::Kind::when) return c.kind == KeyCondition::Kind::always;
    const std::string v = value_of(c.key, object);
    return std::find(c.values.begin(), c.values.end(), v) != c.values.end();
  }

  void check_range(const KeySpec& k, const toml::node& n, double v) const {
    const KeyRange& r = k.range;
    const bool low = r.min_open ? v > r.min : v >= r.min;
    const bool high = r.max_open ? v < r.max : v <= r.max;
    if (low && high) return;
    const bool lo = std::isfinite(r.min), hi = std::isfinite(r.max);
    if (lo && hi) {
      fail(&n, k.key,
           fmt::format("must be in {}{}, {}{} (got {})", r.min_open ? "(" : "[", r.min, r.max,
                       r.max_open ? ")" : "]", v));
    }
    if (lo)
      fail(&n, k.key, fmt::format("must be {} {} (got {})", r.min_open ? ">" : ">=", r.min, v));
    fail(&n, k.key, fmt::format("must be {} {} (got {})", r.max_open ? "<" : "<=", r.max, v));
  }

  KeyValue value(const KeySpec& k, const toml::node& n, const void* object) const {
    KeyValue v;
    switch (k.type) {
      case KeyType::number: {
        const auto x = n.value<double>();
        if (!x || n.is_boolean()) fail(&n, k.key, "must be a number");
        if (!std::isfinite(*x)) fail(&n, k.key, "must be a finite number");
        check_range(k, n, *x);
        v.number = *x;
        break;
      }
      case KeyType::integer: {
        const auto x = n.value_exact<int64_t>();
        if (!x) fail(&n, k.key, "must be an integer");
        if (!k.choices.empty()) {
          const std::string text = std::to_string(*x);
          if (std::find(k.choices.begin(), k.choices.end(), text) == k.choices.end()) {
            fail(&n, k.key, fmt::format("must be {} (got {})", listed(k.choices), *x));
          }
        }
        check_range(k, n, static_cast<double>(*x));
        v.integer = static_cast<long>(*x);
        break;
      }
      case KeyType::boolean: {
        // value_exact: value<bool>() would also read an integer (wall_contact = 1) as a boolean.
        const auto x = n.value_exact<bool>();
        if (!x) fail(&n, k.key, "must be true or false");
        v.boolean = *x;
        break;
      }
      case KeyType::text: {
        const auto x = n.value<std::string>();
        if (!x) fail(&n, k.key, "must be a string");
        if (!k.choices.empty() &&
            std::find(k.choices.begin(), k.choices.end(), *x) == k.choices.end()) {
          fail(&n, k.key, fmt::format("unknown {} '{}'; use {}", k.key, *x, listed(k.choices)));
        }
        v.text = *x;
        break;
      }
      case KeyType::vec3: {
        const toml::array* a = n.as_array();
        if (!a || a->size() != 3) fail(&n, k.key, "must be an array of 3 numbers [x, y, z]");
        for (std::size_t i = 0; i < 3; ++i) {
          const auto x = (*a)[i].value<double>();
          if (!x || !std::isfinite(*x)) fail(&n, k.key, "must be an array of 3 finite numbers");
          v.vec[i] = *x;
        }
        break;
      }
      case KeyType::axes: {
        const toml::array* a = n.as_array();
        if (!a) fail(&n, k.key, "must be an array of axis names");
        for (const auto& axis : *a) {
          const auto name = axis.value<std::string>();
          if (!name || (*name != "x" && *name != "y" && *name != "z")) {
            fail(&n, k.key, "must list axes as \"x\", \"y\" or \"z\"");
          }
          v.axes[static_cast<std::size_t>((*name)[0] - 'x')] = true;
        }
        break;
      }
      case KeyType::rows: {
        // A motion table: [t_s, vx, vy, vz] rows for a translation, [t_s, ω] for a rotation.
        const toml::array* a = n.as_array();
        if (!a) fail(&n, k.key, "must be an array of rows");
        const bool rotation = value_of("type", object) == "rotate";
        const std::size_t width = rotation ? 2 : 4;
        for (const auto& row : *a) {
          const toml::array* r = row.as_array();
          std::vector<double> values;
          bool ok = r && r->size() == width;
          for (std::size_t i = 0; ok && i < width; ++i) {
            const auto x = (*r)[i].value<double>();
            ok = x && std::isfinite(*x);
            if (ok) values.push_back(*x);
          }
          if (!ok) {
            fail(&row, k.key,
                 rotation ? "rows must be [t_s, omega_rads]"
                          : "rows must be [t_s, vx_ms, vy_ms, vz_ms]");
          }
          if (!v.rows.empty() && !(values[0] > v.rows.back()[0])) {
            fail(&row, k.key, "times must increase from row to row");
          }
          v.rows.push_back(std::move(values));
        }
        if (v.rows.empty()) fail(&n, k.key, "needs at least one row");
        break;
      }
      case KeyType::table:
        break;
    }
    return v;
  }

  const toml::table& table_;
  const SectionSpec& section_;
  std::string source_;
  std::string where_;
};

// What the schema's single keys cannot say: the relations between keys of one table.
void check_shape(const SectionReader& t, Shape& s) {
  if (s.kind == ShapeKind::box) {
    for (int a = 0; a < 3; ++a) {
      if (s.max_m[a] < s.min_m[a]) t.fail("max_m", "must be >= min_m on every axis");
    }
  } else if (s.kind == ShapeKind::plane) {
    const double norm = std::sqrt(s.normal[0] * s.normal[0] + s.normal[1] * s.normal[1] +
                                  s.normal[2] * s.normal[2]);
    if (!(norm > 0)) t.fail("normal", "must not be zero");
    for (double& c : s.normal) c /= norm;
  } else if (!(s.z_max_m > s.z_min_m)) {
    t.fail("z_max_m", "must exceed z_min_m");
  }
}

// A vane turns about its own axis: a rotation about another axis would sweep its blades through
// the container as a paddle, which no rheometer does.
void check_vane(const SectionReader& t, const Wall& w, int dimension) {
  if (w.shape.kind != ShapeKind::vane) return;
  if (dimension != 3) t.fail("shape", "a vane needs a 3-D scene");
  const Motion& m = w.motion;
  if (m.kind == MotionKind::translate) t.fail("motion", "a vane rotates (type = \"rotate\")");
  if (m.kind != MotionKind::rotate) return;
  const double off_x = m.axis_point_m[0] - w.shape.center_m[0];
  const double off_y = m.axis_point_m[1] - w.shape.center_m[1];
  if (std::abs(m.axis[0]) > 1e-9 || std::abs(m.axis[1]) > 1e-9 || std::hypot(off_x, off_y) > 1e-9) {
    t.fail("motion",
           "a vane rotates about its own vertical axis (axis = [0, 0, 1] through its "
           "center_m)");
  }
}

void check_motion(const SectionReader& t, Motion& m) {
  const bool table = !m.table.empty();
  if (m.kind == MotionKind::translate && !table && !t.given("velocity_ms")) {
    t.fail("velocity_ms", "is required (or a table)");
  }
  if (m.kind == MotionKind::rotate) {
    if (!table && !t.given("omega_rads")) t.fail("omega_rads", "is required (or a table)");
    const double norm =
        std::sqrt(m.axis[0] * m.axis[0] + m.axis[1] * m.axis[1] + m.axis[2] * m.axis[2]);
    if (!(norm > 0)) t.fail("axis", "must not be zero");
    for (double& c : m.axis) c /= norm;
  }
}

void check_material(const SectionReader& t, Material& m) {
  if (t.given("sound_speed_ms")) {
    for (const char* key : {"sound_speed_factor", "reference_speed_ms"}) {
      if (t.given(key)) t.fail(key, "is not used with sound_speed_ms; give one or the other");
    }
  } else {
    if (!t.given("reference_speed_ms")) {
      t.fail("reference_speed_ms", "is required (or sound_speed_ms)");
    }
    m.sound_speed_ms = m.sound_speed_factor * m.reference_speed_ms;
  }
  if (m.inviscid) return;
  // Each of the model's parameters (HBP's n defaults to 1) is required: the schema says which.
  try {
    analytic::validate(m.law);
  } catch (const InvalidParameter& e) {
    t.fail(t.node("model"), "model", e.what());
  }
}

// A stone that is not a sphere becomes its clump (analytic/stone.hpp), sized to size_m (an STL
// scan without size_m keeps its own), turned by turn_deg about turn_axis from its shape's frame.
void check_aggregate(const SectionReader& t, Aggregate& a, const std::string& source) {
  if (a.shape == StoneKind::sphere) return;
  try {
    if (a.shape == StoneKind::ellipsoid) {
      a.clump = analytic::ellipsoid_clump(analytic::semi_axes_for(a.elongation, a.flatness));
    } else if (a.shape == StoneKind::polyhedron) {
      a.clump = analytic::polyhedron_clump(analytic::semi_axes_for(a.elongation, a.flatness),
                                           a.vertices, static_cast<std::uint64_t>(a.shape_seed));
    } else {
      const auto slash = source.find_last_of('/');
      const std::string path =
          a.stl_file.empty() || a.stl_file.front() == '/' || slash == std::string::npos
              ? a.stl_file
              : source.substr(0, slash + 1) + a.stl_file;
      a.clump = analytic::mesh_clump(analytic::read_stl(path, a.stl_unit_m));
    }
  } catch (const InvalidParameter& e) {
    t.fail("shape", e.what());
  } catch (const InputError& e) {
    t.fail("stl_file", e.what());
  }
  const bool own_size = a.shape == StoneKind::stl && !t.given("size_m");
  if (!own_size) a.clump = analytic::sized(a.clump, a.size_m);
  a.size_m = a.clump.intermediate_m();
  a.radius_m = a.clump.bounding_radius_m;
  const double norm = std::sqrt(a.turn_axis[0] * a.turn_axis[0] + a.turn_axis[1] * a.turn_axis[1] +
                                a.turn_axis[2] * a.turn_axis[2]);
  if (!(norm > 0)) t.fail("turn_axis", "must not be zero");
  const double half = 0.5 * a.turn_deg * std::numbers::pi / 180;
  const std::array<double, 4> turn{std::cos(half), std::sin(half) * a.turn_axis[0] / norm,
                                   std::sin(half) * a.turn_axis[1] / norm,
                                   std::sin(half) * a.turn_axis[2] / norm};
  a.orientation = analytic::quaternion_product(turn, a.clump.principal_to_shape);
}

}  // namespace

Scene parse_scene(const std::string& text, const std::string& source) {
  const toml::table root = parse_toml(text, source);
  Scene scene;
  scene.source = source;
  // The tables of the file against the schema's sections.
  for (auto&& [name_view, node] : root) {
    const std::string name(name_view.str());
    const auto& sections = scene_schema();
    const bool known = std::any_of(sections.begin(), sections.end(),
                                   [&](const SectionSpec& s) { return s.name == name; });
    if (!known || name == "wall.motion") {
      std::string best;
      for (const auto& s : sections) {
        if (s.name.find('.') == std::string::npos && edit_distance(name, s.name) < 3) best = s.name;
      }
      throw InputError(fmt::format("{}:{}: {}: unknown table{}", source, node.source().begin.line,
                                   name,
                                   best.empty() ? "" : fmt::format(" (did you mean '{}'?)", best)));
    }
  }
  auto table_of = [&](const SectionSpec& section) -> const toml::table* {
    const toml::node* node = root.get(section.name);
    if (!node) {
      if (section.required) {
        throw InputError(fmt::format("{}:1: {}: table is required", source, section.name));
      }
      return nullptr;
    }
    if (!node->is_table()) {
      throw InputError(fmt::format("{}:{}: {}: must be a table ([{}])", source,
                                   node->source().begin.line, section.name, section.name));
    }
    return node->as_table();
  };
  for (const char* name : {"simulation", "solver", "domain"}) {
    const SectionSpec& section = scene_section(name);
    if (const toml::table* t = table_of(section))
      SectionReader(*t, section, source, name).read(&scene);
  }
  if (!root.contains("simulation") ||
      !root["simulation"].as_table()->contains("output_interval_s")) {
    scene.output_interval_s = scene.end_time_s / 10;
  }
  {
    const SectionSpec& section = scene_section("material");
    const toml::table* t = table_of(section);
    SectionReader reader(*t, section, source, "material");
    reader.read(&scene);
    check_material(reader, scene.material);
  }
  // The arrays of tables: [[fluid]] and [[wall]].
  auto each = [&](const char* name, auto&& read_one) {
    const toml::node* node = root.get(name);
    if (!node) return;
    const toml::array* array = node->as_array();
    if (!array || !array->is_array_of_tables()) {
      throw InputError(fmt::format("{}:{}: {}: entries must be tables ([[{}]])", source,
                                   node->source().begin.line, name, name));
    }
    int index = 0;
    for (const auto& entry : *array) {
      SectionReader reader(*entry.as_table(), scene_section(name), source,
                           fmt::format("{}[{}]", name, index));
      read_one(reader, index++);
    }
  };
  each("fluid", [&](SectionReader& reader, int) {
    Shape shape;
    reader.read(&shape);
    check_shape(reader, shape);
    scene.fluid.push_back(shape);
  });
  each("wall", [&](SectionReader& reader, int index) {
    Wall wall;
    wall.name = fmt::format("wall{}", index);
    bool moving = false;
    reader.read(&wall, [&](const KeySpec&) {
      moving = true;
      return static_cast<void*>(&wall.motion);
    });
    check_shape(reader, wall.shape);
    if (moving) {
      SectionReader motion(*reader.node("motion")->as_table(), scene_section("wall.motion"), source,
                           fmt::format("wall[{}].motion", index));
      check_motion(motion, wall.motion);
    }
    check_vane(reader, wall, scene.dimension);
    scene.walls.push_back(wall);
  });
  each("aggregate", [&](SectionReader& reader, int index) {
    Aggregate piece;
    piece.name = fmt::format("aggregate{}", index);
    reader.read(&piece);
    check_aggregate(reader, piece, source);
    scene.aggregates.push_back(piece);
  });
  try {
    validate(scene);
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}: {}", source, e.what()));
  }
  return scene;
}

Scene load_scene(const std::string& path) {
  return parse_scene(read_file(path, "the scene file"), path);
}

void validate(const Scene& s) {
  auto fail = [](const std::string& problem) { throw InputError(problem); };
  if (s.fluid.empty()) fail("the scene has no [[fluid]] region");
  for (const Wall& w : s.walls) {
    const bool thickness = w.lubrication.thickness_m > 0,
               viscosity = w.lubrication.viscosity_Pas > 0;
    if (thickness != viscosity) {
      fail(
          fmt::format("wall '{}': a lubrication layer needs both lubrication_layer_m and "
                      "lubrication_viscosity_Pas; give the other one or neither",
                      w.name));
    }
    if (thickness && w.slip) {
      fail(
          fmt::format("wall '{}': slip = true and a lubrication layer say two different things; "
                      "keep one (free slip, or the layer's traction)",
                      w.name));
    }
    if (w.shape.rings && s.dimension != 3) {
      fail(
          fmt::format("wall '{}': rings = true places particles on rings about a vertical axis, "
                      "which needs dimension = 3; leave rings out in 2-D",
                      w.name));
    }
  }
  for (std::size_t k = 0; k < s.aggregates.size(); ++k) {
    const Aggregate& a = s.aggregates[k];
    const double r = a.shape == StoneKind::sphere ? a.radius_m : 0.5 * a.size_m;
    const double smallest = kSmallestAggregateRadiusDp * s.particle_spacing_m;
    if (r < smallest) {
      fail(
          fmt::format("aggregate[{}]: {} {} m is under {} particle spacings ({} m); use a finer "
                      "particle spacing",
                      k, a.shape == StoneKind::sphere ? "radius_m" : "half its size_m", r,
                      kSmallestAggregateRadiusDp, smallest));
    }
    if (s.dimension != 3) fail(fmt::format("aggregate[{}]: aggregate needs a 3-D scene", k));
    for (const auto& sp : a.world_spheres()) {
      const auto& c = sp.center_m;
      for (int d = 0; d < 3; ++d) {
        const auto i = std::size_t(d);
        if (c[i] - sp.radius_m < s.domain_min_m[i] || c[i] + sp.radius_m > s.domain_max_m[i]) {
          fail(
              fmt::format("aggregate[{}]: the stone (centre [{}, {}, {}], reaching {} m) "
                          "reaches out of the domain",
                          k, a.center_m[0], a.center_m[1], a.center_m[2], a.radius_m));
        }
      }
    }
  }
  // Pieces that start inside each other would meet with the whole overlap's Hertz force at once.
  // Sorted along x, each is compared with those whose bounding spheres can reach it, sphere by
  // sphere of their clumps.
  std::vector<std::size_t> by_x(s.aggregates.size());
  for (std::size_t k = 0; k < by_x.size(); ++k) by_x[k] = k;
  std::sort(by_x.begin(), by_x.end(), [&](std::size_t a, std::size_t b) {
    return s.aggregates[a].center_m[0] - s.aggregates[a].radius_m <
           s.aggregates[b].center_m[0] - s.aggregates[b].radius_m;
  });
  for (std::size_t u = 0; u < by_x.size(); ++u) {
    const Aggregate& a = s.aggregates[by_x[u]];
    for (std::size_t v = u + 1; v < by_x.size(); ++v) {
      const Aggregate& b = s.aggregates[by_x[v]];
      if (b.center_m[0] - b.radius_m > a.center_m[0] + a.radius_m) break;
      double overlap = 0;
      for (const auto& p : a.world_spheres()) {
        for (const auto& q : b.world_spheres()) {
          const double d = std::hypot(p.center_m[0] - q.center_m[0], p.center_m[1] - q.center_m[1],
                                      p.center_m[2] - q.center_m[2]);
          overlap = std::max(overlap, p.radius_m + q.radius_m - d);
        }
      }
      if (overlap > 0) {
        fail(
            fmt::format("aggregate[{}] and aggregate[{}] overlap by {:.3g} m at the start; move "
                        "them apart",
                        std::min(by_x[u], by_x[v]), std::max(by_x[u], by_x[v]), overlap));
      }
    }
  }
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
  const auto& law = s.material.law;
  const struct {
    const char* key;
    double value, largest;
  } magnitudes[] = {{"tau_y_Pa", law.tau_y_Pa, kLargestYieldStress_Pa},
                    {"mu_p_Pas, mu_Pas or K_Pasn", law.mu, kLargestViscosity_Pas},
                    {"mu_max_Pas", law.mu_max_Pas, kLargestPlateauViscosity_Pas}};
  for (const auto& m : magnitudes) {
    if (m.value > m.largest) {
      fail(
          fmt::format("material: {} {:g} is above the {:g} the solver represents (fresh "
                      "concrete: τy below ~1e4 Pa, viscosities below ~1e3 Pa·s)",
                      m.key, m.value, m.largest));
    }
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
  // Paste outside the domain leaves it on the first step: a slump of what is left would be
  // garbage. Half a spacing of slack for regions that end on the domain's faces.
  for (std::size_t i = 0; i < s.fluid.size(); ++i) {
    Vec lo, hi;
    s.fluid[i].bounds(0.0, &lo, &hi);
    for (int a = 0; a < 3; ++a) {
      if (s.dimension == 2 && a == 1) continue;
      const double slack = 0.5 * s.particle_spacing_m;
      if (lo[a] < s.domain_min_m[a] - slack || hi[a] > s.domain_max_m[a] + slack) {
        fail(
            fmt::format("fluid[{}]: spans {} = [{:.4g}, {:.4g}] m, outside the domain's [{:.4g}, "
                        "{:.4g}] m; move the region or enlarge [domain]",
                        i, "xyz"[a], lo[a], hi[a], s.domain_min_m[a], s.domain_max_m[a]));
      }
    }
  }
  if (s.dimension == 2 && s.gravity_ms2[1] != 0)
    fail("gravity_ms2: a 2-D scene lives in x-z; y must be 0");
  if (!(s.material.sound_speed_ms > 0)) fail("material: sound speed must be > 0");
}

}  // namespace concal::solver
