#include "concal/analytic/stone.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <numbers>
#include <random>
#include <sstream>

#include "concal/analytic/errors.hpp"
#include "concal/analytic/files.hpp"

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

namespace concal::analytic {

namespace {

using P = Point3;

P operator-(const P& a, const P& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
P operator+(const P& a, const P& b) {
  return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
}
P operator*(double s, const P& a) {
  return {s * a[0], s * a[1], s * a[2]};
}
double dot(const P& a, const P& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
P cross(const P& a, const P& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double norm(const P& a) {
  return std::sqrt(dot(a, a));
}

// N directions spread evenly over the sphere (the golden-angle spiral).
std::vector<P> even_directions(int n) {
  std::vector<P> out;
  const double golden_angle = std::numbers::pi * (3 - std::sqrt(5.0));
  for (int k = 0; k < n; ++k) {
    const double z = 1 - (2 * k + 1.0) / n;
    const double across = std::sqrt(std::max(0.0, 1 - z * z));
    out.push_back({across * std::cos(golden_angle * k), across * std::sin(golden_angle * k), z});
  }
  return out;
}

// What a clump is fitted to: inside, the distance to the surface from inside, points spread over
// the surface, and a box around it.
struct Solid {
  virtual ~Solid() = default;
  virtual bool inside(const P& x) const = 0;
  virtual double depth(const P& x) const = 0;
  virtual std::vector<P> surface(int n) const = 0;
  P lo{0, 0, 0}, hi{0, 0, 0};
};

// A convex polytope {x : n_k·x ≤ h_k} around the origin. For a point inside, the distance to the
// surface is exactly min_k (h_k − n_k·x).
struct Polytope : Solid {
  std::vector<P> normals;
  std::vector<double> heights;

  // How far a ray from the origin along the unit u runs before it leaves (∞ where no plane
  // faces u: the set is unbounded that way).
  double reach(const P& u) const {
    double t = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < normals.size(); ++k) {
      const double c = dot(normals[k], u);
      if (c > 1e-12) t = std::min(t, heights[k] / c);
    }
    return t;
  }
  bool inside(const P& x) const override {
    for (std::size_t k = 0; k < normals.size(); ++k) {
      if (dot(normals[k], x) > heights[k]) return false;
    }
    return true;
  }
  double depth(const P& x) const override {
    double d = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < normals.size(); ++k)
      d = std::min(d, heights[k] - dot(normals[k], x));
    return d;
  }
  // Where the rays along even directions leave: dense everywhere on a star-shaped surface of
  // moderate aspect (the fit's proportions), if not evenly by area.
  std::vector<P> surface(int n) const override {
    std::vector<P> out;
    for (const P& u : even_directions(n)) out.push_back(reach(u) * u);
    return out;
  }
  // V = (1/3) ∮ t(u)³ dΩ over the directions.
  double volume() const {
    const int n = 40000;
    double sum = 0;
    for (const P& u : even_directions(n)) sum += std::pow(reach(u), 3);
    return 4 * std::numbers::pi / n * sum / 3;
  }
  void set_bounds() {
    lo = hi = {0, 0, 0};
    for (const P& x : surface(20000)) {
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], x[a]);
        hi[a] = std::max(hi[a], x[a]);
      }
    }
  }
};

// The support function of an ellipsoid: the height of its tangent plane of normal n.
double ellipsoid_support(const P& semi, const P& n) {
  return std::sqrt(semi[0] * semi[0] * n[0] * n[0] + semi[1] * semi[1] * n[1] * n[1] +
                   semi[2] * semi[2] * n[2] * n[2]);
}

// The closest point of triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5).
P closest_on_triangle(const P& p, const P& a, const P& b, const P& c) {
  const P ab = b - a, ac = c - a, ap = p - a;
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const P bp = p - b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
  const P cp = p - c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  }
  const double denom = 1 / (va + vb + vc);
  return a + (vb * denom) * ab + (vc * denom) * ac;
}

