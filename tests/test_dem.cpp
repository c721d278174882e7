// The DEM engine (solver/dem.hpp): conservation, a clump coming to rest, bad setups, CPU–GPU
// parity. The single-impact verification cases (dem-normal-impact, dem-restitution,
// dem-oblique-impact) run in test_solver's Verification suite.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <random>
#include <string>

#include "concal/analytic/errors.hpp"
#include "concal/analytic/stone.hpp"
#include "concal/solver/dem.hpp"
#include "concal/solver/device.hpp"
#include "concal/solver/run_loop.hpp"
#include "concal/solver/scene.hpp"
#include "concal/solver/simulation.hpp"
#include "concal/solver/stages/rigid_motion.hpp"

using namespace concal::solver;

namespace {

DemMaterial gravel() {
  DemMaterial m;
  m.solid = {5e10, 0.25};
  m.restitution = 0.3;
  m.friction = 0.5;
  m.density_kgm3 = 2600;
  return m;
}

void add_body(DemSetup& s, DemBody body, const std::vector<DemSphere>& spheres) {
  body.sphere_begin = static_cast<int>(s.spheres.size());
  body.sphere_count = static_cast<int>(spheres.size());
  for (DemSphere sphere : spheres) {
    sphere.body = static_cast<int>(s.bodies.size());
    s.spheres.push_back(sphere);
  }
  s.bodies.push_back(body);
}

// 125 spheres of 4–10 mm on a jittered lattice, all moving towards the centre: many collisions,
// no walls, no gravity.
DemSetup converging_cloud() {
  DemSetup s;
  s.materials = {gravel()};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> radius(0.004, 0.010), jitter(-0.002, 0.002);
  for (int k = 0; k < 125; ++k) {
    const double r = radius(rng);
    const double c[3] = {0.022 * (k % 5 - 2) + jitter(rng), 0.022 * ((k / 5) % 5 - 2) + jitter(rng),
                         0.022 * (k / 25 - 2) + jitter(rng)};
    DemBody b = solid_sphere_body(r, 2600, c);
    for (int a = 0; a < 3; ++a) b.velocity_ms[a] = -2.0 * c[a] / 0.044 + jitter(rng) * 100;
    b.angular_velocity_rads[2] = 50 * jitter(rng) / 0.002;
    DemSphere sphere;
    sphere.radius_m = r;
    add_body(s, b, {sphere});
  }
  for (int a = 0; a < 3; ++a) {
    s.domain_min_m[a] = -0.1;
    s.domain_max_m[a] = 0.1;
  }
  return s;
}

struct Momenta {
  double linear[3] = {0, 0, 0}, angular[3] = {0, 0, 0}, scale = 0;
};

// Σ m v and Σ (m c × v + R I Rᵀ ω) about the origin.
Momenta momenta(const std::vector<DemBody>& bodies) {
  Momenta out;
  for (const DemBody& b : bodies) {
    const double* c = b.position_m;
    const double* v = b.velocity_ms;
    double w_body[3], spin[3];
    quaternion_rotate(b.orientation, b.angular_velocity_rads, w_body, true);
    for (int a = 0; a < 3; ++a) w_body[a] *= b.inertia_kgm2[a];
    quaternion_rotate(b.orientation, w_body, spin);
    const double orbital[3] = {c[1] * v[2] - c[2] * v[1], c[2] * v[0] - c[0] * v[2],
                               c[0] * v[1] - c[1] * v[0]};
    for (int a = 0; a < 3; ++a) {
      out.linear[a] += b.mass_kg * v[a];
      out.angular[a] += b.mass_kg * orbital[a] + spin[a];
    }
    out.scale += b.mass_kg * std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  }
  return out;
}

bool gpu_here(std::string* why) {
  if (!built_with_cuda()) {
    *why = "this build has no CUDA backend";
    return false;
  }
  return !cuda_devices(why).empty();
}

}  // namespace

// Contacts are equal and opposite at one point: Σ m v and the total angular momentum stay as they
// were to round-off (1e-12 of Σ m|v|, and of it times the cloud's size for the angular part)
// through a few thousand collisions with friction and damping.
namespace {

// The setup's first body after `seconds` over the plane z = 0 (the default wall) in a 0.2 m box,
// and the contacts of the last sub-step.
std::pair<DemBody, int> settled_on_the_plane(DemSetup s, double seconds) {
  s.walls.push_back({});
  for (int k = 0; k < 3; ++k) {
    s.domain_min_m[k] = -0.1;
    s.domain_max_m[k] = 0.1;
  }
  auto dem = make_dem_engine(s, Backend::cpu);
  const int steps = static_cast<int>(std::lround(seconds / 1e-3));
  for (int k = 0; k < steps; ++k) dem->advance(1e-3);
  return {dem->bodies()[0], dem->stats().contacts};
}

}  // namespace

