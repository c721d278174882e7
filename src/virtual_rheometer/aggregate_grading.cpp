#include "concal/virtual_rheometer/aggregate_grading.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <unordered_map>

#include "concal/analytic/errors.hpp"
#include "concal/analytic/files.hpp"
#include "concal/analytic/toml_text.hpp"
#include "concal/solver/stages/dem_walls.hpp"

namespace concal::virtual_rheometer {

namespace {

[[noreturn]] void fail(const std::string& source, long line, const std::string& problem) {
  throw InputError(fmt::format("{}:{}: {}", source, line, problem));
}

std::vector<double> numbers(const toml::node& node, const std::string& source, const char* key) {
  const auto line = static_cast<long>(node.source().begin.line);
  const toml::array* array = node.as_array();
  if (!array) fail(source, line, fmt::format("{} must be a list of numbers", key));
  std::vector<double> out;
  for (const auto& v : *array) {
    const auto x = v.value<double>();
    if (!x || !std::isfinite(*x)) fail(source, line, fmt::format("{} must hold numbers", key));
    out.push_back(*x);
  }
  return out;
}

// The grading's stone templates, each of unit intermediate dimension.
template <class LineOf>
void build_templates(Grading& g, const std::string& source, LineOf line_of) {
  using solver::StoneKind;
  const solver::Aggregate& m = g.material;
  if (g.shape == StoneKind::stl && g.stl_files.empty()) {
    fail(source, line_of("shape"), "shape = \"stl\" needs stl_files (the scans, one per template)");
  }
  if (g.shape != StoneKind::stl && !g.stl_files.empty()) {
    fail(source, line_of("stl_files"), "stl_files apply to shape = \"stl\"");
  }
  try {
    if (g.shape == StoneKind::ellipsoid) {
      g.templates = {analytic::sized(
          analytic::ellipsoid_clump(analytic::semi_axes_for(m.elongation, m.flatness)), 1.0)};
    } else if (g.shape == StoneKind::polyhedron) {
      for (int k = 1; k <= g.template_count; ++k) {
        g.templates.push_back(analytic::sized(
            analytic::polyhedron_clump(analytic::semi_axes_for(m.elongation, m.flatness),
                                       m.vertices, static_cast<std::uint64_t>(k)),
            1.0));
      }
    } else if (g.shape == StoneKind::stl) {
      for (const std::string& file : g.stl_files) {
        g.templates.push_back(
            analytic::sized(analytic::mesh_clump(analytic::read_stl(file, 1.0)), 1.0));
      }
    }
  } catch (const InvalidParameter& e) {
    fail(source, line_of("shape"), e.what());
  }
}

}  // namespace

Grading parse_grading(const std::string& text, const std::string& source) {
  const toml::table table = parse_toml(text, source);
  Grading g;
  struct Number {
    const char* key;
    double* target;
    double min, max;
  };
  const Number material[] = {{"density_kgm3", &g.material.density_kgm3, 500, 2e4},
                             {"youngs_modulus_Pa", &g.material.youngs_modulus_Pa, 1e5, 1e13},
                             {"poisson_ratio", &g.material.poisson_ratio, -0.99, 0.4999},
                             {"restitution", &g.material.restitution, 0.05, 1},
                             {"friction", &g.material.friction, 0, 10},
                             {"rolling_friction", &g.material.rolling_friction, 0, 1}};
  const Number shape_numbers[] = {{"elongation", &g.material.elongation, 0.05, 1},
                                  {"flatness", &g.material.flatness, 0.05, 1}};
  for (auto&& [key_view, node] : table) {
    const std::string key(key_view.str());
    const auto line = static_cast<long>(node.source().begin.line);
    const Number* shape_number = nullptr;
    for (const Number& n : shape_numbers) shape_number = key == n.key ? &n : shape_number;
    if (key == "shape") {
      const auto s = node.value<std::string>();
      if (!s || (*s != "sphere" && *s != "ellipsoid" && *s != "polyhedron" && *s != "stl")) {
        fail(source, line, "shape must be \"sphere\", \"ellipsoid\", \"polyhedron\" or \"stl\"");
      }
      using solver::StoneKind;
      g.shape = *s == "ellipsoid"    ? StoneKind::ellipsoid
                : *s == "polyhedron" ? StoneKind::polyhedron
                : *s == "stl"        ? StoneKind::stl
                                     : StoneKind::sphere;
    } else if (shape_number) {
      const auto v = node.value<double>();
      if (!v || !(*v >= shape_number->min && *v <= shape_number->max)) {
        fail(source, line,
             fmt::format("{} must be a number in [{}, {}]", key, shape_number->min,
                         shape_number->max));
      }
      *shape_number->target = *v;
    } else if (key == "vertices" || key == "templates") {
      const auto v = node.value<std::int64_t>();
      const std::int64_t lo = key == "vertices" ? 6 : 1, hi = key == "vertices" ? 200 : 64;
      if (!v || *v < lo || *v > hi) {
        fail(source, line, fmt::format("{} must be a whole number in [{}, {}]", key, lo, hi));
      }
      (key == "vertices" ? g.material.vertices : g.template_count) = static_cast<int>(*v);
    } else if (key == "stl_files") {
      const toml::array* files = node.as_array();
      if (!files || files->empty()) fail(source, line, "stl_files must be a list of file names");
      for (const auto& f : *files) {
        const auto name = f.value<std::string>();
        if (!name) fail(source, line, "stl_files must hold file names");
        const auto slash = source.find_last_of('/');
        g.stl_files.push_back(name->front() == '/' || slash == std::string::npos
                                  ? *name
                                  : source.substr(0, slash + 1) + *name);
      }
    } else if (key == "name" || key == "source") {
      const auto s = node.value<std::string>();
      if (!s) fail(source, line, key + " must be text");
      (key == "name" ? g.name : g.source) = *s;
    } else if (key == "sieves_mm") {
      g.sieves_mm = numbers(node, source, "sieves_mm");
    } else if (key == "passing_percent") {
      g.passing_percent = numbers(node, source, "passing_percent");
    } else {
      const Number* match = nullptr;
      for (const Number& n : material) match = key == n.key ? &n : match;
      if (!match) {
        fail(source, line,
             fmt::format("unknown key '{}'; known keys: name, source, sieves_mm, passing_percent, "
                         "density_kgm3, youngs_modulus_Pa, poisson_ratio, restitution, friction, "
                         "rolling_friction, shape, elongation, flatness, vertices, templates, "
                         "stl_files",
                         key));
      }
      const auto v = node.value<double>();
      if (!v || !(*v >= match->min && *v <= match->max)) {
        fail(source, line,
             fmt::format("{} must be a number in [{}, {}]", key, match->min, match->max));
      }
      *match->target = *v;
    }
  }
  for (const char* key : {"sieves_mm", "passing_percent", "density_kgm3"}) {
    if (!table.contains(key)) {
      throw InputError(fmt::format(
          "{}: missing {} (data/aggregates/ has grading files to start from)", source, key));
    }
  }
  const auto line_of = [&](const char* key) {
    return static_cast<long>(table.get(key)->source().begin.line);
  };
  const auto& d = g.sieves_mm;
  const auto& p = g.passing_percent;
  if (d.size() < 2 || d.size() != p.size()) {
    fail(source, line_of("passing_percent"),
         fmt::format("sieves_mm has {} sizes and passing_percent {} values: give one percentage "
                     "per sieve, at least two",
                     d.size(), p.size()));
  }
  for (std::size_t k = 0; k < d.size(); ++k) {
    if (!(d[k] > 0) || (k > 0 && !(d[k] > d[k - 1]))) {
      fail(source, line_of("sieves_mm"), "sieves_mm must be positive and increasing");
    }
    if (!(p[k] >= 0 && p[k] <= 100) || (k > 0 && p[k] < p[k - 1])) {
      fail(source, line_of("passing_percent"),
           "passing_percent must rise from sieve to sieve, within [0, 100]");
    }
  }
  if (p.front() != 0 || p.back() != 100) {
    fail(source, line_of("passing_percent"),
         fmt::format("passing_percent must start at 0 (nothing passes the smallest sieve of the "
                     "coarse aggregate) and end at 100; it runs from {} to {}",
                     p.front(), p.back()));
  }
  if (g.shape == solver::StoneKind::sphere) {
    for (const char* key : {"elongation", "flatness", "vertices", "templates"}) {
      if (table.contains(key))
        fail(source, line_of(key), fmt::format("{} applies to a shape other than a sphere", key));
    }
  }
  build_templates(g, source, line_of);
  return g;
}

Grading read_grading(const std::string& path) {
  return parse_grading(read_file(path, "the grading file"), path);
}

namespace {

double region_volume(const solver::Shape& s) {
  using solver::ShapeKind;
  if (s.kind == ShapeKind::box) {
    return (s.max_m[0] - s.min_m[0]) * (s.max_m[1] - s.min_m[1]) * (s.max_m[2] - s.min_m[2]);
  }
  const double a = s.radius_bottom_m, b = s.radius_top_m, h = s.z_max_m - s.z_min_m;
  return std::numbers::pi * h * (a * a + a * b + b * b) / 3;
}

// Whether a sphere at c of radius r lies inside the region with `gap` to spare.
bool fits(const solver::Shape& s, const double c[3], double r, double gap) {
  using solver::ShapeKind;
  const double margin = r + gap;
  if (s.kind == ShapeKind::box) {
    for (int a = 0; a < 3; ++a) {
      if (c[a] < s.min_m[std::size_t(a)] + margin || c[a] > s.max_m[std::size_t(a)] - margin) {
        return false;
      }
    }
    return true;
  }
  if (c[2] < s.z_min_m + margin || c[2] > s.z_max_m - margin) return false;
  const double rho = std::hypot(c[0] - s.center_m[0], c[1] - s.center_m[1]);
  if (rho >= s.radius_at(c[2])) return false;
  solver::DemWall side;
  side.kind = solver::DemWallKind::revolution;
  side.point_m[0] = s.center_m[0];
  side.point_m[1] = s.center_m[1];
  side.z_min_m = s.z_min_m;
  side.z_max_m = s.z_max_m;
  side.radius_bottom_m = s.radius_bottom_m;
  side.radius_top_m = s.radius_top_m;
  double n[3];
  return solver::dem_wall_overlap(side, c, r, n) <= -gap;
}

}  // namespace

Placement place_aggregate(const PlacementRequest& q) {
  using solver::ShapeKind;
  if (q.region.kind != ShapeKind::box && q.region.kind != ShapeKind::cylinder &&
      q.region.kind != ShapeKind::cone) {
    throw InvalidParameter("aggregate can be placed in a box, cylinder or cone region");
  }
  if (!(q.volume_fraction > 0 && q.volume_fraction < 0.74)) {
    throw InvalidParameter(fmt::format(
        "aggregate volume fraction {} must lie in (0, 0.74) (spheres pack to at most 0.74)",
        q.volume_fraction));
  }
  Placement out;
  out.region_volume_m3 = region_volume(q.region);
  out.target_fraction = q.volume_fraction;
  const double target_volume = q.volume_fraction * out.region_volume_m3;
  solver::Vec lo, hi;
  q.region.bounds(0, &lo, &hi);
  std::mt19937_64 rng(q.seed);
  auto uniform = [&](double a, double b) {
    return std::uniform_real_distribution<double>(a, b)(rng);
  };
  // The placed stones' spheres in a hash grid of cells of the largest sphere's diameter.
  double widest = 1.0;  // a clump's largest sphere, as a fraction of its intermediate dimension
  if (!q.grading.templates.empty()) {
    widest = 0;
    for (const auto& t : q.grading.templates) {
      for (const auto& sp : t.spheres)
        widest = std::max(widest, 2 * sp.radius_m / t.intermediate_m());
    }
  }
  const double cell = widest * q.grading.sieves_mm.back() * 1e-3 + 2 * q.clearance_m;
  std::unordered_map<long long, std::vector<int>> grid;
  std::vector<analytic::ClumpSphere> placed;
  auto key = [&](int i, int j, int k) {
    return (static_cast<long long>(i) * 73856093) ^ (static_cast<long long>(j) * 19349663) ^
           (static_cast<long long>(k) * 83492791);
  };
  auto cell_of = [&](double v, int a) {
    return static_cast<int>(std::floor((v - lo[std::size_t(a)]) / cell));
  };
  auto free_at = [&](const analytic::ClumpSphere& s) {
    const auto& c = s.center_m;
    const int ci = cell_of(c[0], 0), cj = cell_of(c[1], 1), ck = cell_of(c[2], 2);
    for (int i = ci - 1; i <= ci + 1; ++i) {
      for (int j = cj - 1; j <= cj + 1; ++j) {
        for (int k = ck - 1; k <= ck + 1; ++k) {
          const auto it = grid.find(key(i, j, k));
          if (it == grid.end()) continue;
          for (int other : it->second) {
            const auto& p = placed[std::size_t(other)];
            const double d =
                std::hypot(c[0] - p.center_m[0], c[1] - p.center_m[1], c[2] - p.center_m[2]);
            if (d < s.radius_m + p.radius_m + q.clearance_m) return false;
          }
        }
      }
    }
    return true;
  };
  // A uniformly random orientation: a normalised 4-D Gaussian (Shoemake's uniform quaternion).
  std::normal_distribution<double> gauss(0, 1);
  auto random_turn = [&] {
    std::array<double, 4> t{gauss(rng), gauss(rng), gauss(rng), gauss(rng)};
    const double n = std::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2] + t[3] * t[3]);
    for (double& c : t) c /= n;
    return t;
  };
  double placed_volume = 0;
  const auto& d = q.grading.sieves_mm;
  const auto& pass = q.grading.passing_percent;
  for (std::size_t k = d.size() - 1; k >= 1; --k) {  // largest interval first
    PlacedClass cls;
    cls.from_mm = d[k - 1];
    cls.to_mm = d[k];
    cls.target_percent = pass[k] - pass[k - 1];
    const double r_lo = 0.5e-3 * d[k - 1], r_hi = 0.5e-3 * d[k];
    cls.below_resolution = r_hi <= q.min_radius_m;
    // The part of the interval below the resolution (diameters spread evenly over it) stays in
    // the paste.
    const double kept = cls.below_resolution     ? 0.0
                        : r_lo >= q.min_radius_m ? 1.0
                                                 : (r_hi - q.min_radius_m) / (r_hi - r_lo);
    out.fraction_in_paste += (1 - kept) * cls.target_percent / 100 * q.volume_fraction;
    if (cls.below_resolution) {
      out.classes.push_back(cls);
      continue;
    }
    const double class_target = kept * cls.target_percent / 100 * target_volume;
    double class_volume = 0;
    bool full = false;
    while (!full && class_volume < class_target) {
      const double r = uniform(std::max(r_lo, q.min_radius_m), r_hi);
      // The stone: a sphere of the drawn diameter, or a template scaled to it and turned.
      const bool sphere = q.grading.templates.empty();
      const std::size_t which = sphere ? 0
                                       : std::uniform_int_distribution<std::size_t>(
                                             0, q.grading.templates.size() - 1)(rng);
      const analytic::Clump clump =
          sphere ? analytic::sphere_clump(r) : analytic::scaled(q.grading.templates[which], 2 * r);
      const double v = clump.volume_m3;
      if (class_volume + 0.5 * v > class_target) break;  // the nearest count to the target
      full = true;
      for (int attempt = 0; attempt < q.attempts; ++attempt) {
        solver::Aggregate piece = q.grading.material;
        piece.center_m = {uniform(lo[0], hi[0]), uniform(lo[1], hi[1]), uniform(lo[2], hi[2])};
        if (!sphere) {
          piece.shape = q.grading.shape;
          piece.clump = clump;
          piece.size_m = 2 * r;
          piece.orientation = random_turn();
        }
        piece.radius_m = clump.bounding_radius_m;
        const auto spheres = piece.world_spheres();
        bool ok = true;
        for (const auto& sp : spheres) {
          const double c[3] = {sp.center_m[0], sp.center_m[1], sp.center_m[2]};
          ok = ok && fits(q.region, c, sp.radius_m, q.clearance_m) && free_at(sp);
        }
        if (!ok) continue;
        piece.name = fmt::format("stone{}", out.pieces.size());
        for (const auto& sp : spheres) {
          grid[key(cell_of(sp.center_m[0], 0), cell_of(sp.center_m[1], 1),
                   cell_of(sp.center_m[2], 2))]
              .push_back(static_cast<int>(placed.size()));
          placed.push_back(sp);
        }
        out.pieces.push_back(piece);
        class_volume += v;
        ++cls.pieces;
        full = false;
        break;
      }
    }
    cls.placed_percent = 100 * class_volume / target_volume;
    placed_volume += class_volume;
    out.classes.push_back(cls);
  }
  std::reverse(out.classes.begin(), out.classes.end());
  out.placed_fraction = placed_volume / out.region_volume_m3;
  return out;
}

std::optional<Placement> place_in_scene(const AggregateChoice& choice, const solver::Scene& scene,
                                        const solver::Shape& region) {
  if (!choice.grading) return std::nullopt;
  PlacementRequest q;
  q.grading = *choice.grading;
  q.volume_fraction = choice.volume_fraction;
  q.region = region;
  q.min_radius_m = solver::kSmallestAggregateRadiusDp * scene.particle_spacing_m;
  q.clearance_m = scene.particle_spacing_m;
  q.seed = choice.seed;
  try {
    return place_aggregate(q);
  } catch (const InvalidParameter& e) {
    throw InputError(fmt::format("{}: {}", choice.grading_file, e.what()));
  }
}

}  // namespace concal::virtual_rheometer
