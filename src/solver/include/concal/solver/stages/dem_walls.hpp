// Stage "DEM walls": where a sphere meets a wall — a plane, a surface of revolution about a
// vertical axis (a cylinder or a cone's frustum: a container, the slump mould, a pipe), a solid
// box or a solid vertical cylinder (a disc: the pump's piston) —
// as the overlap and the contact normal the contact law (stages/dem_contact.hpp) takes. A wall is
// its shape's nominal surface (the SPH wall's particles lie behind it), moved by a translation
// offset and moving at a velocity (a lifted mould).
#pragma once

#include <cmath>
#include <cstdint>

#include "concal/analytic/hd.hpp"

namespace concal::solver {

enum class DemWallKind : std::uint8_t { plane = 0, revolution = 1, box = 2, disc = 3 };

struct DemWall {
  DemWallKind kind = DemWallKind::plane;
  double point_m[3] = {0, 0, 0};  // plane: a point on it; revolution, disc: the axis through (x, y)
  double normal[3] = {0, 0, 1};   // plane: unit, into the domain
  // revolution; a disc: z_min_m, z_max_m and radius_bottom_m
  double z_min_m = 0, z_max_m = 0, radius_bottom_m = 0, radius_top_m = 0;
  double min_m[3] = {0, 0, 0}, max_m[3] = {0, 0, 0};  // box (solid)
  double offset_m[3] = {0, 0, 0};                     // the wall's translation since the start
  double velocity_ms[3] = {0, 0, 0};
  int material = 0;
  bool active = true;  // false once the wall has left the computation
};

// The overlap of the sphere (centre x, radius r) with the wall (≤ 0: the gap), and the unit normal
// from the sphere towards the wall.
CONCAL_HD inline double dem_wall_overlap(const DemWall& w, const double x[3], double r,
                                         double n[3]) {
  using std::sqrt;
  const double q[3] = {x[0] - w.offset_m[0], x[1] - w.offset_m[1], x[2] - w.offset_m[2]};
  if (w.kind == DemWallKind::plane) {
    const double height = (q[0] - w.point_m[0]) * w.normal[0] +
                          (q[1] - w.point_m[1]) * w.normal[1] + (q[2] - w.point_m[2]) * w.normal[2];
    for (int a = 0; a < 3; ++a) n[a] = -w.normal[a];
    return r - height;
  }
  if (w.kind == DemWallKind::revolution) {
    // In the meridian half-plane (ρ, z): the distance to the segment from (r_bottom, z_min) to
    // (r_top, z_max), which also covers the rims.
    const double dx = q[0] - w.point_m[0], dy = q[1] - w.point_m[1];
    const double rho = sqrt(dx * dx + dy * dy);
    const double e[2] = {rho > 0 ? dx / rho : 1.0, rho > 0 ? dy / rho : 0.0};
    const double ax = w.radius_bottom_m, az = w.z_min_m;
    const double bx = w.radius_top_m - ax, bz = w.z_max_m - az;
    const double length2 = bx * bx + bz * bz;
    double t = length2 > 0 ? ((rho - ax) * bx + (q[2] - az) * bz) / length2 : 0.0;
    t = t < 0 ? 0.0 : (t > 1 ? 1.0 : t);
    const double d_rho = rho - (ax + t * bx), d_z = q[2] - (az + t * bz);
    const double distance = sqrt(d_rho * d_rho + d_z * d_z);
    const double inv = distance > 0 ? 1.0 / distance : 0.0;
    n[0] = -d_rho * inv * e[0];
    n[1] = -d_rho * inv * e[1];
    n[2] = -d_z * inv;
    return r - distance;
  }
  if (w.kind == DemWallKind::disc) {
    // A solid cylinder, in the meridian half-plane as above: from outside, the distance to the
    // nearest point of its rectangle (ρ ≤ R, z_min ≤ z ≤ z_max); from inside, through the
    // nearest of its side, top and bottom.
    const double dx = q[0] - w.point_m[0], dy = q[1] - w.point_m[1];
    const double rho = sqrt(dx * dx + dy * dy);
    const double e[2] = {rho > 0 ? dx / rho : 1.0, rho > 0 ? dy / rho : 0.0};
    const double radius = w.radius_bottom_m;
    const double d_rho = rho > radius ? radius - rho : 0.0;
    const double d_z =
        q[2] < w.z_min_m ? w.z_min_m - q[2] : (q[2] > w.z_max_m ? w.z_max_m - q[2] : 0.0);
    if (d_rho != 0 || d_z != 0) {
      const double distance = sqrt(d_rho * d_rho + d_z * d_z);
      n[0] = d_rho / distance * e[0];
      n[1] = d_rho / distance * e[1];
      n[2] = d_z / distance;
      return r - distance;
    }
    const double side = radius - rho, top = w.z_max_m - q[2], bottom = q[2] - w.z_min_m;
    if (side <= top && side <= bottom) {
      n[0] = -e[0];
      n[1] = -e[1];
      n[2] = 0;
      return r + side;
    }
    n[0] = n[1] = 0;
    n[2] = top <= bottom ? -1.0 : 1.0;
    return r + (top <= bottom ? top : bottom);
  }
  // A solid box: from outside, the distance to its nearest point; from inside, through the
  // nearest face.
  double nearest[3], d[3];
  bool inside = true;
  for (int a = 0; a < 3; ++a) {
    nearest[a] = q[a] < w.min_m[a] ? w.min_m[a] : (q[a] > w.max_m[a] ? w.max_m[a] : q[a]);
    d[a] = nearest[a] - q[a];
    inside = inside && d[a] == 0;
  }
  if (!inside) {
    const double distance = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    for (int a = 0; a < 3; ++a) n[a] = d[a] / distance;
    return r - distance;
  }
  double depth = INFINITY;
  int axis = 0;
  double side = 1;
  for (int a = 0; a < 3; ++a) {
    if (q[a] - w.min_m[a] < depth) depth = q[a] - w.min_m[a], axis = a, side = -1;
    if (w.max_m[a] - q[a] < depth) depth = w.max_m[a] - q[a], axis = a, side = 1;
  }
  // The sphere leaves through that face: the wall pushes it along the face's outward normal.
  for (int a = 0; a < 3; ++a) n[a] = a == axis ? -side : 0.0;
  return r + depth;
}

}  // namespace concal::solver