TEST(Dem, ConservesMomentumThroughCollisions) {
  const DemSetup s = converging_cloud();
  auto dem = make_dem_engine(s, Backend::cpu);
  const Momenta before = momenta(dem->bodies());
  int most_contacts = 0;
  for (int k = 0; k < 40; ++k) {  // 20 ms: the spheres close the gaps and pile up
    dem->advance(500 * dem->sub_step_s());
    most_contacts = std::max(most_contacts, dem->stats().contacts);
  }
  const Momenta after = momenta(dem->bodies());
  EXPECT_GT(most_contacts, 20) << "the cloud should collide";
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(after.linear[a], before.linear[a], 1e-12 * before.scale) << a;
    EXPECT_NEAR(after.angular[a], before.angular[a], 1e-12 * before.scale * 0.1) << a;
  }
}

// A dumbbell (two 8 mm spheres 20 mm apart) dropped tilted on a plane under gravity comes to rest
// lying on both spheres: the centre at the spheres' radius above the plane (less the static Hertz
// overlap, under a micrometre here), the axis horizontal.
TEST(Dem, ClumpComesToRestLyingOnThePlane) {
  DemSetup s;
  s.materials = {gravel()};
  s.gravity_ms2[2] = -9.81;
  const double r = 0.008, half = 0.01, rho = 2600;
  const double m_sphere = rho * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  DemBody b;
  b.mass_kg = 2 * m_sphere;
  // Principal inertia of two solid spheres at ±half along the body x axis.
  const double own = 0.4 * m_sphere * r * r;
  b.inertia_kgm2[0] = 2 * own;
  b.inertia_kgm2[1] = b.inertia_kgm2[2] = 2 * (own + m_sphere * half * half);
  const double tilt = 0.4;  // rad about y
  b.orientation[0] = std::cos(tilt / 2);
  b.orientation[2] = std::sin(tilt / 2);
  b.position_m[2] = 0.03;
  DemSphere a, c;
  a.radius_m = c.radius_m = r;
  a.offset_m[0] = -half;
  c.offset_m[0] = half;
  add_body(s, b, {a, c});
  const auto [end, contacts] = settled_on_the_plane(s, 0.6);
  double axis[3];
  const double x_axis[3] = {1, 0, 0};
  quaternion_rotate(end.orientation, x_axis, axis);
  EXPECT_NEAR(end.position_m[2], r, 1e-6);
  EXPECT_NEAR(axis[2], 0.0, 1e-3);
  EXPECT_LT(std::hypot(end.velocity_ms[0], end.velocity_ms[1], end.velocity_ms[2]), 1e-3);
  EXPECT_EQ(contacts, 2);
}

// A fitted ellipsoid (a clump of up to 16 spheres, 20 mm intermediate, I/L 0.6, S/I 0.7) dropped
// tilted onto a plane comes to rest on its flat side, as an ellipsoid does: its short principal
// axis within 15° of the vertical (the clump's flat side is bumpy, three of its spheres carry
// it: 9.7° measured) and its centre of mass as high as its lowest sphere reaches below it in the
// pose it rests in, less the static Hertz overlap (F/k_n)^{2/3} of this soft material (7.8 µm
// measured with its weight on a few spheres of ~3 mm; 15 µm allowed), at the short half-side's
// height to the box's 5 %. The material is soft (E = 1e8 Pa)
// for sub-steps 20× longer; rolling friction (μ_r = 0.1) stands for the damping of rocking that a
// clump rolling on smooth spheres lacks (without it the stone rocked on for seconds).
TEST(Dem, AnEllipsoidalClumpComesToRestOnItsFlatSide) {
  const concal::analytic::Clump c = concal::analytic::sized(
      concal::analytic::ellipsoid_clump(concal::analytic::semi_axes_for(0.6, 0.7)), 0.02);
  DemSetup s;
  DemMaterial m = gravel();
  m.solid = {1e8, 0.25};
  m.rolling_friction = 0.1;
  s.materials = {m};
  s.gravity_ms2[2] = -9.81;
  DemBody b;
  b.mass_kg = m.density_kgm3 * c.volume_m3;
  for (int a = 0; a < 3; ++a) b.inertia_kgm2[a] = m.density_kgm3 * c.inertia_m5[std::size_t(a)];
  // 35° about (1, 1, 0)/√2: neither axis starts vertical.
  const double half = 0.5 * 35 * std::numbers::pi / 180;
  b.orientation[0] = std::cos(half);
  b.orientation[1] = b.orientation[2] = std::sin(half) / std::sqrt(2.0);
  b.position_m[2] = 0.03;
  std::vector<DemSphere> spheres;
  for (const auto& sp : c.spheres) {
    DemSphere d;
    d.radius_m = sp.radius_m;
    for (int a = 0; a < 3; ++a) d.offset_m[a] = sp.center_m[std::size_t(a)];
    spheres.push_back(d);
  }
  add_body(s, b, spheres);
  const DemBody end = settled_on_the_plane(s, 1.0).first;
  double short_axis[3];
  const double z_axis[3] = {0, 0, 1};
  quaternion_rotate(end.orientation, z_axis, short_axis);
  EXPECT_GT(std::abs(short_axis[2]), std::cos(15 * std::numbers::pi / 180)) << short_axis[2];
  double reach = 0;
  for (const auto& sp : c.spheres) {
    double world[3];
    const double offset[3] = {sp.center_m[0], sp.center_m[1], sp.center_m[2]};
    quaternion_rotate(end.orientation, offset, world);
    reach = std::max(reach, sp.radius_m - world[2]);
  }
  EXPECT_NEAR(end.position_m[2], reach, 1.5e-5);
  EXPECT_LT(end.position_m[2], reach);
  EXPECT_NEAR(end.position_m[2], 0.5 * c.extent_m[2], 0.05 * c.extent_m[2]);
  EXPECT_LT(std::hypot(end.velocity_ms[0], end.velocity_ms[1], end.velocity_ms[2]), 1e-3);
}

