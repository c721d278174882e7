// Stage "rigid motion": Newton–Euler for a free rigid body (seed Eqs. 17–19). The body's
// orientation is a unit quaternion from its principal (body) frame to the world, its inertia
// diagonal in that frame; velocity and angular velocity are world vectors. One sub-step is
// semi-implicit Euler (velocities from the loads, then the pose from the new velocities), the DEM
// literature's usual scheme, with Euler's equations in the body frame so that a clump's
// gyroscopic term is kept.
#pragma once

#include <cmath>

#include "concal/analytic/hd.hpp"

namespace concal::solver {

// Hamilton product a ⊗ b, quaternions as (w, x, y, z).
CONCAL_HD inline void quaternion_multiply(const double a[4], const double b[4], double out[4]) {
  const double r[4] = {a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
                       a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
                       a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
                       a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]};
  for (int k = 0; k < 4; ++k) out[k] = r[k];
}

// v rotated by the unit quaternion q (body frame → world); with `inverse`, world → body.
CONCAL_HD inline void quaternion_rotate(const double q[4], const double v[3], double out[3],
                                        bool inverse = false) {
  const double s = inverse ? -1.0 : 1.0;
  const double w = q[0], x = s * q[1], y = s * q[2], z = s * q[3];
  // v + 2w (u × v) + 2 u × (u × v), u = (x, y, z).
  const double t[3] = {2 * (y * v[2] - z * v[1]), 2 * (z * v[0] - x * v[2]),
                       2 * (x * v[1] - y * v[0])};
  out[0] = v[0] + w * t[0] + (y * t[2] - z * t[1]);
  out[1] = v[1] + w * t[1] + (z * t[0] - x * t[2]);
  out[2] = v[2] + w * t[2] + (x * t[1] - y * t[0]);
}

// The velocity V + ω × r of a rigid body's point at `arm` from its centre (seed Eq. 19).
CONCAL_HD inline void rigid_point_velocity(const double velocity[3], const double omega[3],
                                           const double arm[3], double out[3]) {
  out[0] = velocity[0] + omega[1] * arm[2] - omega[2] * arm[1];
  out[1] = velocity[1] + omega[2] * arm[0] - omega[0] * arm[2];
  out[2] = velocity[2] + omega[0] * arm[1] - omega[1] * arm[0];
}

// A free body's state and what it needs to move.
struct RigidState {
  double position_m[3];   // centre of mass
  double orientation[4];  // body frame → world
  double velocity_ms[3];
  double angular_velocity_rads[3];  // world frame
};

// One sub-step dt under force F [N] and torque T [N·m] about the centre of mass (world frame),
// mass m and principal inertia I (body frame).
CONCAL_HD inline void rigid_body_step(RigidState& s, double mass_kg, const double inertia[3],
                                      const double force_N[3], const double torque_Nm[3],
                                      double dt_s) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  for (int a = 0; a < 3; ++a) s.velocity_ms[a] += force_N[a] / mass_kg * dt_s;  // seed Eq. 17
  // Euler's equations in the body frame: I dω/dt = T − ω × Iω (seed Eq. 18 with the gyroscopic
  // term a non-spherical clump needs).
  double w[3], t[3];
  quaternion_rotate(s.orientation, s.angular_velocity_rads, w, true);
  quaternion_rotate(s.orientation, torque_Nm, t, true);
  const double Iw[3] = {inertia[0] * w[0], inertia[1] * w[1], inertia[2] * w[2]};
  const double gyro[3] = {w[1] * Iw[2] - w[2] * Iw[1], w[2] * Iw[0] - w[0] * Iw[2],
                          w[0] * Iw[1] - w[1] * Iw[0]};
  for (int a = 0; a < 3; ++a) w[a] += (t[a] - gyro[a]) / inertia[a] * dt_s;
  quaternion_rotate(s.orientation, w, s.angular_velocity_rads);
  for (int a = 0; a < 3; ++a) s.position_m[a] += s.velocity_ms[a] * dt_s;
  // q ← q ⊗ exp(ω_body dt / 2), renormalised against round-off.
  const double speed = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
  if (speed > 0) {
    const double half = 0.5 * speed * dt_s;
    const double k = sin(half) / speed;
    const double turn[4] = {cos(half), k * w[0], k * w[1], k * w[2]};
    quaternion_multiply(s.orientation, turn, s.orientation);
  }
  const double norm =
      sqrt(s.orientation[0] * s.orientation[0] + s.orientation[1] * s.orientation[1] +
           s.orientation[2] * s.orientation[2] + s.orientation[3] * s.orientation[3]);
  for (int a = 0; a < 4; ++a) s.orientation[a] /= norm;
}

}  // namespace concal::solver
