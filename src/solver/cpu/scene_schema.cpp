// The scene schema (scene_schema.hpp): every table and key of a scene file, declared once here.
#include "concal/solver/scene_schema.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <set>

#include "concal/analytic/errors.hpp"
#include "concal/analytic/rheology.hpp"

namespace concal::solver {

std::string KeyCondition::describe() const {
  if (kind == Kind::always) return "always";
  if (kind == Kind::never) return "never";
  std::string text;
  for (std::size_t k = 0; k < values.size(); ++k) {
    text += k == 0 ? "" : k + 1 == values.size() ? " or " : ", ";
    text += values[k];
  }
  return fmt::format("{} = {}", key, text);
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

KeyRange above(double min) {
  return {min, kInf, true, false};
}
KeyRange at_least(double min) {
  return {min, kInf, false, false};
}
KeyRange between(double min, double max, bool max_open = false) {
  return {min, max, false, max_open};
}

std::string show_number(double v) {
  if (std::isinf(v)) return v > 0 ? "none (∞)" : "none (−∞)";
  return fmt::format("{}", v);
}
std::string show_vec(const Vec& v) {
  return fmt::format("[{}, {}, {}]", v[0], v[1], v[2]);
}
std::string show_bool(bool b) {
  return b ? "true" : "false";
}

// A key bound to an object of type T through `ref`, a function giving the member (for a const
// object too), with a fluent way to say the rest.
template <class T>
struct Key {
  KeySpec spec;
  Key& unit(std::string u) { return spec.unit = std::move(u), *this; }
  Key& range(KeyRange r) { return spec.range = r, *this; }
  Key& choices(std::vector<std::string> c) { return spec.choices = std::move(c), *this; }
  Key& applies(KeyCondition c) { return spec.applies = std::move(c), *this; }
  Key& required(KeyCondition c = KeyCondition::always()) {
    return spec.required = std::move(c), *this;
  }
  Key& help(std::string h) { return spec.help = std::move(h), *this; }
  Key& example(std::string e) { return spec.example = std::move(e), *this; }
  Key& default_text(std::string d) { return spec.default_text = std::move(d), *this; }
  operator KeySpec() const { return spec; }  // NOLINT: the builder ends as its spec
};

template <class T, class Store, class Show>
Key<T> key(std::string name, KeyType type, Store store, Show show) {
  Key<T> k;
  k.spec.key = std::move(name);
  k.spec.type = type;
  k.spec.store = [store](void* o, const KeyValue& v) { store(*static_cast<T*>(o), v); };
  k.spec.show = [show](const void* o) { return show(*static_cast<const T*>(o)); };
  return k;
}

// Keys of the common types, bound to a member through `ref` ([](auto& o) -> auto& { ... }).
template <class T, class Ref>
Key<T> number(std::string name, Ref ref) {
  return key<T>(
      std::move(name), KeyType::number, [ref](T& o, const KeyValue& v) { ref(o) = v.number; },
      [ref](const T& o) { return show_number(ref(o)); });
}
template <class T, class Ref>
Key<T> integer(std::string name, Ref ref) {
  return key<T>(
      std::move(name), KeyType::integer,
      [ref](T& o, const KeyValue& v) {
        ref(o) = static_cast<std::decay_t<decltype(ref(o))>>(v.integer);
      },
      [ref](const T& o) { return fmt::format("{}", ref(o)); });
}
template <class T, class Ref>
Key<T> boolean(std::string name, Ref ref) {
  return key<T>(
      std::move(name), KeyType::boolean, [ref](T& o, const KeyValue& v) { ref(o) = v.boolean; },
      [ref](const T& o) { return show_bool(ref(o)); });
}
template <class T, class Ref>
Key<T> vec3(std::string name, Ref ref) {
  return key<T>(
      std::move(name), KeyType::vec3, [ref](T& o, const KeyValue& v) { ref(o) = v.vec; },
      [ref](const T& o) { return show_vec(ref(o)); });
}
// A text key of a closed set, stored through to/from functions of the member's enum.
template <class T, class Ref, class From, class To>
Key<T> choice(std::string name, std::vector<std::string> values, Ref ref, From from, To to) {
  auto k = key<T>(
      std::move(name), KeyType::text,
      [ref, from](T& o, const KeyValue& v) { ref(o) = from(v.text); },
      [ref, to](const T& o) { return std::string(to(ref(o))); });
  k.choices(std::move(values));
  return k;
}

const char* shape_name(ShapeKind k) {
  switch (k) {
    case ShapeKind::box:
      return "box";
    case ShapeKind::cylinder:
      return "cylinder";
    case ShapeKind::cone:
      return "cone";
    case ShapeKind::vane:
      return "vane";
    case ShapeKind::disc:
      return "disc";
    default:
      return "plane";
  }
}
ShapeKind shape_kind(const std::string& s) {
  return s == "cylinder" ? ShapeKind::cylinder
         : s == "cone"   ? ShapeKind::cone
         : s == "plane"  ? ShapeKind::plane
         : s == "vane"   ? ShapeKind::vane
         : s == "disc"   ? ShapeKind::disc
                         : ShapeKind::box;
}

const char* stone_name(StoneKind k) {
  switch (k) {
    case StoneKind::ellipsoid:
      return "ellipsoid";
    case StoneKind::polyhedron:
      return "polyhedron";
    case StoneKind::stl:
      return "stl";
    default:
      return "sphere";
  }
}
StoneKind stone_kind(const std::string& s) {
  return s == "ellipsoid"    ? StoneKind::ellipsoid
         : s == "polyhedron" ? StoneKind::polyhedron
         : s == "stl"        ? StoneKind::stl
                             : StoneKind::sphere;
}

// The keys of a shape (a fluid region or a wall), bound through `shape` to the object's Shape.
template <class T, class ShapeRef>
std::vector<KeySpec> shape_keys(ShapeRef shape, bool wall) {
  std::vector<std::string> kinds = {"box", "cylinder", "cone"};
  if (wall) {
    kinds.push_back("plane");
    kinds.push_back("vane");
    kinds.push_back("disc");
  }
  const auto on = [](std::vector<std::string_view> v) { return KeyCondition::when("shape", v); };
  const auto box = on({"box"});
  const auto round = wall ? on({"cylinder", "cone", "vane", "disc"}) : on({"cylinder", "cone"});
  const auto cylinder = wall ? on({"cylinder", "vane", "disc"}) : on({"cylinder"});
  std::vector<KeySpec> keys = {
      choice<T>(
          "shape", kinds, [shape](auto& o) -> auto& { return shape(o).kind; }, shape_kind,
          shape_name)
          .required()
          .help(wall ? "box (a solid block), cylinder or cone (shells of `layers` particle layers "
                       "outside the radius), plane (`layers` behind the plane, across the "
                       "domain), vane (`blades` flat blades from the axis out to radius_m, "
                       "`layers` thick, the first along +x), or disc (a solid cylinder, e.g. a "
                       "piston, from z_min_m to z_max_m)"
                     : "the region the fluid fills: box, cylinder or cone (vertical axis)")
          .example(wall ? "\"plane\"" : "\"cone\""),
      vec3<T>(
          "min_m", [shape](auto& o) -> auto& { return shape(o).min_m; })
          .unit("m")
          .applies(box)
          .required(box)
          .help("the box's lower corner")
          .example("[0.0, 0.0, 0.01]"),
      vec3<T>(
          "max_m", [shape](auto& o) -> auto& { return shape(o).max_m; })
          .unit("m")
          .applies(box)
          .required(box)
          .help("the box's upper corner (≥ min_m on every axis)")
          .example("[0.1, 0.0, 0.1]"),
      vec3<T>(
          "center_m", [shape](auto& o) -> auto& { return shape(o).center_m; })
          .unit("m")
          .applies(round)
          .required(round)
          .help("a point of the vertical axis (its x and y)")
          .example("[0.1, 0.0, 0.0]"),
      key<T>(
          "radius_m", KeyType::number,
          [shape](T& o, const KeyValue& v) {
            shape(o).radius_bottom_m = shape(o).radius_top_m = v.number;
          },
          [](const T&) { return std::string("required"); })
          .unit("m")
          .range(above(0))
          .applies(cylinder)
          .required(cylinder)
          .help("the cylinder's radius (a vane's: its blades' outer edge, D/2)")
          .example("0.1"),
      number<T>(
          "radius_bottom_m", [shape](auto& o) -> auto& { return shape(o).radius_bottom_m; })
          .unit("m")
          .range(above(0))
          .applies(on({"cone"}))
          .required(on({"cone"}))
          .help("the cone's radius at z_min_m")
          .example("0.1"),
      number<T>(
          "radius_top_m", [shape](auto& o) -> auto& { return shape(o).radius_top_m; })
          .unit("m")
          .range(above(0))
          .applies(on({"cone"}))
          .required(on({"cone"}))
          .help("the cone's radius at z_max_m")
          .example("0.05"),
      number<T>(
          "z_min_m", [shape](auto& o) -> auto& { return shape(o).z_min_m; })
          .unit("m")
          .applies(round)
          .required(round)
          .help("the bottom of the cylinder or cone")
          .example("0.01"),
      number<T>(
          "z_max_m", [shape](auto& o) -> auto& { return shape(o).z_max_m; })
          .unit("m")
          .applies(round)
          .required(round)
          .help("the top (> z_min_m)")
          .example("0.15"),
  };
  if (wall) {
    const auto plane = on({"plane"});
    keys.push_back(vec3<T>(
                       "point_m", [shape](auto& o) -> auto& { return shape(o).point_m; })
                       .unit("m")
                       .applies(plane)
                       .required(plane)
                       .help("a point of the plane's surface")
                       .example("[0.0, 0.0, 0.01]"));
    keys.push_back(vec3<T>(
                       "normal", [shape](auto& o) -> auto& { return shape(o).normal; })
                       .applies(plane)
                       .required(plane)
                       .help("the plane's normal, pointing into the fluid (normalised on load)")
                       .example("[1.0, 0.0, 0.0]"));
    keys.push_back(integer<T>(
                       "layers", [shape](auto& o) -> auto& { return shape(o).layers; })
                       .range(between(1, 10))
                       .help("particle layers of a shell or plane wall (a kernel support: 3 at "
                             "h ≤ 1.5 dp); a vane blade's thickness in particles")
                       .example("4"));
    keys.push_back(boolean<T>(
                       "rings", [shape](auto& o) -> auto& { return shape(o).rings; })
                       .applies(on({"cylinder", "disc"}))
                       .help("3-D: the particles on rings about the axis a spacing apart, a "
                             "smooth surface, instead of the scene's lattice, whose staircase "
                             "lets paste under pressure into its notches (a pipe)")
                       .example("true"));
    keys.push_back(integer<T>(
                       "blades", [shape](auto& o) -> auto& { return shape(o).blades; })
                       .range(between(2, 16))
                       .applies(on({"vane"}))
                       .help("the vane's blades, evenly spaced about its axis")
                       .example("6"));
  }
  return keys;
}

const char* integration_name(ViscosityIntegration v) {
  return v == ViscosityIntegration::explicit_euler ? "explicit"
         : v == ViscosityIntegration::implicit     ? "implicit"
                                                   : "auto";
}
ViscosityIntegration integration_kind(const std::string& s) {
  return s == "explicit"   ? ViscosityIntegration::explicit_euler
         : s == "implicit" ? ViscosityIntegration::implicit
                           : ViscosityIntegration::automatic;
}

const char* motion_name(MotionKind k) {
  return k == MotionKind::translate ? "translate" : k == MotionKind::rotate ? "rotate" : "fixed";
}
MotionKind motion_kind(const std::string& s) {
  return s == "translate" ? MotionKind::translate
         : s == "rotate"  ? MotionKind::rotate
                          : MotionKind::fixed;
}

std::vector<SectionSpec> build_schema() {
  std::vector<SectionSpec> schema;

  SectionSpec simulation{"simulation",
                         false,
                         true,
                         "what is simulated and for how long: dimension, resolution, time, gravity",
                         {}};
  simulation.keys = {
      integer<Scene>(
          "dimension", [](auto& s) -> auto& { return s.dimension; })
          .choices({"2", "3"})
          .help("2: the x–z plane (y = 0), 3: space")
          .example("2"),
      number<Scene>(
          "particle_spacing_m", [](auto& s) -> auto& { return s.particle_spacing_m; })
          .unit("m")
          .range(above(0))
          .required()
          .help("dp, the lattice spacing the particles start on")
          .example("0.02"),
      number<Scene>(
          "smoothing_factor", [](auto& s) -> auto& { return s.smoothing_factor; })
          .range(above(0))
          .help("h = factor·√dim·dp (DualSPHysics' coefh); h must lie in [1, 4] dp")
          .example("1.0"),
      number<Scene>(
          "end_time_s", [](auto& s) -> auto& { return s.end_time_s; })
          .unit("s")
          .range(above(0))
          .required()
          .help("the simulated time")
          .example("0.5"),
      number<Scene>(
          "output_interval_s", [](auto& s) -> auto& { return s.output_interval_s; })
          .unit("s")
          .range(above(0))
          .default_text("end_time_s / 10")
          .help("measurements and frames")
          .example("0.05"),
      number<Scene>(
          "cfl", [](auto& s) -> auto& { return s.cfl; })
          .range({0, 1, true, false})
          .help("dt = cfl × the smallest of the force, acoustic and viscous limits (stable to "
                "~0.4)")
          .example("0.3"),
      number<Scene>(
          "max_dt_s", [](auto& s) -> auto& { return s.max_dt_s; })
          .unit("s")
          .range(above(0))
          .help("a cap on the time step, where a transient must be resolved in time")
          .example("0.001"),
      integer<Scene>(
          "max_steps", [](auto& s) -> auto& { return s.max_steps; })
          .range(at_least(1))
          .help("the run ends after this many steps")
          .example("100000"),
      vec3<Scene>(
          "gravity_ms2", [](auto& s) -> auto& { return s.gravity_ms2; })
          .unit("m/s²")
          .help("the body force per unit mass (a 2-D scene's y must be 0)")
          .example("[0.0, 0.0, -9.81]"),
      number<Scene>(
          "position_jitter", [](auto& s) -> auto& { return s.position_jitter; })
          .range(between(0, 0.25, true))
          .help("the fluid starts this fraction of dp off the lattice (uniform, fixed seed)")
          .example("0.1"),
      choice<Scene>(
          "wall_pressure", {"extrapolated", "dynamic"},
          [](auto& s) -> auto& { return s.wall_pressure; },
          [](const std::string& v) {
            return v == "dynamic" ? WallPressure::dynamic : WallPressure::extrapolated;
          },
          [](WallPressure w) { return w == WallPressure::dynamic ? "dynamic" : "extrapolated"; })
          .help("a wall's pressure from its own continuity equation (dynamic boundary particles: "
                "a layer flowing over the wall floats 1.5 dp above it), or extrapolated from the "
                "fluid around it (Adami et al. 2012: no gap; a 2-D layer then spreads as no-slip "
                "theory says, a 3-D spread still stops short of it; docs/solver.md)")
          .example("\"extrapolated\""),
      boolean<Scene>(
          "wall_contact", [](auto& s) -> auto& { return s.wall_contact; })
          .help("the short-range fluid–wall contact force that keeps fluid out of the walls")
          .example("false"),
  };
  schema.push_back(std::move(simulation));

  SectionSpec solver{"solver",
                     false,
                     false,
                     "how it is computed: none of these changes the physics, most only the speed",
                     {}};
  auto solv = [](auto ref) {
    return [ref](auto& s) -> auto& {
      return ref(s.solver);
    };
  };
  solver.keys = {
      choice<Scene>("viscosity_integration", {"auto", "explicit", "implicit"},
                    solv([](auto& o) -> auto& { return o.viscosity_integration; }),
                    integration_kind, integration_name)
          .help("the viscous term explicit, implicit (backward Euler, Picard + CG), or chosen "
                "from the two time-step limits")
          .example("\"implicit\""),
      number<Scene>("cg_tolerance", solv([](auto& o) -> auto& { return o.implicit.cg_tolerance; }))
          .range(above(0))
          .help("the implicit solve's CG stops at this ‖r‖/‖b‖ (float reaches 1e-6)")
          .example("1e-7"),
      integer<Scene>("cg_max_iterations",
                     solv([](auto& o) -> auto& { return o.implicit.cg_max_iterations; }))
          .range(at_least(1))
          .help("CG iterations per solve at most (a solve that needs more fails the step)")
          .example("500"),
      number<Scene>("picard_tolerance",
                    solv([](auto& o) -> auto& { return o.implicit.picard_tolerance; }))
          .range(above(0))
          .help("Picard stops at this RMS change of v over the RMS of v")
          .example("1e-5"),
      integer<Scene>("picard_max_iterations",
                     solv([](auto& o) -> auto& { return o.implicit.picard_max_iterations; }))
          .range(at_least(1))
          .help("Picard iterations per step at most")
          .example("10"),
      number<Scene>("cg_floor_c0", solv([](auto& o) -> auto& { return o.implicit.cg_floor_c0; }))
          .range(above(0))
          .help("CG also stops at an RMS residual speed of this fraction of c0")
          .example("1e-5"),
      number<Scene>("picard_floor_c0",
                    solv([](auto& o) -> auto& { return o.implicit.picard_floor_c0; }))
          .range(above(0))
          .help("Picard also stops at an RMS change of this fraction of c0")
          .example("1e-6"),
      integer<Scene>("force_evaluations_per_step",
                     solv([](auto& o) -> auto& { return o.force_evaluations_per_step; }))
          .choices({"1", "2"})
          .help("1: the predictor reuses the last step's mid-step forces (half the passes); 2: "
                "the symplectic scheme's fresh ones")
          .example("2"),
      integer<Scene>("cells_per_support",
                     solv([](auto& o) -> auto& { return o.cells_per_support; }))
          .range(between(0, 3))
          .help("neighbour cells: 1 of 2h, 2 of h, 3 of 2h/3; 0 the backend's choice (h on the "
                "GPU)")
          .example("1"),
      integer<Scene>("neighbour_lanes", solv([](auto& o) -> auto& { return o.neighbour_lanes; }))
          .choices({"0", "1", "2", "4", "8"})
          .help("GPU threads per particle in the neighbour passes; 0 chosen from the fluid count "
                "(the CPU runs one)")
          .example("4"),
      boolean<Scene>("neighbour_list", solv([](auto& o) -> auto& { return o.neighbour_list; }))
          .help("every pass reads a neighbour list (4 B per particle per neighbour) instead of "
                "scanning the cells")
          .example("false"),
      number<Scene>("neighbour_skin", solv([](auto& o) -> auto& { return o.neighbour_skin; }))
          .range(between(0, 1))
          .help("the list reaches this fraction of 2h beyond the support and is kept until a "
                "particle has moved half of it")
          .example("0.1"),
      key<Scene>(
          "packed_neighbours", KeyType::boolean,
          [](Scene& s, const KeyValue& v) { s.solver.packed_neighbours = v.boolean ? 1 : 0; },
          [](const Scene&) { return std::string("the backend's (on for the GPU)"); })
          .help("the forces pass reads each neighbour from four packed records (the same "
                "numbers)")
          .example("true"),
      boolean<Scene>("store_viscous_coefficients",
                     solv([](auto& o) -> auto& { return o.store_viscous_coefficients; }))
          .help("each Picard iteration stores its pair coefficients for its CG (the same numbers)")
          .example("false"),
      number<Scene>("dem_rayleigh_fraction",
                    solv([](auto& o) -> auto& { return o.dem_rayleigh_fraction; }))
          .range(between(0, 0.5))
          .help("the DEM sub-step, as a fraction of the smallest aggregate's Rayleigh time (0.2: "
                "contacts within 0.2 %; strongly damped ones lose up to 5 % of their rebound, "
                "docs/dem.md)")
          .example("0.05"),
  };
  schema.push_back(std::move(solver));

  SectionSpec domain{"domain",
                     false,
                     true,
                     "the box particles live in; fluid leaving a closed side is removed",
                     {}};
  domain.keys = {
      vec3<Scene>(
          "min_m", [](auto& s) -> auto& { return s.domain_min_m; })
          .unit("m")
          .required()
          .help("the lower corner")
          .example("[-0.01, 0.0, -0.01]"),
      vec3<Scene>(
          "max_m", [](auto& s) -> auto& { return s.domain_max_m; })
          .unit("m")
          .required()
          .help("the upper corner (a 2-D scene's y is ignored)")
          .example("[0.2, 0.0, 0.2]"),
      key<Scene>(
          "periodic", KeyType::axes, [](Scene& s, const KeyValue& v) { s.periodic = v.axes; },
          [](const Scene&) { return std::string("none"); })
          .help("axes that wrap around, e.g. [\"x\"] (at least 3 kernel supports long)")
          .example("[\"x\"]"),
  };
  schema.push_back(std::move(domain));

  SectionSpec material{"material", false, true, "the paste: density, sound speed and rheology", {}};
  auto mat = [](auto ref) {
    return [ref](auto& s) -> auto& {
      return ref(s.material);
    };
  };
  std::vector<std::string> models;
  for (auto kind : {analytic::ModelKind::newtonian, analytic::ModelKind::bingham,
                    analytic::ModelKind::herschel_bulkley, analytic::ModelKind::modified_bingham,
                    analytic::ModelKind::hbp, analytic::ModelKind::bi_viscosity}) {
    models.emplace_back(analytic::to_string(kind));
  }
  material.keys = {
      number<Scene>("density_kgm3", mat([](auto& m) -> auto& { return m.density_kgm3; }))
          .unit("kg/m³")
          .range(above(0))
          .required()
          .help("ρ0, the reference density")
          .example("2300.0"),
      number<Scene>("sound_speed_ms", mat([](auto& m) -> auto& { return m.sound_speed_ms; }))
          .unit("m/s")
          .range(above(0))
          .default_text("sound_speed_factor × reference_speed_ms")
          .help("c0 (weakly compressible: density errors ≈ (v/c0)²)")
          .example("24.0"),
      number<Scene>("sound_speed_factor",
                    mat([](auto& m) -> auto& { return m.sound_speed_factor; }))
          .range(above(0))
          .help("c0 = this × reference_speed_ms, when sound_speed_ms is not given")
          .example("12.0"),
      number<Scene>("reference_speed_ms",
                    mat([](auto& m) -> auto& { return m.reference_speed_ms; }))
          .unit("m/s")
          .range(above(0))
          .default_text("required without sound_speed_ms")
          .help("the fastest speed expected (√(2gH) for a collapse from height H)")
          .example("2.4"),
      number<Scene>("artificial_viscosity",
                    mat([](auto& m) -> auto& { return m.artificial_viscosity; }))
          .range(at_least(0))
          .help("Monaghan's α (0: off)")
          .example("0.01"),
      number<Scene>("density_diffusion", mat([](auto& m) -> auto& { return m.density_diffusion; }))
          .range(between(0, 1))
          .help("δ of δ-SPH (Fourtakas 2019; 0: off)")
          .example("0.05"),
      boolean<Scene>("inviscid", mat([](auto& m) -> auto& { return m.inviscid; }))
          .help("no laminar viscosity (the law's keys are then optional)")
          .example("true"),
      choice<Scene>(
          "model", models, mat([](auto& m) -> auto& { return m.law.kind; }),
          [](const std::string& s) { return *analytic::model_kind_from_string(s); },
          [](analytic::ModelKind k) { return analytic::to_string(k); })
          .help("the rheology law; its parameters follow, with the keys of `concal fit --json`")
          .example("\"bingham\""),
  };
  // The laws' parameters (analytic/rheology.hpp, one list per model): each key where its models
  // apply, required there (HBP's n defaults to 1, Bingham–Papanastasiou).
  std::vector<std::pair<std::string, std::vector<std::string_view>>> params;
  std::vector<std::string> meanings;
  for (const auto& model : models) {
    const auto kind = *analytic::model_kind_from_string(model);
    for (const auto& p : analytic::parameter_list(kind)) {
      auto it = std::find_if(params.begin(), params.end(),
                             [&](const auto& e) { return e.first == p.key; });
      if (it == params.end()) {
        params.push_back({std::string(p.key), {}});
        meanings.emplace_back(p.meaning);
        it = params.end() - 1;
      }
      it->second.push_back(analytic::to_string(kind));
    }
  }
  for (std::size_t k = 0; k < params.size(); ++k) {
    const std::string name = params[k].first;
    std::vector<std::string_view> required = params[k].second;
    if (name == "n") std::erase(required, std::string_view("hbp"));
    const std::string unit = name.find("_Pasn") != std::string::npos   ? "Pa·sⁿ"
                             : name.find("_Pas2") != std::string::npos ? "Pa·s²"
                             : name.find("_Pas") != std::string::npos  ? "Pa·s"
                             : name.find("_Pa") != std::string::npos   ? "Pa"
                             : name.find("_s") != std::string::npos    ? "s"
                                                                       : "";
    material.keys.push_back(
        key<Scene>(
            name, KeyType::number,
            [name](Scene& s, const KeyValue& v) {
              analytic::set_parameter(s.material.law, name, v.number);
            },
            [name](const Scene&) {
              return std::string(name == "n" ? "1 (hbp); required (herschel-bulkley)" : "required");
            })
            .unit(unit)
            .applies(KeyCondition::when("model", params[k].second))
            .required(KeyCondition::when("model", required))
            .help(meanings[k])
            .example(name == "n" ? "0.8" : "40.0"));
  }
  material.keys.push_back(
      number<Scene>("shear_rate_floor_s",
                    mat([](auto& m) -> auto& { return m.law.shear_rate_floor_s; }))
          .unit("1/s")
          .range(above(0))
          .help("the apparent viscosity takes max(γ̇, this) (1e-6: at rest for any test)")
          .example("1e-5"));
  schema.push_back(std::move(material));

  SectionSpec fluid{"fluid", true, false, "a region the fluid fills ([[fluid]], one or more)", {}};
  fluid.keys = shape_keys<Shape>(
      [](auto& s) -> auto& { return s; }, false);
  schema.push_back(std::move(fluid));

  SectionSpec wall{"wall",
                   true,
                   false,
                   "a wall: one body of the body table, its particles at rest or moving as "
                   "prescribed ([[wall]])",
                   {}};
  wall.keys = {
      key<Wall>(
          "name", KeyType::text, [](Wall& w, const KeyValue& v) { w.name = v.text; },
          [](const Wall&) { return std::string("wall<index>"); })
          .help("the name results and messages use")
          .example("\"base\""),
  };
  for (auto& k : shape_keys<Wall>(
           [](auto& w) -> auto& { return w.shape; }, true)) {
    wall.keys.push_back(std::move(k));
  }
  wall.keys.push_back(boolean<Wall>(
                          "slip", [](auto& w) -> auto& { return w.slip; })
                          .help("free slip: the wall adds no shear (default no-slip)")
                          .example("true"));
  wall.keys.push_back(
      number<Wall>(
          "lubrication_layer_m", [](auto& w) -> auto& { return w.lubrication.thickness_m; })
          .unit("m")
          .range(above(0))
          .help("a lubrication layer of this thickness between the wall and the paste, thinner "
                "than a particle spacing: the wall holds the paste with Navier's traction μ_l "
                "u_slip/δ (docs/solver.md); needs lubrication_viscosity_Pas; default none (no "
                "slip)")
          .example("0.002"));
  wall.keys.push_back(
      number<Wall>(
          "lubrication_viscosity_Pas", [](auto& w) -> auto& { return w.lubrication.viscosity_Pas; })
          .unit("Pa·s")
          .range(above(0))
          .help("the lubrication layer's viscosity μ_l (the mix's: a tribometer's viscous constant "
                "μ_l/δ times δ)")
          .example("0.1"));
  wall.keys.push_back(
      choice<Wall>(
          "pressure", {"extrapolated", "dynamic"}, [](auto& w) -> auto& { return w.pressure; },
          [](const std::string& v) {
            return v == "dynamic" ? WallPressure::dynamic : WallPressure::extrapolated;
          },
          [](const std::optional<WallPressure>& w) {
            return !w                            ? "[simulation] wall_pressure"
                   : *w == WallPressure::dynamic ? "dynamic"
                                                 : "extrapolated";
          })
          .help("this wall's pressure, as [simulation] wall_pressure says for every wall (a lifted "
                "mould may keep dynamic pressure under an extrapolated plate)")
          .example("\"dynamic\""));
  wall.keys.push_back(
      boolean<Wall>(
          "remove_when_clear", [](auto& w) -> auto& { return w.remove_when_clear; })
          .help("taken out once its lowest particle is a kernel support above the fluid (a "
                "lifted mould)")
          .example("true"));
  KeySpec motion_key;
  motion_key.key = "motion";
  motion_key.type = KeyType::table;
  motion_key.help = "the wall's prescribed motion: a table, see [wall.motion]";
  motion_key.example = "{ type = \"translate\", velocity_ms = [0.0, 0.0, 0.1] }";
  motion_key.show = [](const void*) { return std::string("fixed"); };
  wall.keys.push_back(std::move(motion_key));
  schema.push_back(std::move(wall));

  const auto sphere = KeyCondition::when("shape", {"sphere"});
  const auto clump = KeyCondition::when("shape", {"ellipsoid", "polyhedron", "stl"});
  SectionSpec aggregate{"aggregate",
                        true,
                        false,
                        "a piece of coarse aggregate: a rigid stone the paste carries, in contact "
                        "with the others and the walls (Hertz; docs/dem.md) ([[aggregate]], "
                        "3-D)",
                        {}};
  aggregate.keys = {
      key<Aggregate>(
          "name", KeyType::text, [](Aggregate& a, const KeyValue& v) { a.name = v.text; },
          [](const Aggregate&) { return std::string("aggregate<index>"); })
          .help("the name results use")
          .example("\"stone\""),
      choice<Aggregate>(
          "shape", {"sphere", "ellipsoid", "polyhedron", "stl"},
          [](auto& a) -> auto& { return a.shape; }, stone_kind, stone_name)
          .help("a sphere, or a clump of spheres fitted in an ellipsoid, a random convex "
                "polyhedron or an STL scan (docs/dem.md)")
          .example("\"polyhedron\""),
      vec3<Aggregate>(
          "center_m", [](auto& a) -> auto& { return a.center_m; })
          .unit("m")
          .required()
          .help("the sphere's centre (a clump's centre of mass) at the start")
          .example("[0.1, 0.1, 0.1]"),
      number<Aggregate>(
          "radius_m", [](auto& a) -> auto& { return a.radius_m; })
          .unit("m")
          .range(above(0))
          .applies(sphere)
          .help("its radius (at least 1.5 particle spacings)")
          .example("0.012"),
      number<Aggregate>(
          "size_m", [](auto& a) -> auto& { return a.size_m; })
          .unit("m")
          .range(above(0))
          .applies(clump)
          .required(KeyCondition::when("shape", {"ellipsoid", "polyhedron"}))
          .help("its intermediate dimension, the size a sieve sorts it by (at least 3 particle "
                "spacings); an STL scan without it keeps its own size")
          .example("0.016"),
      number<Aggregate>(
          "elongation", [](auto& a) -> auto& { return a.elongation; })
          .range({0, 1, true, false})
          .applies(KeyCondition::when("shape", {"ellipsoid", "polyhedron"}))
          .help("intermediate over long dimension, I/L (Zingg)")
          .example("0.6"),
      number<Aggregate>(
          "flatness", [](auto& a) -> auto& { return a.flatness; })
          .range({0, 1, true, false})
          .applies(KeyCondition::when("shape", {"ellipsoid", "polyhedron"}))
          .help("short over intermediate dimension, S/I (Zingg)")
          .example("0.8"),
      integer<Aggregate>(
          "vertices", [](auto& a) -> auto& { return a.vertices; })
          .range(between(6, 200))
          .applies(KeyCondition::when("shape", {"polyhedron"}))
          .help("the polyhedron's corners: the convex hull of this many random points on the "
                "ellipsoid of its proportions")
          .example("16"),
      integer<Aggregate>(
          "shape_seed", [](auto& a) -> auto& { return a.shape_seed; })
          .range(at_least(0))
          .applies(KeyCondition::when("shape", {"polyhedron"}))
          .help("the polyhedron's random draw (the same seed, the same stone)")
          .example("7"),
      key<Aggregate>(
          "stl_file", KeyType::text, [](Aggregate& a, const KeyValue& v) { a.stl_file = v.text; },
          [](const Aggregate& a) { return a.stl_file.empty() ? std::string("none") : a.stl_file; })
          .applies(KeyCondition::when("shape", {"stl"}))
          .required(KeyCondition::when("shape", {"stl"}))
          .help("a closed, consistently oriented surface, ASCII or binary, relative to the scene "
                "file")
          .example("\"crushed_stone.stl\""),
      number<Aggregate>(
          "stl_unit_m", [](auto& a) -> auto& { return a.stl_unit_m; })
          .unit("m")
          .range(above(0))
          .applies(KeyCondition::when("shape", {"stl"}))
          .help("metres per unit of the STL file's coordinates")
          .example("0.002"),
      vec3<Aggregate>(
          "turn_axis", [](auto& a) -> auto& { return a.turn_axis; })
          .applies(clump)
          .help("the axis of its turn from its shape's frame (long axis along x, short along z)")
          .example("[1.0, 0.0, 0.0]"),
      number<Aggregate>(
          "turn_deg", [](auto& a) -> auto& { return a.turn_deg; })
          .unit("°")
          .applies(clump)
          .help("the angle of that turn")
          .example("30.0"),
      vec3<Aggregate>(
          "velocity_ms", [](auto& a) -> auto& { return a.velocity_ms; })
          .unit("m/s")
          .help("its velocity at the start")
          .example("[0.0, 0.0, -0.1]"),
      boolean<Aggregate>(
          "held", [](auto& a) -> auto& { return a.held; })
          .help("held where it is: the paste flows round it, its loads are measured")
          .example("true"),
      number<Aggregate>(
          "density_kgm3", [](auto& a) -> auto& { return a.density_kgm3; })
          .unit("kg/m³")
          .range(above(0))
          .help("its density (coarse aggregate ≈ 2600)")
          .example("2650.0"),
      number<Aggregate>(
          "youngs_modulus_Pa", [](auto& a) -> auto& { return a.youngs_modulus_Pa; })
          .unit("Pa")
          .range(above(0))
          .help("Young's modulus for its contacts (seed Eq. 12); a softer value lengthens the DEM "
                "sub-step")
          .example("3e10"),
      number<Aggregate>(
          "poisson_ratio", [](auto& a) -> auto& { return a.poisson_ratio; })
          .range(between(-1, 0.5, true))
          .help("Poisson's ratio for its contacts (seed Eq. 12)")
          .example("0.2"),
      number<Aggregate>(
          "restitution", [](auto& a) -> auto& { return a.restitution; })
          .range(between(0.05, 1))
          .help("coefficient of restitution of its contacts (two pieces meet with the mean)")
          .example("0.3"),
      number<Aggregate>(
          "friction", [](auto& a) -> auto& { return a.friction; })
          .range(at_least(0))
          .help("Coulomb friction coefficient of its contacts (two pieces meet with the mean)")
          .example("0.6"),
      number<Aggregate>(
          "rolling_friction", [](auto& a) -> auto& { return a.rolling_friction; })
          .range(at_least(0))
          .help("rolling resistance μ_r of its contacts: a torque μ_r R* F_n against the rolling "
                "(0: none; two pieces meet with the mean)")
          .example("0.05"),
  };
  schema.push_back(std::move(aggregate));

  SectionSpec motion{"wall.motion",
                     false,
                     false,
                     "a wall's motion (motion = { ... } in a [[wall]]): fixed, a translation or a "
                     "rotation, between start_s and stop_s",
                     {}};
  const auto moving = [](std::vector<std::string_view> v) { return KeyCondition::when("type", v); };
  motion.keys = {
      choice<Motion>(
          "type", {"fixed", "translate", "rotate"}, [](auto& m) -> auto& { return m.kind; },
          motion_kind, motion_name)
          .help("fixed, translate or rotate")
          .example("\"rotate\""),
      vec3<Motion>(
          "velocity_ms", [](auto& m) -> auto& { return m.velocity_ms; })
          .unit("m/s")
          .applies(moving({"translate"}))
          .default_text("required without a table")
          .help("the translation's constant velocity")
          .example("[0.0, 0.0, 0.12]"),
      key<Motion>(
          "table", KeyType::rows,
          [](Motion& m, const KeyValue& v) {
            for (const auto& row : v.rows) {
              MotionSample s;
              s.time_s = row[0];
              for (std::size_t c = 1; c < row.size() && c < 4; ++c) s.value[c - 1] = row[c];
              m.table.push_back(s);
            }
          },
          [](const Motion&) { return std::string("none"); })
          .applies(moving({"rotate", "translate"}))
          .help("a time table instead of the constant: rows [t_s, vx_ms, vy_ms, vz_ms] "
                "(translate) or [t_s, omega_rads] (rotate), linear between rows, held after the "
                "last")
          .example("[[0.0, 0.0], [1.0, 3.0]]"),
      vec3<Motion>(
          "axis_point_m", [](auto& m) -> auto& { return m.axis_point_m; })
          .unit("m")
          .applies(moving({"rotate"}))
          .required(moving({"rotate"}))
          .help("a point of the rotation's axis")
          .example("[0.1, 0.0, 0.1]"),
      vec3<Motion>(
          "axis", [](auto& m) -> auto& { return m.axis; })
          .applies(moving({"rotate"}))
          .help("the axis' direction (normalised on load; right-handed)")
          .example("[0.0, 1.0, 0.0]"),
      number<Motion>(
          "omega_rads", [](auto& m) -> auto& { return m.omega_rads; })
          .unit("rad/s")
          .applies(moving({"rotate"}))
          .default_text("required without a table")
          .help("the rotation's constant angular speed")
          .example("3.0"),
      number<Motion>(
          "start_s", [](auto& m) -> auto& { return m.start_s; })
          .unit("s")
          .help("the motion starts here")
          .example("0.5"),
      number<Motion>(
          "stop_s", [](auto& m) -> auto& { return m.stop_s; })
          .unit("s")
          .help("and stops here (at rest after)")
          .example("1.0"),
  };
  schema.push_back(std::move(motion));
  return schema;
}

}  // namespace

const std::vector<SectionSpec>& scene_schema() {
  static const std::vector<SectionSpec> schema = build_schema();
  return schema;
}

const SectionSpec& scene_section(std::string_view name) {
  for (const auto& s : scene_schema()) {
    if (s.name == name) return s;
  }
  throw std::logic_error("no scene section " + std::string(name));
}

namespace {

const char* type_name(KeyType t) {
  switch (t) {
    case KeyType::number:
      return "number";
    case KeyType::integer:
      return "integer";
    case KeyType::boolean:
      return "boolean";
    case KeyType::text:
      return "string";
    case KeyType::vec3:
      return "[x, y, z]";
    case KeyType::axes:
      return "axes";
    case KeyType::rows:
      return "rows";
    default:
      return "table";
  }
}

std::string range_text(const KeySpec& k) {
  if (!k.choices.empty()) {
    std::string c;
    for (const auto& v : k.choices) c += (c.empty() ? "" : ", ") + v;
    return c;
  }
  const KeyRange& r = k.range;
  const bool lo = std::isfinite(r.min), hi = std::isfinite(r.max);
  if (lo && hi) {
    return fmt::format("{}{}, {}{}", r.min_open ? "(" : "[", r.min, r.max, r.max_open ? ")" : "]");
  }
  if (lo) return fmt::format("{} {}", r.min_open ? ">" : "≥", r.min);
  if (hi) return fmt::format("{} {}", r.max_open ? "<" : "≤", r.max);
  return "";
}

}  // namespace

std::string scene_reference_markdown() {
  std::string out =
      "# Scene reference\n\n"
      "Every table and key a scene file (TOML) may hold, as `concal scene-keys` prints it; the "
      "parser reads by the same declaration (src/solver/cpu/scene_schema.cpp), and a test keeps "
      "this file equal to that print. Units are in the key names; a key that does not apply "
      "(a radius on a box, a yield stress on a Newtonian fluid) is an error, as is an unknown "
      "one. The built-in scenes in data/scenes/ are examples.\n";
  for (const auto& section : scene_schema()) {
    out += fmt::format("\n## {}\n\n{}{}.\n\n",
                       section.array ? "[[" + section.name + "]]" : "[" + section.name + "]",
                       section.help, section.required ? " (required)" : "");
    out += "| key | type | unit | default | allowed | applies | help |\n";
    out += "|---|---|---|---|---|---|---|\n";
    Scene scene;
    Shape shape;
    Wall wall;
    Motion motion;
    Aggregate aggregate;
    const void* object = section.name == "fluid"         ? static_cast<const void*>(&shape)
                         : section.name == "wall"        ? static_cast<const void*>(&wall)
                         : section.name == "wall.motion" ? static_cast<const void*>(&motion)
                         : section.name == "aggregate"   ? static_cast<const void*>(&aggregate)
                                                         : static_cast<const void*>(&scene);
    for (const auto& k : section.keys) {
      std::string fallback = !k.default_text.empty()                         ? k.default_text
                             : k.required.kind == KeyCondition::Kind::always ? "required"
                                                                             : k.show(object);
      if (k.required.kind == KeyCondition::Kind::when && k.default_text.empty() &&
          k.required.describe() == k.applies.describe()) {
        fallback = "required";
      }
      out += fmt::format("| `{}` | {} | {} | {} | {} | {} | {} |\n", k.key, type_name(k.type),
                         k.unit.empty() ? "–" : k.unit, fallback, range_text(k),
                         k.applies.kind == KeyCondition::Kind::always ? "" : k.applies.describe(),
                         k.help);
    }
  }
  return out;
}

}  // namespace concal::solver