// A sphere rolling on a plane (1 m/s, ω = v/R) with rolling friction μ_r = 0.1 slows at
// (5/7) μ_r g (the torque μ_r R F_n against rolling, with the friction force keeping it rolling:
// m a = −F, I a/R = F R − μ_r R m g) and stops after v²/(2a) = 0.7136 m, 1.427 s (measured
// 0.7133 m, −0.04 %, and within the 0.01 s the stop is looked for at); without it, it rolls on.
// 1 % of the distance leaves room for the start, where the sphere settles onto the plane.
TEST(Dem, RollingFrictionStopsARollingSphereWhereTheoryDoes) {
  auto roll = [](double rolling_friction, int intervals) {
    DemSetup s;
    DemMaterial m = gravel();
    m.solid = {1e8, 0.25};  // soft: longer sub-steps, the same rolling
    m.rolling_friction = rolling_friction;
    s.materials = {m};
    s.gravity_ms2[2] = -9.81;
    const double r = 0.01;
    const double centre[3] = {-0.9, 0, r};
    DemBody b = solid_sphere_body(r, m.density_kgm3, centre);
    b.velocity_ms[0] = 1.0;
    b.angular_velocity_rads[1] = 1.0 / r;  // rolling: ω × (−r ẑ) = v x̂
    DemSphere sphere;
    sphere.radius_m = r;
    add_body(s, b, {sphere});
    s.walls.push_back({});
    for (int k = 0; k < 3; ++k) {
      s.domain_min_m[k] = -1.0;
      s.domain_max_m[k] = 1.0;
    }
    auto dem = make_dem_engine(s, Backend::cpu);
    double stopped_at = -1;
    for (int k = 0; k < intervals && stopped_at < 0; ++k) {
      dem->advance(0.01);
      if (dem->bodies()[0].velocity_ms[0] < 1e-4) stopped_at = dem->time_s();
    }
    return std::pair{dem->bodies()[0], stopped_at};
  };
  const double mu_r = 0.1, a = 5.0 / 7.0 * mu_r * 9.81;
  const auto [braked, stop_s] = roll(mu_r, 200);
  EXPECT_NEAR(braked.position_m[0] + 0.9, 1.0 / (2 * a), 0.01 / (2 * a));
  EXPECT_NEAR(stop_s, 1.0 / a, 0.02);
  const auto [free, never] = roll(0.0, 50);  // 0.5 s: braked, it would have lost 0.35 m/s
  EXPECT_LT(never, 0) << "without rolling friction the sphere rolls on";
  EXPECT_NEAR(free.velocity_ms[0], 1.0, 0.01);
}

TEST(Dem, RejectsASetupWhoseBodiesDoNotHoldTheirSpheres) {
  DemSetup s = converging_cloud();
  s.bodies[3].sphere_count = 2;
  try {
    make_dem_engine(s, Backend::cpu);
    FAIL() << "accepted";
  } catch (const concal::InvalidParameter& e) {
    EXPECT_NE(std::string(e.what()).find("body 4"), std::string::npos) << e.what();
  }
  s = converging_cloud();
  s.materials[0].restitution = 0;
  EXPECT_THROW(make_dem_engine(s, Backend::cpu), concal::InvalidParameter);
}