struct Mesh : Solid {
  const TriangleMesh& m;
  explicit Mesh(const TriangleMesh& mesh) : m(mesh) {
    lo = hi = m.vertices_m.front();
    for (const P& v : m.vertices_m) {
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], v[a]);
        hi[a] = std::max(hi[a], v[a]);
      }
    }
  }
  // The winding number: the solid angle the surface subtends at x (Van Oosterom & Strackee
  // 1983) is ±4π inside a closed surface and 0 outside.
  bool inside(const P& x) const override {
    double total = 0;
    for (const auto& t : m.triangles) {
      const P a = m.vertices_m[std::size_t(t[0])] - x, b = m.vertices_m[std::size_t(t[1])] - x,
              c = m.vertices_m[std::size_t(t[2])] - x;
      const double la = norm(a), lb = norm(b), lc = norm(c);
      total += 2 * std::atan2(dot(a, cross(b, c)),
                              la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la);
    }
    return std::abs(total) > 2 * std::numbers::pi;
  }
  double depth(const P& x) const override {
    double d2 = std::numeric_limits<double>::infinity();
    for (const auto& t : m.triangles) {
      const P q =
          closest_on_triangle(x, m.vertices_m[std::size_t(t[0])], m.vertices_m[std::size_t(t[1])],
                              m.vertices_m[std::size_t(t[2])]);
      d2 = std::min(d2, dot(q - x, q - x));
    }
    return std::sqrt(d2);
  }
  // Points spread by area: each triangle gets its share of n on a regular split of its sides.
  std::vector<P> surface(int n) const override {
    double area = 0;
    std::vector<double> areas;
    for (const auto& t : m.triangles) {
      const P& a = m.vertices_m[std::size_t(t[0])];
      areas.push_back(0.5 * norm(cross(m.vertices_m[std::size_t(t[1])] - a,
                                       m.vertices_m[std::size_t(t[2])] - a)));
      area += areas.back();
    }
    std::vector<P> out;
    for (std::size_t k = 0; k < m.triangles.size(); ++k) {
      const auto& t = m.triangles[k];
      const P& a = m.vertices_m[std::size_t(t[0])];
      const P& b = m.vertices_m[std::size_t(t[1])];
      const P& c = m.vertices_m[std::size_t(t[2])];
      // A regular grid of s(s + 1)/2 points, s chosen so that the triangle holds at least its
      // share, and its corners.
      const int s = std::max(1, int(std::ceil(std::sqrt(2.0 * n * areas[k] / area))));
      for (int i = 0; i < s; ++i) {
        for (int j = 0; i + j < s; ++j) {
          const double u = (i + 1.0 / 3) / s, v = (j + 1.0 / 3) / s;
          out.push_back(a + u * (b - a) + v * (c - a));
        }
      }
      out.push_back(a);
    }
    return out;
  }
};

double mesh_volume(const TriangleMesh& m) {
  double v = 0;
  for (const auto& t : m.triangles) {
    v += dot(m.vertices_m[std::size_t(t[0])],
             cross(m.vertices_m[std::size_t(t[1])], m.vertices_m[std::size_t(t[2])])) /
         6;
  }
  return v;
}

// Mass properties of the union of spheres by midpoint integration on a grid of `cells` along the
// union's longest side (the error in volume is ~1e-3 at 96 for the fits' shapes).
void union_mass_properties(const std::vector<ClumpSphere>& spheres, int cells, double* volume,
                           P* centroid, Eigen::Matrix3d* second) {
  P lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (const auto& s : spheres) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], s.center_m[a] - s.radius_m);
      hi[a] = std::max(hi[a], s.center_m[a] + s.radius_m);
    }
  }
  const double h = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]}) / cells;
  int n[3];
  for (int a = 0; a < 3; ++a) n[a] = std::max(1, int(std::ceil((hi[a] - lo[a]) / h)));
  double v = 0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Matrix3d xx = Eigen::Matrix3d::Zero();
  for (int i = 0; i < n[0]; ++i) {
    for (int j = 0; j < n[1]; ++j) {
      for (int k = 0; k < n[2]; ++k) {
        const P x{lo[0] + (i + 0.5) * h, lo[1] + (j + 0.5) * h, lo[2] + (k + 0.5) * h};
        bool in = false;
        for (const auto& s : spheres) {
          const P d = x - s.center_m;
          if (dot(d, d) <= s.radius_m * s.radius_m) {
            in = true;
            break;
          }
        }
        if (!in) continue;
        const Eigen::Vector3d e(x[0], x[1], x[2]);
        v += 1;
        first += e;
        xx += e * e.transpose();
      }
    }
  }
  const double cell = h * h * h;
  *volume = v * cell;
  const Eigen::Vector3d c = first / v;
  *centroid = {c[0], c[1], c[2]};
  // ∫ (x − c)(x − c)ᵀ dV.
  *second = (xx / v - c * c.transpose()) * *volume;
}

