// Coarse aggregate from a grading curve: the curve read from a file (sieve sizes and cumulative
// percentage passing by mass, the material of the stones), and spheres of its sizes placed at
// random, without overlap, inside a scene's region up to a volume fraction (seeded: the same seed
// gives the same placement). Stones smaller than the paste's resolution allows (a piece needs a
// radius of kSmallestAggregateRadiusDp particle spacings) stay in the paste, and the placement says
// how much that is.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "concal/solver/scene.hpp"

namespace concal::virtual_rheometer {

struct Grading {
  std::string name;
  std::string source;                   // where the curve comes from (a standard, a lab sheet)
  std::vector<double> sieves_mm;        // increasing
  std::vector<double> passing_percent;  // cumulative by mass, 0 at the first sieve, 100 at the last
  solver::Aggregate material;           // density and contact keys (centre and radius unused)
  // The stones' shape: spheres, or clumps fitted in ellipsoids, random convex polyhedra or STL
  // scans of the given proportions (solver::Aggregate's keys), drawn from `templates` of unit
  // intermediate dimension (the polyhedra's seeds 1, 2, ...; one per STL file), each stone a
  // template scaled to its size and turned at random.
  solver::StoneKind shape = solver::StoneKind::sphere;
  int template_count = 8;
  std::vector<std::string> stl_files;
  std::vector<analytic::Clump> templates;
};

// The file's text (TOML: name, source, sieves_mm, passing_percent, density_kgm3 and optionally
// youngs_modulus_Pa, poisson_ratio, restitution, friction, rolling_friction, and the shape: shape,
// elongation, flatness, vertices, templates, stl_files relative to the file); throws InputError
// "file:line: ...".
Grading parse_grading(const std::string& text, const std::string& source);
Grading read_grading(const std::string& path);

struct PlacementRequest {
  Grading grading;
  double volume_fraction = 0.4;  // of the region's volume
  solver::Shape region;          // a box, cylinder or cone (the slump's mould)
  double min_radius_m = 0;       // smaller stones stay in the paste
  double clearance_m = 0;        // kept free between stones and from the region's surface
  std::uint64_t seed = 1;
  int attempts = 20000;  // random positions tried per stone before the class counts as full
};

// One sieve interval: the share of the aggregate's mass the curve gives it and the share the
// placed stones have, of the target aggregate volume.
struct PlacedClass {
  double from_mm = 0, to_mm = 0;
  double target_percent = 0, placed_percent = 0;
  int pieces = 0;
  bool below_resolution = false;  // the whole interval is under min_radius_m
};

struct Placement {
  std::vector<solver::Aggregate> pieces;
  double region_volume_m3 = 0;
  double target_fraction = 0, placed_fraction = 0;
  double fraction_in_paste = 0;  // the target's part below the resolution, left in the paste
  std::vector<PlacedClass> classes;
};

// Random sequential addition, largest stones first, diameters uniform within each sieve interval
// until the interval's share of the target volume is reached (or no position is found).
Placement place_aggregate(const PlacementRequest& request);

// Coarse aggregate as a scene command asks for it (--aggregates FILE --aggregate-fraction F
// --aggregate-seed N): none without a grading.
struct AggregateChoice {
  std::optional<Grading> grading;
  std::string grading_file;  // for the output, the run key and the errors
  double volume_fraction = 0.4;
  std::uint64_t seed = 1;
};

// The stones of the choice in the scene's paste region at the scene's spacing: pieces of at
// least kSmallestAggregateRadiusDp spacings of radius (finer stones stay in the paste), a spacing
// apart and from the region's surface, so that paste starts in every gap; none without a grading.
// Throws InputError naming the grading file.
std::optional<Placement> place_in_scene(const AggregateChoice& choice, const solver::Scene& scene,
                                        const solver::Shape& region);

}  // namespace concal::virtual_rheometer