// More contacts on one sphere than it has history slots for is an error, never a dropped pair.
TEST(Dem, TooManyContactsOnOneSphereIsAnError) {
  DemSetup s;
  s.materials = {gravel()};
  for (int k = 0; k < kDemContactSlots + 3; ++k) {
    const double c[3] = {1e-4 * k, 0, 0};
    DemSphere sphere;
    sphere.radius_m = 0.005;
    add_body(s, solid_sphere_body(0.005, 2600, c), {sphere});
  }
  auto dem = make_dem_engine(s, Backend::cpu);
  try {
    dem->advance(dem->sub_step_s());
    FAIL() << "accepted";
  } catch (const concal::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("more than"), std::string::npos) << e.what();
  }
}

// Both backends run the same kernels in double: after 300 sub-steps of the colliding cloud the
// poses agree to 1e-9 m (round-off and the GPU's fused multiply-adds, not a different scheme).
TEST(Dem, CpuAndGpuAgree) {
  std::string why;
  if (!gpu_here(&why)) GTEST_SKIP() << why;
  const DemSetup s = converging_cloud();
  auto cpu = make_dem_engine(s, Backend::cpu);
  auto gpu = make_dem_engine(s, Backend::cuda);
  cpu->advance(300 * cpu->sub_step_s());
  gpu->advance(300 * gpu->sub_step_s());
  const auto a = cpu->bodies(), b = gpu->bodies();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(a[i].position_m[k], b[i].position_m[k], 1e-9) << i;
  }
  EXPECT_EQ(cpu->stats().contacts, gpu->stats().contacts);
}

// The wall shapes' overlaps and normals against geometry worked by hand.
TEST(DemWalls, OverlapAndNormalOfEachShape) {
  double n[3];
  DemWall cylinder;
  cylinder.kind = DemWallKind::revolution;
  cylinder.z_max_m = 0.3;
  cylinder.radius_bottom_m = cylinder.radius_top_m = 0.1;
  const double inside[3] = {0.095, 0, 0.1};
  EXPECT_NEAR(dem_wall_overlap(cylinder, inside, 0.01, n), 0.005, 1e-12);
  EXPECT_NEAR(n[0], 1.0, 1e-12);  // towards the wall: outwards
  // A cone's frustum (0.1 m at the base, 0.05 m at 0.3 m): from outside, the distance across its
  // slanted side, (ρ − r(z)) cos α with tan α = 0.05 / 0.3.
  DemWall cone = cylinder;
  cone.radius_top_m = 0.05;
  const double outside[3] = {0, 0.08, 0.15};
  const double alpha = std::atan(0.05 / 0.3);
  EXPECT_NEAR(dem_wall_overlap(cone, outside, 0.01, n), 0.01 - 0.005 * std::cos(alpha), 1e-12);
  EXPECT_NEAR(n[1], -std::cos(alpha), 1e-12);
  EXPECT_NEAR(n[2], -std::sin(alpha), 1e-12);
  // Lifted 0.1 m by its offset, the cone's radius at the sphere's height is 0.0917 m: the sphere
  // is inside it now, 11.5 mm from its side.
  cone.offset_m[2] = 0.1;
  EXPECT_NEAR(dem_wall_overlap(cone, outside, 0.01, n),
              0.01 - ((0.1 - 0.05 * 0.05 / 0.3) - 0.08) * std::cos(alpha), 1e-12);
  EXPECT_NEAR(n[1], std::cos(alpha), 1e-12);
  DemWall box;
  box.kind = DemWallKind::box;
  box.max_m[0] = box.max_m[1] = box.max_m[2] = 1;
  const double above[3] = {0.5, 0.5, 1.004};
  EXPECT_NEAR(dem_wall_overlap(box, above, 0.01, n), 0.006, 1e-12);
  EXPECT_NEAR(n[2], -1.0, 1e-12);
  const double corner[3] = {1.003, 1.004, 0.5};
  EXPECT_NEAR(dem_wall_overlap(box, corner, 0.01, n), 0.005, 1e-12);
  // A disc (the piston: R 0.05 m, z from −0.04 to 0), met on its face, at its rim's edge and from
  // inside nearer its side than its faces.
  DemWall disc;
  disc.kind = DemWallKind::disc;
  disc.point_m[0] = 0.2;
  disc.z_min_m = -0.04;
  disc.radius_bottom_m = 0.05;
  const double on_face[3] = {0.21, 0, 0.007};
  EXPECT_NEAR(dem_wall_overlap(disc, on_face, 0.01, n), 0.003, 1e-12);
  EXPECT_NEAR(n[2], -1.0, 1e-12);                            // towards the wall: down onto the face
  const double at_edge[3] = {0.2 + 0.05 + 0.003, 0, 0.004};  // 5 mm from the rim's corner
  EXPECT_NEAR(dem_wall_overlap(disc, at_edge, 0.01, n), 0.005, 1e-12);
  EXPECT_NEAR(n[0], -0.6, 1e-12);
  EXPECT_NEAR(n[2], -0.8, 1e-12);
  const double in_rim[3] = {0.2, 0.048, -0.02};  // 2 mm inside the side, 20 mm from each face
  EXPECT_NEAR(dem_wall_overlap(disc, in_rim, 0.01, n), 0.012, 1e-12);
  EXPECT_NEAR(n[1], -1.0, 1e-12);
}

