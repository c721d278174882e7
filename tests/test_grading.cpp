// Coarse aggregate from a grading curve (virtual_rheometer/aggregate_grading.hpp): the reader and
// the random placement.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "concal/analytic/errors.hpp"
#include "concal/virtual_rheometer/aggregate_grading.hpp"

using namespace concal::virtual_rheometer;
using concal::solver::Shape;
using concal::solver::ShapeKind;

namespace {

Grading sample() {
  return read_grading(std::string(CONCAL_SOURCE_DIR) + "/data/aggregates/astm_c33_no67.toml");
}

PlacementRequest in_a_box(double fraction, std::uint64_t seed) {
  PlacementRequest q;
  q.grading = sample();
  q.volume_fraction = fraction;
  q.region.kind = ShapeKind::box;
  q.region.max_m = {0.2, 0.2, 0.2};
  q.clearance_m = 0.0005;
  q.seed = seed;
  return q;
}

double volume(double r) {
  return 4.0 / 3.0 * std::numbers::pi * r * r * r;
}

// The grading text is refused with a message holding `expected`.
void expect_refused(const std::string& text, const std::string& expected) {
  try {
    parse_grading(text, "g.toml");
    ADD_FAILURE() << "accepted: " << text;
  } catch (const concal::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
  }
}

}  // namespace

TEST(Grading, TheSampleFileReads) {
  const Grading g = sample();
  ASSERT_EQ(g.sieves_mm.size(), 4u);
  EXPECT_DOUBLE_EQ(g.passing_percent.back(), 100.0);
  EXPECT_DOUBLE_EQ(g.material.density_kgm3, 2600.0);
  EXPECT_FALSE(g.source.empty());
}

TEST(Grading, BadCurvesAreRefusedWithTheirLine) {
  const std::string head = "name = \"x\"\ndensity_kgm3 = 2600.0\n";
  auto says = [&](const std::string& body, const std::string& expected) {
    expect_refused(head + body, expected);
  };
  says("sieves_mm = [9.5, 4.75]\npassing_percent = [0.0, 100.0]\n", "g.toml:3: sieves_mm must be");
  says("sieves_mm = [4.75, 9.5]\npassing_percent = [0.0, 90.0]\n", "g.toml:4: passing_percent");
  says("sieves_mm = [4.75, 9.5]\npassing_percent = [0.0]\n", "one percentage per sieve");
  says("sieves_mm = [4.75, 9.5]\npassing_percent = [0.0, 100.0]\ncolour = 1\n", "unknown key");
  says("passing_percent = [0.0, 100.0]\n", "missing sieves_mm");
}

// Random sequential addition reaches a 30 % volume fraction in a box (well under the ~38 % at
// which it jams for spheres of one size): every stone inside with its clearance, none touching
// another, each sieve interval within one of its largest stones of its share of the curve.
TEST(Grading, PlacementReachesTheFractionWithoutOverlapInTheCurvesProportions) {
  const PlacementRequest q = in_a_box(0.30, 7);
  const Placement p = place_aggregate(q);
  EXPECT_NEAR(p.placed_fraction, 0.30, 0.01);
  EXPECT_GT(p.pieces.size(), 100u);
  for (std::size_t i = 0; i < p.pieces.size(); ++i) {
    const auto& a = p.pieces[i];
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(a.center_m[std::size_t(k)] - a.radius_m, 0.0005 - 1e-12);
      EXPECT_LE(a.center_m[std::size_t(k)] + a.radius_m, 0.2 - 0.0005 + 1e-12);
    }
    for (std::size_t j = 0; j < i; ++j) {
      const auto& b = p.pieces[j];
      const double d = std::hypot(a.center_m[0] - b.center_m[0], a.center_m[1] - b.center_m[1],
                                  a.center_m[2] - b.center_m[2]);
      ASSERT_GE(d, a.radius_m + b.radius_m + 0.0005 - 1e-12) << i << " " << j;
    }
  }
  const double target_volume = 0.30 * 0.008;
  for (const PlacedClass& c : p.classes) {
    const double largest_share = 100 * volume(0.5e-3 * c.to_mm) / target_volume;
    EXPECT_NEAR(c.placed_percent, c.target_percent, largest_share) << c.from_mm;
  }
}

