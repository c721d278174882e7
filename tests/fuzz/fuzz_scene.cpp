// The scene reader and the check every scene passes before a run (concal simulate,
// simulate-slump --scene).
#include "concal/solver/scene.hpp"
#include "fuzz_target.hpp"

void concal::fuzz::read(const std::string& text) {
  solver::validate(solver::parse_scene(text, "fuzz.toml"));
}