// A sphere of R 10 mm (gravel, e = 0.5) thrown from `centre` at `velocity` at one wall, after 10
// ms: one bounce at 20 sub-steps per Rayleigh time, e within 1 % (docs/dem.md).
DemBody bounce_off(const DemWall& wall, const double centre[3], const double velocity[3],
                   Backend backend) {
  DemSetup s;
  s.materials = {gravel()};
  s.materials[0].restitution = 0.5;
  s.walls = {wall};
  DemBody b = solid_sphere_body(0.01, 2600, centre);
  for (int a = 0; a < 3; ++a) b.velocity_ms[a] = velocity[a];
  DemSphere sphere;
  sphere.radius_m = 0.01;
  add_body(s, b, {sphere});
  for (int a = 0; a < 3; ++a) {
    s.domain_min_m[a] = -0.1;
    s.domain_max_m[a] = 0.1;
  }
  s.rayleigh_fraction = 0.05;
  auto dem = make_dem_engine(s, backend);
  for (int k = 0; k < 100; ++k) dem->advance(1e-4);
  return dem->bodies()[0];
}

// Thrown at a container's wall from inside, it rebounds with its restitution, back towards the
// axis, and stays inside.
TEST(DemWalls, SphereReboundsFromTheInsideOfACylinder) {
  DemWall cylinder;
  cylinder.kind = DemWallKind::revolution;
  cylinder.z_min_m = -0.1;
  cylinder.z_max_m = 0.1;
  cylinder.radius_bottom_m = cylinder.radius_top_m = 0.05;
  const double c[3] = {0.035, 0, 0}, v[3] = {1.0, 0, 0};
  const DemBody end = bounce_off(cylinder, c, v, Backend::cpu);
  EXPECT_NEAR(end.velocity_ms[0], -0.5, 0.01);
  EXPECT_LT(end.position_m[0], 0.04);
}

// Falling at 1 m/s onto a piston's face (a disc wall, off-centre), it rebounds straight up at e
// of that.
DemBody bounce_on_a_piston(Backend backend) {
  DemWall piston;
  piston.kind = DemWallKind::disc;
  piston.z_min_m = -0.04;
  piston.radius_bottom_m = 0.06;
  const double c[3] = {0.02, 0, 0.015}, v[3] = {0, 0, -1.0};
  return bounce_off(piston, c, v, backend);
}

TEST(DemWalls, SphereReboundsFromAPistonsFace) {
  const DemBody end = bounce_on_a_piston(Backend::cpu);
  EXPECT_NEAR(end.velocity_ms[2], 0.5, 0.005);
  EXPECT_NEAR(end.velocity_ms[0], 0.0, 1e-12);
  EXPECT_GT(end.position_m[2], 0.01);  // above the face
}

TEST(DemWalls, SphereReboundsFromAPistonsFaceOnTheGpu) {
  std::string why;
  if (!gpu_here(&why)) GTEST_SKIP() << why;
  const DemBody cpu = bounce_on_a_piston(Backend::cpu), gpu = bounce_on_a_piston(Backend::cuda);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(gpu.position_m[k], cpu.position_m[k], 1e-9) << k;
}

