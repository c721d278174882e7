// Benchmark (not a test): CPU particle-steps per second of the SPH core on a 3-D box of water at
// rest under gravity in a DBC tank, for a range of particle counts.
// Usage: sph_bench [fluid_particles...] (default 10000 100000 1000000); prints one row each.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "concal/solver/simulation.hpp"

using namespace concal::solver;

int main(int argc, char** argv) {
  std::vector<long> counts;
  for (int i = 1; i < argc; ++i) counts.push_back(std::stol(argv[i]));
  if (counts.empty()) counts = {10000, 100000, 1000000};
  std::printf("%12s %12s %10s %14s %16s\n", "fluid", "particles", "steps", "wall/step [s]",
              "particle-steps/s");
  for (long n : counts) {
    const double side = 1.0, dp = side / std::cbrt(static_cast<double>(n));
    Scene s;
    s.source = "bench";
    s.dimension = 3;
    s.particle_spacing_m = dp;
    s.end_time_s = 1e9;
    s.output_interval_s = 1e9;
    s.gravity_ms2 = {0, 0, -9.81};
    s.domain_min_m = {-4 * dp, -4 * dp, -4 * dp};
    s.domain_max_m = {side + 4 * dp, side + 4 * dp, 1.5 * side};
    s.material.density_kgm3 = 1000;
    s.material.sound_speed_ms = 10 * std::sqrt(9.81 * side);
    s.material.law.kind = concal::analytic::ModelKind::newtonian;
    s.material.law.mu = 1e-3;
    Shape fluid;
    fluid.min_m = {0, 0, 0};
    fluid.max_m = {side, side, side};
    s.fluid.push_back(fluid);
    Wall base;
    base.shape.min_m = {-3 * dp, -3 * dp, -3 * dp};
    base.shape.max_m = {side + 3 * dp, side + 3 * dp, 0};
    s.walls.push_back(base);
    Simulation sim(s);
    sim.step();  // warm-up (first sort, page faults)
    const int steps = n >= 1000000 ? 2 : 5;
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < steps; ++k) sim.step();
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const int particles = sim.particles().size();
    std::printf("%12ld %12d %10d %14.4f %16.4g\n", n, particles, steps, wall / steps,
                particles * steps / wall);
    std::fflush(stdout);
  }
  return 0;
}