// The sides of the smallest box around the spheres, longest first: the box of least volume over
// the principal axes and 2000 random turns of them, then refined by small turns (0.1, 0.03 and
// 0.01 rad, 300 each) about the best so far. The principal axes alone leave a cube's box
// anywhere up to its diagonal; this finds it to ~0.1 %.
P box_sides(const std::vector<ClumpSphere>& spheres) {
  auto sides_of = [&](const std::array<double, 4>& q) {
    P sides;
    for (int a = 0; a < 3; ++a) {
      P axis{0, 0, 0};
      axis[std::size_t(a)] = 1;
      const P e = rotated(q, axis);
      double lo = 1e300, hi = -1e300;
      for (const auto& sp : spheres) {
        lo = std::min(lo, dot(e, sp.center_m) - sp.radius_m);
        hi = std::max(hi, dot(e, sp.center_m) + sp.radius_m);
      }
      sides[std::size_t(a)] = hi - lo;
    }
    return sides;
  };
  auto unit = [](std::array<double, 4> q) {
    const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (double& c : q) c /= n;
    return q;
  };
  std::mt19937_64 rng(1);
  std::normal_distribution<double> gauss(0, 1);
  std::array<double, 4> best_q{1, 0, 0, 0};
  P best = sides_of(best_q);
  auto consider = [&](const std::array<double, 4>& q) {
    const P sides = sides_of(q);
    if (sides[0] * sides[1] * sides[2] < best[0] * best[1] * best[2]) {
      best = sides;
      best_q = q;
    }
  };
  for (int k = 0; k < 2000; ++k) consider(unit({gauss(rng), gauss(rng), gauss(rng), gauss(rng)}));
  for (double angle : {0.1, 0.03, 0.01}) {
    for (int k = 0; k < 300; ++k) {
      const std::array<double, 4> turn =
          unit({1, 0.5 * angle * gauss(rng), 0.5 * angle * gauss(rng), 0.5 * angle * gauss(rng)});
      consider(quaternion_product(turn, best_q));
    }
  }
  std::sort(best.begin(), best.end(), std::greater<>());
  return best;
}

}  // namespace

Clump clump_of(const std::vector<ClumpSphere>& spheres, double shape_volume_m3);