// Two spheres thrown at each other: with one taken out first (a piece that has left the domain)
// the other passes through where it was, untouched, and the retired one stays still.
TEST(Dem, ARetiredBodyTouchesNothingAndStays) {
  DemSetup s;
  s.materials = {gravel()};
  for (double x : {-0.03, 0.03}) {
    const double c[3] = {x, 0, 0};
    DemBody b = solid_sphere_body(0.01, 2600, c);
    b.velocity_ms[0] = x < 0 ? 1.0 : -1.0;
    DemSphere sphere;
    sphere.radius_m = 0.01;
    add_body(s, b, {sphere});
  }
  auto dem = make_dem_engine(s, Backend::cpu);
  dem->retire(1);
  for (int k = 0; k < 60; ++k) dem->advance(1e-3);  // 60 ms: 6 cm, through the other's place
  const auto bodies = dem->bodies();
  EXPECT_NEAR(bodies[0].velocity_ms[0], 1.0, 1e-12);
  EXPECT_NEAR(bodies[0].position_m[0], 0.03, 1e-9);
  EXPECT_FALSE(bodies[1].present);
  EXPECT_EQ(bodies[1].velocity_ms[0], 0.0);
  EXPECT_NEAR(bodies[1].position_m[0], 0.03, 1e-12);
  EXPECT_THROW(dem->retire(2), concal::InvalidParameter);
}

// ---- Aggregate in paste: the DEM bodies coupled to the SPH paste (Simulation). ----

namespace {

// A box of Newtonian liquid (ρ 1000 kg/m³, μ 20 Pa·s: a paste's viscosity damps the column's
// acoustic ringing within a few periods) with one sphere of R = 15 mm = 3 spacings in it.
Scene sphere_in_liquid(const std::string& extra_sim, const std::string& walls,
                       const std::string& sphere, double end_time_s, double mu_Pas = 20.0,
                       const std::string& integration = "explicit") {
  Scene s = parse_scene(R"(
[simulation]
dimension = 3
particle_spacing_m = 0.005
smoothing_factor = 1.0
end_time_s = 1.0
cfl = 0.3
wall_pressure = "extrapolated"
)" + extra_sim + R"(
[solver]
viscosity_integration = ")" +
                            integration + R"("
[domain]
min_m = [0.0, 0.0, -0.02]
max_m = [0.08, 0.08, 0.1]
[material]
density_kgm3 = 1000.0
sound_speed_ms = 10.0
model = "newtonian"
mu_Pas = )" + std::to_string(mu_Pas) +
                            R"(
[[fluid]]
shape = "box"
min_m = [0.0, 0.0, 0.0]
max_m = [0.08, 0.08, 0.08]
)" + walls + "\n[[aggregate]]\n" +
                            sphere,
                        "sphere_in_liquid.toml");
  s.end_time_s = end_time_s;
  return s;
}

const char* kBase = R"(
[[wall]]
name = "base"
shape = "plane"
point_m = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
)";

double sphere_volume(double r) {
  return 4.0 / 3.0 * std::numbers::pi * r * r * r;
}

// The liquid's momentum plus the first piece's (of mass sphere_kg) [kg·m/s]; the liquid's mass in
// *liquid_kg when given.
std::array<double, 3> total_momentum(Simulation& sim, double sphere_kg,
                                     double* liquid_kg = nullptr) {
  const auto& p = sim.snapshot();
  std::array<double, 3> sum{};
  double liquid = 0;
  for (int i = 0; i < p.size(); ++i) {
    if (p.kind[i] != std::uint8_t(ParticleKind::fluid)) continue;
    liquid += p.mass[i];
    sum[0] += p.mass[i] * p.vx[i];
    sum[1] += p.mass[i] * p.vy[i];
    sum[2] += p.mass[i] * p.vz[i];
  }
  const auto& v = sim.aggregates().at(0).velocity_ms;
  for (int a = 0; a < 3; ++a) sum[std::size_t(a)] += sphere_kg * v[a];
  if (liquid_kg) *liquid_kg = liquid;
  return sum;
}

}  // namespace

// A sphere of R 15 mm and 2500 kg/m³ at `centre_m`, thrown at `velocity_ms` (TOML arrays), in a
// weightless liquid filling an 80 mm box periodic along every axis.
Scene thrown_sphere_in_periodic_box(const std::string& centre_m, const std::string& velocity_ms,
                                    double end_time_s) {
  Scene s = sphere_in_liquid("gravity_ms2 = [0.0, 0.0, 0.0]", "",
                             "center_m = " + centre_m + "\nradius_m = 0.015\n" +
                                 "density_kgm3 = 2500.0\nvelocity_ms = " + velocity_ms + "\n",
                             end_time_s);
  s.domain_min_m = {0, 0, 0};
  s.domain_max_m = {0.08, 0.08, 0.08};
  s.periodic = {true, true, true};
  return s;
}

