// Stones as clumps of spheres (analytic/stone.hpp): the union's mass properties against closed
// forms, the fit's spheres inside the shape and its reported surface error against an
// independent measurement, STL reading.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <numbers>
#include <string>

#include "concal/analytic/errors.hpp"
#include "concal/analytic/stone.hpp"
#include "temp_dir.hpp"

using namespace concal::analytic;

namespace {

// A shape-frame point of a clump's principal-frame point.
Point3 in_shape(const Clump& c, const Point3& principal) {
  const Point3 r = rotated(c.principal_to_shape, principal);
  return {c.center_in_shape_m[0] + r[0], c.center_in_shape_m[1] + r[1],
          c.center_in_shape_m[2] + r[2]};
}

// How far a point lies outside the union of the clump's spheres (negative inside).
double outside_union(const Clump& c, const Point3& x) {
  double d = 1e300;
  for (const auto& s : c.spheres) {
    const Point3 p = in_shape(c, s.center_m);
    d = std::min(d, std::hypot(x[0] - p[0], x[1] - p[1], x[2] - p[2]) - s.radius_m);
  }
  return d;
}

// Points on the unit sphere by latitude and longitude (not the fit's own sampling).
std::vector<Point3> sphere_grid(int rings) {
  std::vector<Point3> out;
  for (int i = 0; i <= rings; ++i) {
    const double theta = std::numbers::pi * i / rings;
    for (int j = 0; j < 2 * rings; ++j) {
      const double phi = std::numbers::pi * j / rings;
      out.push_back(
          {std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)});
    }
  }
  return out;
}

}  // namespace

TEST(Stone, ASphereIsItsOwnClump) {
  const Clump c = sphere_clump(0.01);
  ASSERT_EQ(c.spheres.size(), 1u);
  const double v = 4.0 / 3.0 * std::numbers::pi * 1e-6;
  EXPECT_DOUBLE_EQ(c.volume_m3, v);
  for (double m : c.inertia_m5) EXPECT_DOUBLE_EQ(m, 0.4 * v * 1e-4);
  EXPECT_DOUBLE_EQ(c.intermediate_m(), 0.02);
  EXPECT_EQ(c.fit_error_m, 0.0);
}

// Two unit spheres a unit apart: the union is 2·(4π/3) less the lens π(4r + d)(2r − d)²/12 =
// 7.0686, its long axis the line of centres, its centre of mass the midpoint. The grid of 96
// cells integrates the volume to ~0.1 % (a midpoint rule on a smooth body); 0.3 % allows for it.
TEST(Stone, TheUnionOfTwoSpheresHasTheLensFormulasVolume) {
  const Clump c = clump_of({{{0, 0, 0}, 1.0}, {{0, 0, 1}, 1.0}});
  const double lens = std::numbers::pi * (4 + 1) * 1 / 12.0;
  EXPECT_NEAR(c.volume_m3, 2 * 4.0 / 3.0 * std::numbers::pi - lens, 0.003 * c.volume_m3);
  EXPECT_NEAR(c.center_in_shape_m[2], 0.5, 1e-3);
  const Point3 long_axis = rotated(c.principal_to_shape, {1, 0, 0});
  EXPECT_NEAR(std::abs(long_axis[2]), 1.0, 1e-6);
  EXPECT_NEAR(c.extent_m[0], 3.0, 1e-9);
  EXPECT_NEAR(c.extent_m[1], 2.0, 1e-9);
  EXPECT_NEAR(c.bounding_radius_m, 1.5, 1e-9);
  EXPECT_THROW(clump_of({}), concal::InvalidParameter);
}