namespace {

// The clump of a solid: candidate centres on a grid inside it, each with the largest sphere that
// fits there; then, greedily, the candidate that brings the most still-uncovered surface points
// within the tolerance of its surface, until all are or no candidate adds one.
Clump fit_clump(const Solid& solid, double shape_volume, const ClumpFit& fit) {
  if (!(fit.max_spheres >= 1 && fit.tolerance > 0 && fit.smallest_radius > 0)) {
    throw InvalidParameter("clump fit: max_spheres >= 1, tolerance > 0 and smallest_radius > 0");
  }
  std::array<double, 3> side{solid.hi[0] - solid.lo[0], solid.hi[1] - solid.lo[1],
                             solid.hi[2] - solid.lo[2]};
  std::sort(side.begin(), side.end());
  const double size = side[1];
  const double tolerance = fit.tolerance * size;
  const std::vector<P> samples = solid.surface(3000);
  struct Candidate {
    P c;
    double r;
  };
  std::vector<Candidate> candidates;
  // The grid is centred on the box, so that a symmetric shape's centre is a candidate.
  const double g = size / 20;
  int half[3];
  for (int a = 0; a < 3; ++a) half[a] = int((solid.hi[a] - solid.lo[a]) / (2 * g));
  const P middle = 0.5 * (solid.lo + solid.hi);
  for (int i = -half[0]; i <= half[0]; ++i) {
    for (int j = -half[1]; j <= half[1]; ++j) {
      for (int k = -half[2]; k <= half[2]; ++k) {
        const P c{middle[0] + i * g, middle[1] + j * g, middle[2] + k * g};
        if (!solid.inside(c)) continue;
        const double r = solid.depth(c);
        if (r >= fit.smallest_radius * size) candidates.push_back({c, r});
      }
    }
  }
  if (candidates.empty()) {
    throw InvalidParameter(fmt::format(
        "clump fit: no sphere of {} of the shape's intermediate dimension fits inside it (the "
        "shape is too thin); lower smallest_radius",
        fit.smallest_radius));
  }
  std::vector<std::vector<int>> covers(candidates.size());
  for (std::size_t k = 0; k < candidates.size(); ++k) {
    for (std::size_t s = 0; s < samples.size(); ++s) {
      const P d = samples[s] - candidates[k].c;
      const double reach = candidates[k].r + tolerance;
      if (dot(d, d) <= reach * reach) covers[k].push_back(int(s));
    }
  }
  std::vector<char> covered(samples.size(), 0);
  std::vector<ClumpSphere> chosen;
  while (int(chosen.size()) < fit.max_spheres) {
    int best = -1, best_count = 0;
    for (std::size_t k = 0; k < candidates.size(); ++k) {
      int count = 0;
      for (int s : covers[k]) count += covered[std::size_t(s)] ? 0 : 1;
      if (count > best_count ||
          (count == best_count && count > 0 && candidates[k].r > candidates[std::size_t(best)].r)) {
        best = int(k);
        best_count = count;
      }
    }
    if (best < 0) break;
    for (int s : covers[std::size_t(best)]) covered[std::size_t(s)] = 1;
    chosen.push_back({candidates[std::size_t(best)].c, candidates[std::size_t(best)].r});
  }
  double fit_error_m = 0;
  for (const P& s : samples) {
    double outside = std::numeric_limits<double>::infinity();
    for (const auto& sp : chosen) outside = std::min(outside, norm(s - sp.center_m) - sp.radius_m);
    fit_error_m = std::max(fit_error_m, outside);
  }
  Clump out = clump_of(chosen, shape_volume);
  out.fit_error_m = fit_error_m;
  return out;
}

}  // namespace

double Clump::intermediate_m() const {
  std::array<double, 3> e = extent_m;
  std::sort(e.begin(), e.end());
  return e[1];
}

Clump clump_of(const std::vector<ClumpSphere>& spheres, double shape_volume_m3) {
  if (spheres.empty()) throw InvalidParameter("clump: no spheres");
  for (const auto& sp : spheres) {
    if (!(sp.radius_m > 0 && std::isfinite(sp.radius_m))) {
      throw InvalidParameter("clump: every sphere's radius must be > 0");
    }
  }
  Clump out;
  // The principal frame of the union: its axes the inertia tensor's eigenvectors, the long axis
  // (smallest moment) first.
  double volume = 0;
  P centroid;
  Eigen::Matrix3d second;
  union_mass_properties(spheres, 96, &volume, &centroid, &second);
  const Eigen::Matrix3d inertia = second.trace() * Eigen::Matrix3d::Identity() - second;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(inertia);
  Eigen::Matrix3d axes = eigen.eigenvectors();  // ascending moments: long axis first
  if (axes.determinant() < 0) axes.col(2) = -axes.col(2);
  const Eigen::Quaterniond q(axes);
  out.principal_to_shape = {q.w(), q.x(), q.y(), q.z()};
  out.center_in_shape_m = centroid;
  for (const auto& sp : spheres) {
    const Eigen::Vector3d d(sp.center_m[0] - centroid[0], sp.center_m[1] - centroid[1],
                            sp.center_m[2] - centroid[2]);
    const Eigen::Vector3d body = axes.transpose() * d;
    out.spheres.push_back({{body[0], body[1], body[2]}, sp.radius_m});
  }
  out.volume_m3 = volume;
  for (int a = 0; a < 3; ++a) out.inertia_m5[std::size_t(a)] = eigen.eigenvalues()[a];
  out.shape_volume_m3 = shape_volume_m3 > 0 ? shape_volume_m3 : volume;
  for (const auto& sp : out.spheres) {
    out.bounding_radius_m = std::max(out.bounding_radius_m, norm(sp.center_m) + sp.radius_m);
  }
  out.extent_m = box_sides(out.spheres);
  return out;
}