// A fully periodic box without gravity: a sphere (2.5× the liquid's density) thrown at 0.1 m/s
// gives its momentum to the liquid through the pair terms, whose reaction is its load, so the
// total stays to round-off (1e-10 of it), while the sphere loses most of its speed.
TEST(Aggregate, ExchangesMomentumWithThePasteWithoutLoss) {
  Scene s = thrown_sphere_in_periodic_box("[0.04, 0.04, 0.04]", "[0.1, 0.05, 0.0]", 0.02);
  Simulation sim(s, Backend::cpu);
  const double mass = 2500 * sphere_volume(0.015);
  auto total = [&] { return total_momentum(sim, mass); };
  const auto before = total();
  const auto summary = sim.run({});
  ASSERT_FALSE(summary.failed) << summary.failure;
  const auto after = total();
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(after[std::size_t(a)], before[std::size_t(a)], 1e-10 * std::abs(before[0])) << a;
  }
  EXPECT_LT(sim.aggregates()[0].velocity_ms[0], 0.05) << "the liquid should slow the sphere";
  // The DEM stage is in the run's stage list only because the scene has aggregate.
  const auto& stages = summary.stages;
  EXPECT_TRUE(std::any_of(stages.begin(), stages.end(),
                          [](const std::string& n) { return n.rfind("aggregate", 0) == 0; }));
}

// The same throw into a liquid 1000 times more viscous, with implicit viscosity: the liquid's grip
// on the sphere over a step, 6πμR·dt/m ≈ 24, is far beyond what an explicit coupling follows (it
// refuses such a scene). The solve that finds the sphere's velocity with the liquid's is the
// exact reaction of the liquid's rows, so with its tolerance at round-off the total momentum stays
// to 1e-10 of it (measured 3e-12; at the default tolerance and floor, 2e-4: the floor's RMS speed
// over the liquid's mass). The sphere reaches the common velocity P/M within 1 % of its start
// speed in three steps and never undershoots it (relaxing the sphere's ghost velocities toward the
// last solve's, as the walls' are, would swing it ±60 % from step to step: engine_impl.hpp).
TEST(Aggregate, CoupledSolveKeepsMomentumAtAStiffGrip) {
  Scene s = sphere_in_liquid("gravity_ms2 = [0.0, 0.0, 0.0]", "",
                             "center_m = [0.04, 0.04, 0.04]\nradius_m = 0.015\n"
                             "density_kgm3 = 2500.0\nvelocity_ms = [0.1, 0.05, 0.0]\n",
                             0.02, 20000.0, "implicit");
  s.solver.implicit.cg_tolerance = 1e-12;
  s.solver.implicit.cg_floor_c0 = 0;
  s.domain_min_m = {0, 0, 0};
  s.domain_max_m = {0.08, 0.08, 0.08};
  s.periodic = {true, true, true};
  Simulation sim(s, Backend::cpu);
  const double mass = 2500 * sphere_volume(0.015);
  double fluid_mass = 0;
  auto total = [&] { return total_momentum(sim, mass, &fluid_mass); };
  const auto before = total();
  double slowest = 1e9;
  auto watch = OnEachStep::watching([&](Simulation& run, const StepInfo&) {
    slowest = std::min(slowest, run.aggregates()[0].velocity_ms[0]);
  });
  const auto summary = sim.run({}, {&watch});
  ASSERT_FALSE(summary.failed) << summary.failure;
  const auto after = total();
  const double common = before[0] / (fluid_mass + mass);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(after[std::size_t(a)], before[std::size_t(a)], 1e-10 * std::abs(before[0])) << a;
  }
  EXPECT_NEAR(sim.aggregates()[0].velocity_ms[0], common, 0.001);
  EXPECT_GT(slowest, common - 0.001) << "the sphere overshot the common velocity";
}