// An ellipsoid of proportions I/L = 0.6, S/I = 0.7: every sphere of its clump lies inside it (to
// the 0.2 % its tangent-plane polytope stands out), the surface error the fit reports is what a
// latitude–longitude grid of its surface measures (to that grid's 1 % spacing), the long axis is
// the ellipsoid's x, and the union's volume lies between the shape's and the shape's less the
// error over its area (the union covers the surface to within the error).
TEST(Stone, AnEllipsoidsClumpLiesInsideItAndReportsItsSurfaceError) {
  const Point3 semi = semi_axes_for(0.6, 0.7);
  const Clump c = ellipsoid_clump(semi);
  ASSERT_GE(c.spheres.size(), 2u);
  for (const auto& s : c.spheres) {
    const Point3 p = in_shape(c, s.center_m);
    for (const Point3& u : sphere_grid(12)) {
      const Point3 x{p[0] + s.radius_m * u[0], p[1] + s.radius_m * u[1], p[2] + s.radius_m * u[2]};
      const double e = x[0] * x[0] / (semi[0] * semi[0]) + x[1] * x[1] / (semi[1] * semi[1]) +
                       x[2] * x[2] / (semi[2] * semi[2]);
      EXPECT_LT(e, 1.005 * 1.005);
    }
  }
  double worst = 0;
  for (const Point3& u : sphere_grid(60)) {
    worst = std::max(worst, outside_union(c, {semi[0] * u[0], semi[1] * u[1], semi[2] * u[2]}));
  }
  EXPECT_NEAR(worst, c.fit_error_m, 0.01);
  EXPECT_LT(c.fit_error_m, 0.1);  // 16 spheres bring its surface within a tenth of its size
  const Point3 long_axis = rotated(c.principal_to_shape, {1, 0, 0});
  EXPECT_GT(std::abs(long_axis[0]), 0.99);
  // Knud Thomsen's area (within 1.1 %).
  const double p = 1.6075;
  const double area = 4 * std::numbers::pi *
                      std::pow((std::pow(semi[0] * semi[1], p) + std::pow(semi[0] * semi[2], p) +
                                std::pow(semi[1] * semi[2], p)) /
                                   3,
                               1 / p);
  const double v = 4.0 / 3.0 * std::numbers::pi * semi[0] * semi[1] * semi[2];
  EXPECT_DOUBLE_EQ(c.shape_volume_m3, v);
  EXPECT_LT(c.volume_m3, v);
  EXPECT_GT(c.volume_m3, v - c.fit_error_m * area);
}

TEST(Stone, SizedScalesToTheIntermediateDimension) {
  const Clump c = sized(ellipsoid_clump(semi_axes_for(0.6, 0.7)), 0.02);
  EXPECT_NEAR(c.intermediate_m(), 0.02, 1e-12);
  const Clump twice = scaled(c, 2.0);
  EXPECT_NEAR(twice.volume_m3, 8 * c.volume_m3, 1e-15);
  EXPECT_NEAR(twice.inertia_m5[0], 32 * c.inertia_m5[0], 1e-20);
  EXPECT_NEAR(twice.bounding_radius_m, 2 * c.bounding_radius_m, 1e-15);
}

// The hull of random points on an ellipsoid lies inside it, so its clump does too; the same seed
// gives the same stone and another seed another.
TEST(Stone, ARandomPolyhedronIsReproducibleAndInsideItsEllipsoid) {
  const Point3 semi = semi_axes_for(0.7, 0.7);
  const Clump a = polyhedron_clump(semi, 20, 3), b = polyhedron_clump(semi, 20, 3);
  const Clump other = polyhedron_clump(semi, 20, 4);
  ASSERT_EQ(a.spheres.size(), b.spheres.size());
  for (std::size_t k = 0; k < a.spheres.size(); ++k) {
    EXPECT_EQ(a.spheres[k].radius_m, b.spheres[k].radius_m);
  }
  EXPECT_NE(a.volume_m3, other.volume_m3);
  EXPECT_LT(a.shape_volume_m3, 4.0 / 3.0 * std::numbers::pi * semi[0] * semi[1] * semi[2]);
  for (const auto& s : a.spheres) {
    const Point3 p = in_shape(a, s.center_m);
    for (const Point3& u : sphere_grid(12)) {
      const Point3 x{p[0] + s.radius_m * u[0], p[1] + s.radius_m * u[1], p[2] + s.radius_m * u[2]};
      EXPECT_LT(x[0] * x[0] / (semi[0] * semi[0]) + x[1] * x[1] / (semi[1] * semi[1]) +
                    x[2] * x[2] / (semi[2] * semi[2]),
                1.001);
    }
  }
  EXPECT_GE(a.extent_m[0], a.extent_m[1]);
  EXPECT_GE(a.extent_m[1], a.extent_m[2]);
  EXPECT_THROW(polyhedron_clump(semi, 3, 1), concal::InvalidParameter);
}

