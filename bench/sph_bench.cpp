// Benchmark (not a test): throughput of the SPH step on a 3-D box of water at rest under gravity in
// a DBC tank, for a range of particle counts, on either backend; and several small scenes sharing
// one GPU. Results go to docs/performance.md with the command, the card, the commit and the date.
//
// Usage: sph_bench [--backend cpu|cuda] [--steps N] [--concurrent K] [--cells-per-support 1|2|3]
//                  [--smoothing-factor F] [--force-evaluations 1|2] [--lanes 0|1|2|4|8]
//                  [--neighbour-list 0|1] [--neighbour-skin S] [--packed 0|1]
//                  [fluid_particles...]
//   default counts 10000 100000 1000000. Per size: full-step ns per particle-step (median of
//   three timed blocks), pair interactions per second, memory per particle, and a per-phase
//   breakdown from a separate profiled block (each phase synchronised).
//   --concurrent K: additionally K scenes of the first size run one after another, then together
//   (one host thread and one CUDA stream each). --cells-per-support: neighbour cells of 2h (1),
//   h (2) or 2h/3 (3); default: the backend's choice. --smoothing-factor: coefh in h = F·√3·dp
//   (default 1.2, DualSPHysics' default and the scenes'; 0.75 gives h = 1.3 dp, the ~70
//   neighbours many SPH codes benchmark with), to show the cost per neighbour.
//   --force-evaluations 1|2: 1, the predictor reuses the last step's mid-step forces; 2, the
//   symplectic scheme's fresh start-of-step forces (scene key force_evaluations_per_step; default
//   the scene's). --lanes: GPU threads per particle in the neighbour passes (scene key
//   neighbour_lanes; 0, the default: chosen from the fluid count). --neighbour-list 0: every pass
//   scans the cells instead of reading the list built after each sort (scene key neighbour_list);
//   --neighbour-skin S: the list's margin as a fraction of 2h, kept while no particle has moved
//   S·h (scene key neighbour_skin; 0: a new list every step). --packed 0|1: the forces pass
//   reads its neighbours from packed records or from the arrays (scene key packed_neighbours;
//   default the backend's choice: packed on the GPU).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "concal/solver/device.hpp"
#include "concal/solver/simulation.hpp"

using namespace concal::solver;

namespace {

// The step settings the command line varies.
struct StepOptions {
  int cells_per_support = 0;
  double smoothing_factor = 1.2;
  int force_evaluations = SolverSettings{}.force_evaluations_per_step;
  int lanes = 0;
  bool neighbour_list = SolverSettings{}.neighbour_list;
  double neighbour_skin = SolverSettings{}.neighbour_skin;
  int packed_neighbours = SolverSettings{}.packed_neighbours;
};

Scene box_at_rest(long fluid_particles, const StepOptions& o) {
  const double side = 1.0, dp = side / std::cbrt(static_cast<double>(fluid_particles));
  Scene s;
  s.source = "bench";
  s.solver.cells_per_support = o.cells_per_support;
  s.smoothing_factor = o.smoothing_factor;
  s.solver.force_evaluations_per_step = o.force_evaluations;
  s.solver.neighbour_lanes = o.lanes;
  s.solver.neighbour_list = o.neighbour_list;
  s.solver.neighbour_skin = o.neighbour_skin;
  s.solver.packed_neighbours = o.packed_neighbours;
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
  // A DBC tank three layers thick: the base and four side walls up to the fluid's top, so the
  // water stays at rest and every timed block does the same work. (Without it there was
  // only the base: the cube collapsed sideways, fluid left the domain after ~0.1 s and the later
  // steps cost up to 1.7× the first ones.)
  const double t = 3 * dp;
  auto add_wall = [&](Vec lo, Vec hi) {
    Wall w;
    w.shape.min_m = lo;
    w.shape.max_m = hi;
    s.walls.push_back(w);
  };
  add_wall({-t, -t, -t}, {side + t, side + t, 0});      // base
  add_wall({-t, -t, 0}, {0, side + t, side});           // x = 0
  add_wall({side, -t, 0}, {side + t, side + t, side});  // x = side
  add_wall({0, -t, 0}, {side, 0, side});                // y = 0
  add_wall({0, side, 0}, {side, side + t, side});       // y = side
  return s;
}

// Neighbours of an interior particle of the cubic lattice within the support 2h (h = F√3 dp).
int lattice_neighbours(double smoothing_factor) {
  const double support = 2 * smoothing_factor * std::sqrt(3.0);
  const int reach = static_cast<int>(support) + 1;
  int count = 0;
  for (int i = -reach; i <= reach; ++i)
    for (int j = -reach; j <= reach; ++j)
      for (int k = -reach; k <= reach; ++k)
        count += (i || j || k) && i * i + j * j + k * k < support * support;
  return count;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double timed_steps(Simulation& sim, int steps) {
  sim.engine().synchronize();
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < steps; ++k) sim.step();
  sim.engine().synchronize();
  return seconds_since(t0);
}

// "--steps: 'x' is not a number of at least 1".
std::string fmt_value(const std::string& option, const std::string& text, double min) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", min);
  return option + ": '" + text + "' is not a number of at least " + buf;
}

