// A stone's shape as the DEM contacts and the paste see it: a clump of overlapping spheres (a
// multi-sphere model, Favier et al. 1999) fitted inside an ellipsoid, a random convex polyhedron
// or a triangle mesh (an STL scan), with the mass properties of the spheres' union. Each fit is a
// template of unit intermediate dimension (the size a square sieve sorts by), scaled per stone.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace concal::analytic {

using Point3 = std::array<double, 3>;

// One sphere of a clump: its centre in the clump's principal frame, from the centre of mass.
struct ClumpSphere {
  Point3 center_m{0, 0, 0};
  double radius_m = 0;
};

struct Clump {
  std::vector<ClumpSphere> spheres;
  double volume_m3 = 0;          // of the spheres' union
  Point3 inertia_m5{0, 0, 0};    // principal second moments of the union, ∫(y² + z²) dV, ...
  Point3 extent_m{0, 0, 0};      // the sides of its smallest box, longest first (L, I, S)
  double bounding_radius_m = 0;  // the farthest sphere surface from the centre of mass
  // The fitted shape: its volume, and the farthest its surface lies outside the union (0 for a
  // sphere, whose clump is itself).
  double shape_volume_m3 = 0;
  double fit_error_m = 0;
  // The principal frame in the fitted shape's own frame: x_shape = center + R(q) x_principal.
  std::array<double, 4> principal_to_shape{1, 0, 0, 0};
  Point3 center_in_shape_m{0, 0, 0};
  // The middle side of its smallest box: the sieve size.
  double intermediate_m() const;
};

// How a shape becomes a clump: spheres inscribed in it, chosen greedily to bring every point of
// its surface within `tolerance` of the union's surface (both as fractions of the shape's
// intermediate dimension), none smaller than `smallest_radius`, at most `max_spheres`.
struct ClumpFit {
  int max_spheres = 16;
  double tolerance = 0.06;
  double smallest_radius = 0.12;
};

struct TriangleMesh {
  std::vector<Point3> vertices_m;
  std::vector<std::array<int, 3>> triangles;  // outward by the right-hand rule
};

// An STL file (ASCII or binary) in `unit_m` metres per file unit; throws InputError naming the
// file when it cannot be read or is not a closed surface (every edge shared by two triangles).
TriangleMesh read_stl(const std::string& path, double unit_m);

Clump sphere_clump(double radius_m);
// The clump of these spheres (centres in any frame): the union's volume, centre of mass and
// principal frame by integration on a grid of 96 cells along its longest side (volume within
// ~0.1 %); shape_volume_m3 the shape they stand for (≤ 0: the union's).
Clump clump_of(const std::vector<ClumpSphere>& spheres, double shape_volume_m3 = 0);
// Semi-axes along the shape's x, y, z.
Clump ellipsoid_clump(const Point3& semi_axes_m, const ClumpFit& fit = {});
// The convex hull of `vertices` random points on the ellipsoid of those semi-axes (seeded): a
// random convex polyhedron with the ellipsoid's proportions.
Clump polyhedron_clump(const Point3& semi_axes_m, int vertices, std::uint64_t seed,
                       const ClumpFit& fit = {});
Clump mesh_clump(const TriangleMesh& mesh, const ClumpFit& fit = {});
// Lengths (and volume, moments) multiplied by `factor`.
Clump scaled(const Clump& clump, double factor);
// Scaled to an intermediate dimension of `size_m`.
Clump sized(const Clump& clump, double size_m);

// A shape's semi-axes from its proportions (Zingg): elongation I/L and flatness S/I, both in
// (0, 1], for an intermediate dimension of 1.
Point3 semi_axes_for(double elongation, double flatness);

// v turned by the unit quaternion q (w, x, y, z).
Point3 rotated(const std::array<double, 4>& q, const Point3& v);
std::array<double, 4> quaternion_product(const std::array<double, 4>& a,
                                         const std::array<double, 4>& b);

}  // namespace concal::analytic