namespace {

// A piece of the liquid's density (its [[aggregate]] keys) in the liquid under gravity, 0.2 s:
// the piece at the end, its mean vertical load over the second half, and its volume.
struct AtRest {
  DemBody body;
  double load_N = 0, volume_m3 = 0;
};
AtRest neutrally_buoyant(const std::string& piece, Backend backend) {
  Scene s = sphere_in_liquid("gravity_ms2 = [0.0, 0.0, -9.81]", kBase,
                             piece + "density_kgm3 = 1000.0\n", 0.2);
  s.periodic = {true, true, false};
  Simulation sim(s, backend);
  double sum = 0;
  int samples = 0;
  auto watch = OnEachStep::watching([&](Simulation& run, const StepInfo&) {
    if (run.time_s() < 0.1) return;
    sum += run.measure_body_loads()[std::size_t(run.aggregate_body(0))].force_N[2];
    ++samples;
  });
  const auto summary = sim.run({}, {&watch});
  EXPECT_FALSE(summary.failed) << summary.failure;
  return {sim.aggregates()[0], sum / std::max(samples, 1), s.aggregates[0].volume_m3()};
}

// Its load is Archimedes' to 2 %, it moves less than 5 % of 15 mm and does not spin up.
void expect_it_stays(const AtRest& r, const char* what) {
  const double archimedes = 1000 * 9.81 * r.volume_m3;
  std::printf("%s: load %.5g N against rho g V %.5g N (%+.2f %%)\n", what, r.load_N, archimedes,
              100 * (r.load_N / archimedes - 1));
  EXPECT_NEAR(r.load_N, archimedes, 0.02 * archimedes);
  const DemBody& b = r.body;
  const double moved =
      std::hypot(b.position_m[0] - 0.04, b.position_m[1] - 0.04, b.position_m[2] - 0.04);
  EXPECT_LT(moved, 0.05 * 0.015);
  EXPECT_LT(std::hypot(b.velocity_ms[0], b.velocity_ms[1], b.velocity_ms[2]), 0.01);
  EXPECT_LT(std::hypot(b.angular_velocity_rads[0], b.angular_velocity_rads[1],
                       b.angular_velocity_rads[2]),
            0.1);
}

const char* kEllipsoid =
    "shape = \"ellipsoid\"\ncenter_m = [0.04, 0.04, 0.04]\nsize_m = 0.03\nelongation = 0.7\n"
    "flatness = 0.8\nturn_axis = [1.0, 0.0, 0.0]\nturn_deg = 30.0\n";

}  // namespace

// A piece thrown towards a periodic boundary stops the run there with a message naming it (its
// particles, moved rigidly about its centre, would be torn apart by the wrap).
TEST(Aggregate, APieceReachingAPeriodicBoundaryStopsTheRunSayingSo) {
  Scene s = thrown_sphere_in_periodic_box("[0.06, 0.04, 0.04]", "[2.0, 0.0, 0.0]", 0.05);
  Simulation sim(s, Backend::cpu);
  const auto summary = sim.run({});
  ASSERT_TRUE(summary.failed);
  EXPECT_NE(summary.failure.find("aggregate[0]"), std::string::npos) << summary.failure;
  EXPECT_NE(summary.failure.find("periodic boundary along x"), std::string::npos)
      << summary.failure;
}

// A sphere of the liquid's density, free in it under gravity, carries the liquid's hydrostatic
// pressure and stays where it is. Its vertical load over the second half of 0.2 s is Archimedes'
// ρ g V (measured −0.12 % at 3 spacings per radius; 2 % allows for the column's decaying
// ringing, ±2 % at that time), and it moves less than 5 % of its radius (a sphere without
// buoyancy would fall 5 mm, a third of R, at its Stokes speed in this liquid; the start's ringing
// moves it about 0.3 mm), nor spins. A held sphere reads less: the column settles past it and drags
// it down.
TEST(Aggregate, NeutrallyBuoyantSphereCarriesItsBuoyancyAndStays) {
  const AtRest sphere =
      neutrally_buoyant("center_m = [0.04, 0.04, 0.04]\nradius_m = 0.015\n", Backend::cpu);
  EXPECT_NEAR(sphere.volume_m3, sphere_volume(0.015), 1e-15);
  expect_it_stays(sphere, "sphere");
}

// The same for a clump: an ellipsoid of 30 mm intermediate dimension (I/L 0.7, S/I 0.8, its half
// size three spacings), turned 30° about x, of the liquid's density: its vertical load is ρ g V
// of the clump's own volume (−0.15 % measured), it stays put, and it does not spin up (a
// torque-free body at rest; the start's ringing is all that moves it).
TEST(Aggregate, NeutrallyBuoyantEllipsoidCarriesItsBuoyancyAndStays) {
  expect_it_stays(neutrally_buoyant(kEllipsoid, Backend::cpu), "ellipsoid");
}

// The same on the GPU (float): the same checks, and its load within 0.5 % of the CPU's.
TEST(Aggregate, NeutrallyBuoyantEllipsoidStaysOnTheGpu) {
  std::string why;
  if (!gpu_here(&why)) GTEST_SKIP() << why;
  const AtRest gpu = neutrally_buoyant(kEllipsoid, Backend::cuda);
  expect_it_stays(gpu, "ellipsoid on the GPU");
  const AtRest cpu = neutrally_buoyant(kEllipsoid, Backend::cpu);
  EXPECT_NEAR(gpu.load_N, cpu.load_N, 0.005 * std::abs(cpu.load_N));
}