// The usage lines of the header comment, printed for --help and after a bad argument.
constexpr const char* kUsage =
    "usage: sph_bench [--backend cpu|cuda] [--steps N] [--concurrent K] [--cells-per-support "
    "1|2|3]\n"
    "                 [--smoothing-factor F] [--force-evaluations 1|2] [--lanes 0|1|2|4|8]\n"
    "                 [--neighbour-list 0|1] [--neighbour-skin S] [--packed 0|1]\n"
    "                 [fluid_particles...]\n";

// A whole-string number or nullopt ("1e6" is a count too: the sizes are often written so).
std::optional<double> parse_number(const std::string& text) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size() && std::isfinite(v)) return v;
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<long> counts;
  std::string backend_name = "cpu";
  int steps = 0, concurrent = 0;
  StepOptions options;
  auto fail = [](const std::string& why) {
    std::fprintf(stderr, "sph_bench: %s\n%s", why.c_str(), kUsage);
    std::exit(2);
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "-h" || a == "--help") {
      std::printf("%s", kUsage);
      return 0;
    }
    // The value of option `a`, at least `min`.
    auto value = [&](double min) {
      if (i + 1 >= argc) fail(a + " needs a value");
      const std::string text = argv[++i];
      const auto v = parse_number(text);
      if (!v || *v < min) fail(fmt_value(a, text, min));
      return *v;
    };
    if (a == "--backend") {
      if (i + 1 >= argc) fail(a + " needs a value");
      backend_name = argv[++i];
    } else if (a == "--cells-per-support") {
      options.cells_per_support = static_cast<int>(value(1));
    } else if (a == "--smoothing-factor") {
      options.smoothing_factor = value(1e-3);
    } else if (a == "--force-evaluations") {
      options.force_evaluations = static_cast<int>(value(1));
    } else if (a == "--lanes") {
      options.lanes = static_cast<int>(value(0));
    } else if (a == "--neighbour-list") {
      options.neighbour_list = value(0) != 0;
    } else if (a == "--neighbour-skin") {
      options.neighbour_skin = value(0);
    } else if (a == "--packed") {
      options.packed_neighbours = value(0) != 0 ? 1 : 0;
    } else if (a == "--steps") {
      steps = static_cast<int>(value(1));
    } else if (a == "--concurrent") {
      concurrent = static_cast<int>(value(1));
    } else if (a.rfind("-", 0) == 0) {
      fail("unknown option " + a);
    } else {
      const auto n = parse_number(a);
      if (!n || *n < 1) fail("'" + a + "' is neither an option nor a particle count");
      counts.push_back(std::lround(*n));
    }
  }
  if (counts.empty()) counts = {10000, 100000, 1000000};
  const Backend backend = choose_backend(backend_name);
  const int neighbours = lattice_neighbours(options.smoothing_factor);
  std::printf("interior neighbours per particle (h = %.3g·√3·dp, support 2h): %d\n",
              options.smoothing_factor, neighbours);
  // ns/p-step counts every particle, walls included (as DualSPHysics reports); ns/fluid-step
  // divides the same step time by the fluid particles only.
  std::printf("%10s %10s %6s %12s %14s %14s %12s %12s %s\n", "fluid", "particles", "steps",
              "ns/p-step", "ns/fluid-step", "pairs/s", "B/particle", "GPU B/p", "backend");
  std::vector<std::string> breakdowns;
  for (long n : counts) {
    const double before = gpu_memory_used_bytes();
    Simulation sim(box_at_rest(n, options), backend);
    sim.step();  // warm-up: first sort, allocations, module load
    sim.step();
    const double after = gpu_memory_used_bytes();
    const int particles = sim.engine().size();
    const int block =
        steps > 0 ? steps
                  : std::max(2, static_cast<int>(std::min(
                                    200.0, (backend == Backend::cuda ? 2e8 : 2e6) / particles)));
    std::vector<double> per_step;
    for (int r = 0; r < 3; ++r) per_step.push_back(timed_steps(sim, block) / block);
    const long evaluations_before = sim.force_evaluations();
    std::sort(per_step.begin(), per_step.end());
    const double t = per_step[1];
    const double ns = 1e9 * t / particles;
    // Pair interactions per step: continuity and momentum over the fluid (one fused pass, counted
    // as two interactions per pair, as separate passes would be), once per force evaluation;
    // no-slip runs over walls only, and a Newtonian box has no rheology pass.
    const double pairs = 2.0 * options.force_evaluations * neighbours * static_cast<double>(n) / t;
    std::printf("%10ld %10d %6d %12.3f %14.3f %14.4g %12.1f %12.1f %s\n", n, particles, block, ns,
                1e9 * t / static_cast<double>(n), pairs, sim.engine().bytes_per_particle(),
                backend == Backend::cuda ? (after - before) / particles : 0.0,
                sim.backend_description().c_str());
    std::fflush(stdout);
    // Per-phase breakdown from a separate profiled block.
    sim.set_profiling(true);
    const double profiled = timed_steps(sim, block);
    char head[160];
    std::snprintf(head, sizeof head,
                  " (profiled block %.3f ns, %.2f force evaluations per step, %d particles left)"
                  " ns per particle-step:",
                  1e9 * profiled / block / particles,
                  double(sim.force_evaluations() - evaluations_before) / block,
                  sim.engine().size());
    std::string line = "  n=" + std::to_string(n) + head;
    for (const auto& [phase, seconds] : sim.phase_seconds()) {
      char buf[160];
      std::snprintf(buf, sizeof buf, " | %s %.3f", phase.c_str(),
                    1e9 * seconds / block / particles);
      line += buf;
    }
    breakdowns.push_back(line);
  }
  for (const auto& b : breakdowns) std::printf("%s\n", b.c_str());
  if (concurrent > 0) {
    const long n = counts.front();
    const int block = steps > 0 ? steps : 100;
    std::vector<std::unique_ptr<Simulation>> sims;
    for (int k = 0; k < concurrent; ++k) {
      sims.push_back(std::make_unique<Simulation>(box_at_rest(n, options), backend));
      sims.back()->step();
    }
    auto t0 = std::chrono::steady_clock::now();
    for (auto& s : sims) timed_steps(*s, block);
    const double sequential = seconds_since(t0);
    t0 = std::chrono::steady_clock::now();
    std::vector<std::thread> threads;
    for (auto& s : sims) threads.emplace_back([&s, block] { timed_steps(*s, block); });
    for (auto& th : threads) th.join();
    const double together = seconds_since(t0);
    std::printf(
        "concurrent: %d scenes of %ld fluid particles, %d steps each: one after another %.3f s, "
        "together %.3f s (%.2fx)\n",
        concurrent, n, block, sequential, together, sequential / together);
  }
  return 0;
}
