// The body table (bodies.hpp): prescribed motion against its closed forms, and the per-body load
// reduction (stages/body_loads.hpp) against a plain sum on the host, for 10 000 bodies, on every
// backend (the GPU's where one is present).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "concal/solver/bodies.hpp"
#include "concal/solver/device.hpp"
#include "concal/solver/engine.hpp"

namespace {

using namespace concal::solver;

TEST(BodyMotion, ATranslationTableIntegratesToTheTrapezoidsOfItsRows) {
  // v_x ramps 0 → 0.2 m/s over [0, 0.01] s and holds: x(t) = 10 t² for t ≤ 0.01, then
  // 0.001 + 0.2 (t − 0.01). The integral is exact for the piecewise-linear table, so any split of
  // [0, T] into sub-steps sums to x(T) to rounding.
  BodyMotion m;
  m.kind = MotionKind::translate;
  const MotionSample table[] = {{0.0, {0, 0, 0}}, {0.01, {0.2, 0, 0}}};
  m.table_count = 2;
  const auto exact = [](double t) { return t <= 0.01 ? 10 * t * t : 0.001 + 0.2 * (t - 0.01); };
  for (double dt : {1e-4, 3.3e-3, 0.02}) {
    double x = 0, t = 0;
    while (t < 0.05 - 1e-12) {
      double d[3];
      motion_integral(m, table, t, dt, d);
      x += d[0];
      t += dt;
      EXPECT_NEAR(x, exact(t), 1e-12) << "dt " << dt << " t " << t;
    }
  }
  double v[3];
  motion_value_at(m, table, 0.005, v);
  EXPECT_DOUBLE_EQ(v[0], 0.1);
  motion_value_at(m, table, 1.0, v);
  EXPECT_DOUBLE_EQ(v[0], 0.2);  // held after the last row
}

TEST(BodyMotion, ARotationTurnsOnlyBetweenItsStartAndStop) {
  // ω = 3 rad/s from 0.1 to 0.3 s: a step over [0, 1] s turns 0.6 rad and ends at rest; the pose's
  // quaternion turns by the same angle about the axis.
  BodyMotion m;
  m.kind = MotionKind::rotate;
  m.omega_rads = 3;
  m.start_s = 0.1;
  m.stop_s = 0.3;
  BodyStep step;
  BodyPose pose;
  advance_body(m, nullptr, 0.0, 1.0, &step, &pose);
  EXPECT_DOUBLE_EQ(step.angle_rad, 0.6);
  EXPECT_EQ(step.omega_rads, 0.0);
  EXPECT_NEAR(pose.orientation[0], std::cos(0.3), 1e-15);
  EXPECT_NEAR(pose.orientation[3], std::sin(0.3), 1e-15);
  // A table of angular speeds: ω ramps 0 → 2 rad/s over 1 s, so 1 rad by t = 1 s.
  const MotionSample table[] = {{0.0, {0, 0, 0}}, {1.0, {2, 0, 0}}};
  BodyMotion ramp;
  ramp.kind = MotionKind::rotate;
  ramp.table_count = 2;
  BodyPose p2;
  double angle = 0;
  for (int k = 0; k < 10; ++k) {
    advance_body(ramp, table, 0.1 * k, 0.1, &step, &p2);
    angle += step.angle_rad;
  }
  EXPECT_NEAR(angle, 1.0, 1e-12);
  EXPECT_NEAR(step.omega_rads, 2.0, 1e-12);
  EXPECT_NEAR(p2.angular_velocity_rads[2], 2.0, 1e-12);
}

// 10 000 bodies, their particles in runs (as the cell sort leaves a wall's particles) and
// scattered, with random forces: the reduction on the device must give the host's plain sums.
class BodyLoadsOn : public ::testing::TestWithParam<Backend> {};

TEST_P(BodyLoadsOn, EveryBodysSumsAreTheHostsPlainSums) {
  const Backend backend = GetParam();
  std::string why;
  if (backend == Backend::cuda && cuda_devices(&why).empty()) {
    GTEST_SKIP() << "no GPU visible: " << why;
  }
  constexpr int kBodies = 10000;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  EngineSetup setup;
  setup.physics.kernel = WendlandC2<double>::make(3, 0.05);
  setup.domain = {{-1, -1, -1}, {1, 1, 1}, {false, false, false}, {true, true, true}};
  setup.has_walls = true;
  setup.bodies.resize(kBodies);
  ParticleArrays<double> p;
  for (int k = 0; k < 200000; ++k) {
    // The first half in runs of 10 particles per body, the second half scattered.
    const int body = k < 100000 ? (k / 10) % kBodies : static_cast<int>(rng() % kBodies);
    const bool fluid = k % 13 == 0;
    p.add(fluid ? ParticleKind::fluid : ParticleKind::boundary, {u(rng), u(rng), u(rng)}, 1000,
          0.5 + 0.5 * u(rng), fluid ? -1 : body);
    p.ax.back() = u(rng);
    p.ay.back() = u(rng);
    p.az.back() = u(rng);
  }
  std::vector<LoadFrame> frames(kBodies);
  for (int b = 0; b < kBodies; ++b) {
    frames[b].point_m[0] = 0.1 * u(rng);
    frames[b].point_m[2] = 0.1 * u(rng);
    const double n = std::sqrt(2.0);
    frames[b].axis[0] = 1 / n;
    frames[b].axis[2] = 1 / n;
    if (b % 3 == 0) frames[b].axial_from_m = 0.0;  // only the half ahead of the point
  }
  auto engine = backend == Backend::cuda ? make_cuda_engine(setup)
                                         : make_cpu_engine(setup, backend == Backend::cpu_float);
  engine->upload(p);
  const auto loads = engine->body_loads(frames);
  ASSERT_EQ(loads.size(), static_cast<std::size_t>(kBodies));
  // The host's sums from what the engine holds (float engines hold rounded positions).
  ParticleArrays<double> q;
  engine->download(&q);
  std::vector<BodyLoad> expected(kBodies);
  double scale = 0;
  for (int i = 0; i < q.size(); ++i) {
    if (q.kind[i] != std::uint8_t(ParticleKind::boundary)) continue;
    const LoadFrame& f = frames[static_cast<std::size_t>(q.body[i])];
    const double r[3] = {q.x[i] - f.point_m[0], q.y[i] - f.point_m[1], q.z[i] - f.point_m[2]};
    const double along = r[0] * f.axis[0] + r[1] * f.axis[1] + r[2] * f.axis[2];
    if (along < f.axial_from_m) continue;
    const double F[3] = {q.mass[i] * q.ax[i], q.mass[i] * q.ay[i], q.mass[i] * q.az[i]};
    BodyLoad& e = expected[static_cast<std::size_t>(q.body[i])];
    for (int a = 0; a < 3; ++a) e.force_N[a] += F[a];
    e.torque_Nm[0] += r[1] * F[2] - r[2] * F[1];
    e.torque_Nm[1] += r[2] * F[0] - r[0] * F[2];
    e.torque_Nm[2] += r[0] * F[1] - r[1] * F[0];
    double perp[3], d = 0;
    for (int a = 0; a < 3; ++a) {
      perp[a] = r[a] - along * f.axis[a];
      d += perp[a] * perp[a];
    }
    d = std::sqrt(d);
    if (d > 0) e.radial_N += (F[0] * perp[0] + F[1] * perp[1] + F[2] * perp[2]) / d;
    scale = std::max(scale, std::abs(F[0]) + std::abs(F[1]) + std::abs(F[2]));
  }
  // Each body sums ~20 terms of size ≤ `scale`: rounding in double is ~1e-15 of it. The float
  // engines round each particle's mass and acceleration before the double sum (1e-7 relative per
  // term), and positions to 1e-7 m.
  const double tolerance = (backend == Backend::cpu ? 1e-12 : 1e-5) * scale;
  int checked = 0;
  for (int b = 0; b < kBodies; ++b) {
    const BodyLoad& got = loads[static_cast<std::size_t>(b)];
    const BodyLoad& want = expected[static_cast<std::size_t>(b)];
    for (int a = 0; a < 3; ++a) {
      ASSERT_NEAR(got.force_N[a], want.force_N[a], tolerance) << "body " << b;
      ASSERT_NEAR(got.torque_Nm[a], want.torque_Nm[a], 3 * tolerance) << "body " << b;
    }
    ASSERT_NEAR(got.radial_N, want.radial_N, 3 * tolerance) << "body " << b;
    checked += want.force_N[0] != 0;
  }
  EXPECT_EQ(checked, kBodies);  // every body had terms (no body left out by the test itself)
}

std::string backend_name(const ::testing::TestParamInfo<Backend>& param) {
  std::string name = to_string(param.param);
  for (char& c : name) c = c == '-' ? '_' : c;
  return name;
}

INSTANTIATE_TEST_SUITE_P(Backends, BodyLoadsOn,
                         ::testing::Values(Backend::cpu, Backend::cpu_float, Backend::cuda),
                         backend_name);

}  // namespace
