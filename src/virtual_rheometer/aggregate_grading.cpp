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
  for (auto&& [key_view, node] : table) {
    const std::string key(key_view.str());
    const auto line = static_cast<long>(node.source().begin.line);
    if (key == "name" || key == "source") {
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
                         "rolling_friction",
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
  // The placed stones in a hash grid of cells of the largest diameter.
  const double cell = q.grading.sieves_mm.back() * 1e-3 + 2 * q.clearance_m;
  std::unordered_map<long long, std::vector<int>> grid;
  auto key = [&](int i, int j, int k) {
    return (static_cast<long long>(i) * 73856093) ^ (static_cast<long long>(j) * 19349663) ^
           (static_cast<long long>(k) * 83492791);
  };
  auto cell_of = [&](double v, int a) {
    return static_cast<int>(std::floor((v - lo[std::size_t(a)]) / cell));
  };
  auto free_at = [&](const double c[3], double r) {
    const int ci = cell_of(c[0], 0), cj = cell_of(c[1], 1), ck = cell_of(c[2], 2);
    for (int i = ci - 1; i <= ci + 1; ++i) {
      for (int j = cj - 1; j <= cj + 1; ++j) {
        for (int k = ck - 1; k <= ck + 1; ++k) {
          const auto it = grid.find(key(i, j, k));
          if (it == grid.end()) continue;
          for (int other : it->second) {
            const auto& p = out.pieces[std::size_t(other)];
            const double d =
                std::hypot(c[0] - p.center_m[0], c[1] - p.center_m[1], c[2] - p.center_m[2]);
            if (d < r + p.radius_m + q.clearance_m) return false;
          }
        }
      }
    }
    return true;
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
      const double v = 4.0 / 3.0 * std::numbers::pi * r * r * r;
      if (class_volume + 0.5 * v > class_target) break;  // the nearest count to the target
      full = true;
      for (int attempt = 0; attempt < q.attempts; ++attempt) {
        const double c[3] = {uniform(lo[0], hi[0]), uniform(lo[1], hi[1]), uniform(lo[2], hi[2])};
        if (!fits(q.region, c, r, q.clearance_m) || !free_at(c, r)) continue;
        solver::Aggregate piece = q.grading.material;
        piece.name = fmt::format("stone{}", out.pieces.size());
        piece.center_m = {c[0], c[1], c[2]};
        piece.radius_m = r;
        grid[key(cell_of(c[0], 0), cell_of(c[1], 1), cell_of(c[2], 2))].push_back(
            static_cast<int>(out.pieces.size()));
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