// Crushed stone as random polyhedra (clumps of spheres): the same checks sphere by sphere of the
// clumps, in a box of 100 mm, the volume counted as the clumps' (at 25 % to leave the elongated
// stones room), and each stone's clump a template scaled to its sieve size and turned.
TEST(Grading, PolyhedraArePlacedWithoutOverlapSphereBySphere) {
  PlacementRequest q = in_a_box(0.25, 5);
  q.region.max_m = {0.1, 0.1, 0.1};
  q.grading =
      read_grading(std::string(CONCAL_SOURCE_DIR) + "/data/aggregates/astm_c33_no67_crushed.toml");
  ASSERT_EQ(q.grading.templates.size(), 8u);
  const Placement p = place_aggregate(q);
  EXPECT_NEAR(p.placed_fraction, 0.25, 0.01);
  double placed_volume = 0;
  std::vector<std::vector<concal::analytic::ClumpSphere>> spheres;
  for (const auto& a : p.pieces) {
    ASSERT_EQ(a.shape, concal::solver::StoneKind::polyhedron);
    EXPECT_GE(a.clump.spheres.size(), 2u);
    EXPECT_NEAR(a.clump.intermediate_m(), a.size_m, 1e-12);
    placed_volume += a.volume_m3();
    spheres.push_back(a.world_spheres());
    for (const auto& s : spheres.back()) {
      for (int k = 0; k < 3; ++k) {
        EXPECT_GE(s.center_m[std::size_t(k)] - s.radius_m, 0.0005 - 1e-12);
        EXPECT_LE(s.center_m[std::size_t(k)] + s.radius_m, 0.1 - 0.0005 + 1e-12);
      }
    }
  }
  EXPECT_NEAR(placed_volume / 0.001, p.placed_fraction, 1e-12);
  for (std::size_t i = 0; i < spheres.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      for (const auto& a : spheres[i]) {
        for (const auto& b : spheres[j]) {
          const double d = std::hypot(a.center_m[0] - b.center_m[0], a.center_m[1] - b.center_m[1],
                                      a.center_m[2] - b.center_m[2]);
          ASSERT_GE(d, a.radius_m + b.radius_m + 0.0005 - 1e-12) << i << " " << j;
        }
      }
    }
  }
}

TEST(Grading, AShapeNeedsItsKeysAndOnlyThose) {
  const std::string head =
      "name = \"g\"\nsieves_mm = [4.75, 9.5]\npassing_percent = [0.0, 100.0]\n"
      "density_kgm3 = 2600.0\n";
  auto says = [&](const std::string& body, const std::string& expected) {
    expect_refused(head + body, expected);
  };
  says("vertices = 12\n", "g.toml:5: vertices applies to a shape other than a sphere");
  says("shape = \"stl\"\n", "needs stl_files");
  says("shape = \"cube\"\n", "shape must be");
  says("shape = \"polyhedron\"\nelongation = 0.0\n", "elongation must be a number in");
  const Grading e = parse_grading(head + "shape = \"ellipsoid\"\nelongation = 0.5\n", "g.toml");
  ASSERT_EQ(e.templates.size(), 1u);
  EXPECT_NEAR(e.templates[0].intermediate_m(), 1.0, 1e-12);
  EXPECT_NEAR(e.templates[0].extent_m[0], 2.0, 0.2);  // L = I / 0.5, less the fit's rounding
}

TEST(Grading, TheSameSeedGivesTheSamePlacement) {
  const Placement a = place_aggregate(in_a_box(0.2, 3)), b = place_aggregate(in_a_box(0.2, 3));
  const Placement c = place_aggregate(in_a_box(0.2, 4));
  ASSERT_EQ(a.pieces.size(), b.pieces.size());
  for (std::size_t i = 0; i < a.pieces.size(); ++i) {
    EXPECT_EQ(a.pieces[i].center_m, b.pieces[i].center_m);
  }
  EXPECT_NE(a.pieces.front().center_m, c.pieces.front().center_m);
}

// Stones under the resolution's smallest piece stay in the paste, and the placement says how much.
TEST(Grading, StonesBelowTheResolutionStayInThePaste) {
  PlacementRequest q = in_a_box(0.3, 1);
  q.min_radius_m = 0.5e-3 * 9.5;  // the 4.75–9.5 mm interval is all below it
  const Placement p = place_aggregate(q);
  ASSERT_EQ(p.classes.size(), 3u);
  EXPECT_TRUE(p.classes[0].below_resolution);
  EXPECT_EQ(p.classes[0].pieces, 0);
  EXPECT_NEAR(p.fraction_in_paste, 0.3 * 0.342, 1e-9);
  for (const auto& a : p.pieces) EXPECT_GE(a.radius_m, q.min_radius_m);
}

// In the slump's mould (a cone frustum of 100 mm top, 200 mm base radius... the Abrams cone).
TEST(Grading, StonesInAConeStayInsideItsSlantedSide) {
  PlacementRequest q = in_a_box(0.3, 11);
  q.region = Shape{};
  q.region.kind = ShapeKind::cone;
  q.region.radius_bottom_m = 0.1;
  q.region.radius_top_m = 0.05;
  q.region.z_max_m = 0.3;
  const Placement p = place_aggregate(q);
  EXPECT_NEAR(p.placed_fraction, 0.3, 0.02);
  for (const auto& a : p.pieces) {
    const double rho = std::hypot(a.center_m[0], a.center_m[1]);
    const double r_at = 0.1 - 0.05 * a.center_m[2] / 0.3;
    // The distance to the side across the slant, (r(z) − ρ) cos α, is at least R + clearance.
    EXPECT_GE((r_at - rho) * std::cos(std::atan(0.05 / 0.3)), a.radius_m + 0.0005 - 1e-12);
  }
}