Point3 semi_axes_for(double elongation, double flatness) {
  if (!(elongation > 0 && elongation <= 1 && flatness > 0 && flatness <= 1)) {
    throw InvalidParameter(fmt::format(
        "elongation {} and flatness {} must lie in (0, 1] (I/L and S/I)", elongation, flatness));
  }
  return {0.5 / elongation, 0.5, 0.5 * flatness};
}

Clump sphere_clump(double radius_m) {
  Clump c;
  c.spheres = {{{0, 0, 0}, radius_m}};
  c.volume_m3 = c.shape_volume_m3 = 4.0 / 3.0 * std::numbers::pi * std::pow(radius_m, 3);
  const double moment = 0.4 * c.volume_m3 * radius_m * radius_m;
  c.inertia_m5 = {moment, moment, moment};
  c.extent_m = {2 * radius_m, 2 * radius_m, 2 * radius_m};
  c.bounding_radius_m = radius_m;
  return c;
}

Clump ellipsoid_clump(const Point3& semi, const ClumpFit& fit) {
  for (double a : semi) {
    if (!(a > 0 && std::isfinite(a))) throw InvalidParameter("ellipsoid: semi-axes must be > 0");
  }
  // Its tangent planes at 1500 even normals: a polytope within 0.2 % of it in radius.
  Polytope p;
  for (const P& n : even_directions(1500)) {
    p.normals.push_back(n);
    p.heights.push_back(ellipsoid_support(semi, n));
  }
  p.set_bounds();
  return fit_clump(p, 4.0 / 3.0 * std::numbers::pi * semi[0] * semi[1] * semi[2], fit);
}

Clump polyhedron_clump(const Point3& semi, int vertices, std::uint64_t seed, const ClumpFit& fit) {
  if (vertices < 6 || vertices > 200) {
    throw InvalidParameter(fmt::format("polyhedron: vertices = {} must lie in [6, 200]", vertices));
  }
  // Points on the ellipsoid (uniform directions on the unit sphere, stretched by the semi-axes),
  // and their convex hull's facets by Qhull (Barber, Dobkin & Huhdanpaa 1996).
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0, 1);
  std::vector<double> points;
  for (int k = 0; k < vertices; ++k) {
    P u{gauss(rng), gauss(rng), gauss(rng)};
    u = (1 / norm(u)) * u;
    for (int a = 0; a < 3; ++a) points.push_back(semi[std::size_t(a)] * u[std::size_t(a)]);
  }
  qhT state;
  qhT* qh = &state;
  qh_zero(qh, nullptr);
  char command[] = "qhull";
  const int status = qh_new_qhull(qh, 3, vertices, points.data(), False, command, nullptr, nullptr);
  Polytope p;
  if (status == 0) {
    facetT* facet;
    FORALLfacets {
      p.normals.push_back({facet->normal[0], facet->normal[1], facet->normal[2]});
      p.heights.push_back(-facet->offset);
    }
  }
  qh_freeqhull(qh, !qh_ALL);
  int still_long = 0, total_long = 0;
  qh_memfreeshort(qh, &still_long, &total_long);
  if (status != 0 || p.normals.size() < 4) {
    throw InvalidParameter(fmt::format("polyhedron: Qhull found no hull of {} points", vertices));
  }
  // The origin lies inside: every facet's height must be positive (random points that all fall
  // on one side of a plane through the centre are drawn with vanishing probability at ≥ 6).
  for (double h : p.heights) {
    if (!(h > 0))
      throw InvalidParameter("polyhedron: the hull does not enclose its centre; change the seed");
  }
  p.set_bounds();
  return fit_clump(p, p.volume(), fit);
}

Clump mesh_clump(const TriangleMesh& mesh, const ClumpFit& fit) {
  if (mesh.triangles.size() < 4) throw InvalidParameter("mesh: fewer than 4 triangles");
  Mesh m(mesh);
  return fit_clump(m, std::abs(mesh_volume(mesh)), fit);
}