namespace {

// A cube of side 10 (file units) from 0 to 10, outward triangles.
const int kCubeTriangles[12][3][3] = {
    {{0, 0, 0}, {0, 1, 0}, {1, 1, 0}}, {{0, 0, 0}, {1, 1, 0}, {1, 0, 0}},
    {{0, 0, 1}, {1, 0, 1}, {1, 1, 1}}, {{0, 0, 1}, {1, 1, 1}, {0, 1, 1}},
    {{0, 0, 0}, {1, 0, 0}, {1, 0, 1}}, {{0, 0, 0}, {1, 0, 1}, {0, 0, 1}},
    {{0, 1, 0}, {0, 1, 1}, {1, 1, 1}}, {{0, 1, 0}, {1, 1, 1}, {1, 1, 0}},
    {{0, 0, 0}, {0, 0, 1}, {0, 1, 1}}, {{0, 0, 0}, {0, 1, 1}, {0, 1, 0}},
    {{1, 0, 0}, {1, 1, 0}, {1, 1, 1}}, {{1, 0, 0}, {1, 1, 1}, {1, 0, 1}}};

std::string ascii_cube(int triangles) {
  std::string out = "solid cube\n";
  for (int t = 0; t < triangles; ++t) {
    out += " facet normal 0 0 0\n  outer loop\n";
    for (const auto& v : kCubeTriangles[t]) {
      out += "   vertex " + std::to_string(10 * v[0]) + " " + std::to_string(10 * v[1]) + " " +
             std::to_string(10 * v[2]) + "\n";
    }
    out += "  endloop\n endfacet\n";
  }
  return out + "endsolid cube\n";
}

std::string binary_cube() {
  std::string out(80, ' ');
  const std::uint32_t n = 12;
  out.append(reinterpret_cast<const char*>(&n), 4);
  for (const auto& t : kCubeTriangles) {
    float record[12] = {0, 0, 0};
    for (int v = 0; v < 3; ++v) {
      for (int a = 0; a < 3; ++a) record[3 + 3 * v + a] = 10.0f * float(t[v][a]);
    }
    out.append(reinterpret_cast<const char*>(record), sizeof record);
    out.append(2, '\0');
  }
  return out;
}

}  // namespace

using StlFile = concal::testing_support::TempDir;

// A 10 mm cube read as ASCII and as binary STL: 8 vertices, 12 triangles, 1e-6 m³ (the mesh's
// divergence-theorem volume is exact for a polyhedron); its clump lies inside it, and a cube's
// three principal moments are equal by symmetry (the greedy fit breaks the symmetry by at most a
// sphere: 5 %). One triangle short, the surface is open and the file is refused by name.
TEST_F(StlFile, ACubeReadsTheSameFromASCIIAndBinaryAndItsClumpFitsInside) {
  const std::string ascii = write("cube.stl", ascii_cube(12));
  { std::ofstream(path("binary.stl"), std::ios::binary) << binary_cube(); }
  const TriangleMesh a = read_stl(ascii, 1e-3), b = read_stl(path("binary.stl"), 1e-3);
  EXPECT_EQ(a.vertices_m.size(), 8u);
  EXPECT_EQ(a.triangles.size(), 12u);
  EXPECT_EQ(b.vertices_m.size(), 8u);
  const Clump c = mesh_clump(a);
  EXPECT_NEAR(c.shape_volume_m3, 1e-6, 1e-18);
  EXPECT_NEAR(mesh_clump(b).shape_volume_m3, 1e-6, 1e-18);
  for (const auto& s : c.spheres) {
    const Point3 p = in_shape(c, s.center_m);
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(p[std::size_t(k)] - s.radius_m, -1e-12);
      EXPECT_LE(p[std::size_t(k)] + s.radius_m, 0.01 + 1e-12);
    }
  }
  EXPECT_NEAR(c.inertia_m5[0], c.inertia_m5[2], 0.05 * c.inertia_m5[2]);
  // Its spheres touch the faces, so its box is the cube's (the search over turns finds the
  // least box to ~1 %), whichever way its principal axes lie.
  for (double side : c.extent_m) EXPECT_NEAR(side, 0.01, 2e-4);
  EXPECT_GE(c.fit_error_m, outside_union(c, {0, 0, 0}) - 1e-12);  // a corner is a sample
  const std::string open = write("open.stl", ascii_cube(11));
  try {
    read_stl(open, 1e-3);
    FAIL() << "an open surface was read";
  } catch (const concal::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("open.stl"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("closed"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_stl(write("junk.stl", "not a mesh"), 1e-3), concal::InputError);
}