Clump scaled(const Clump& clump, double f) {
  Clump c = clump;
  for (auto& s : c.spheres) {
    s.center_m = f * s.center_m;
    s.radius_m *= f;
  }
  c.volume_m3 *= f * f * f;
  c.shape_volume_m3 *= f * f * f;
  for (double& m : c.inertia_m5) m *= std::pow(f, 5);
  c.extent_m = f * c.extent_m;
  c.bounding_radius_m *= f;
  c.fit_error_m *= f;
  return c;
}

Clump sized(const Clump& clump, double size_m) {
  return scaled(clump, size_m / clump.intermediate_m());
}

std::array<double, 4> quaternion_product(const std::array<double, 4>& a,
                                         const std::array<double, 4>& b) {
  return {a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
          a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
          a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
          a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]};
}

Point3 rotated(const std::array<double, 4>& q, const Point3& v) {
  const P u{q[1], q[2], q[3]};
  const P t = 2 * cross(u, v);
  return v + q[0] * t + cross(u, t);
}

TriangleMesh read_stl(const std::string& path, double unit_m) {
  const std::string bytes = read_file(path, "the STL file");
  auto fail = [&](const std::string& why) { throw InputError(fmt::format("{}: {}", path, why)); };
  std::vector<std::array<P, 3>> faces;
  std::uint32_t count = 0;
  if (bytes.size() >= 84) std::memcpy(&count, bytes.data() + 80, 4);
  if (bytes.size() >= 84 && bytes.size() == 84 + 50 * std::size_t(count)) {
    for (std::uint32_t f = 0; f < count; ++f) {
      std::array<P, 3> t;
      for (int v = 0; v < 3; ++v) {
        float xyz[3];
        std::memcpy(xyz, bytes.data() + 84 + 50 * std::size_t(f) + 12 * (v + 1), 12);
        t[std::size_t(v)] = {unit_m * xyz[0], unit_m * xyz[1], unit_m * xyz[2]};
      }
      faces.push_back(t);
    }
  } else {
    std::istringstream in(bytes);
    std::string word;
    std::vector<P> vertices;
    long line = 1;
    if (!(in >> word) || word != "solid") {
      fail(
          "neither a binary STL (84-byte header, 50 bytes a triangle) nor an ASCII one "
          "('solid ...')");
    }
    in.seekg(0);
    for (std::string text; std::getline(in, text); ++line) {
      std::istringstream l(text);
      if (!(l >> word) || word != "vertex") continue;
      P v;
      if (!(l >> v[0] >> v[1] >> v[2]) || !std::isfinite(v[0] + v[1] + v[2])) {
        fail(fmt::format("line {}: a vertex needs three finite numbers", line));
      }
      vertices.push_back(unit_m * v);
    }
    if (vertices.size() % 3 != 0) fail("its vertex count is not a multiple of 3");
    for (std::size_t k = 0; k < vertices.size(); k += 3) {
      faces.push_back({vertices[k], vertices[k + 1], vertices[k + 2]});
    }
  }
  if (faces.size() < 4)
    fail(fmt::format("{} triangles; a closed surface needs at least 4", faces.size()));
  TriangleMesh mesh;
  std::map<P, int> index;
  auto vertex = [&](const P& v) {
    const auto [it, fresh] = index.try_emplace(v, int(mesh.vertices_m.size()));
    if (fresh) mesh.vertices_m.push_back(v);
    return it->second;
  };
  std::map<std::pair<int, int>, int> edges;  // directed edge → uses
  for (const auto& f : faces) {
    const std::array<int, 3> t{vertex(f[0]), vertex(f[1]), vertex(f[2])};
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;  // a degenerate sliver
    mesh.triangles.push_back(t);
    for (int e = 0; e < 3; ++e) ++edges[{t[std::size_t(e)], t[std::size_t((e + 1) % 3)]}];
  }
  for (const auto& [edge, uses] : edges) {
    const auto back = edges.find({edge.second, edge.first});
    if (uses != 1 || back == edges.end() || back->second != 1) {
      fail(
          "not a closed, consistently oriented surface: an edge is not shared by exactly two "
          "triangles of opposite sense (repair the scan, e.g. with MeshLab, and export again)");
    }
  }
  if (mesh_volume(mesh) < 0) {
    for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
  }
  return mesh;
}

}  // namespace concal::analytic
