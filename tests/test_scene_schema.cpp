// The scene schema (scene_schema.hpp): every key it declares parses from TOML with its example
// value and lands in the scene, where it applies; docs/scene-reference.md is the reference it
// prints; the built-in scenes parse.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>

#include "concal/analytic/errors.hpp"
#include "concal/solver/scene.hpp"
#include "concal/solver/scene_schema.hpp"

namespace {

using namespace concal::solver;

// A valid scene as tables of "key = value" lines; a key set on it replaces one of the same name.
struct SceneText {
  std::map<std::string, std::map<std::string, std::string>> tables = {
      {"simulation", {{"dimension", "2"}, {"particle_spacing_m", "0.01"}, {"end_time_s", "0.01"}}},
      {"domain", {{"min_m", "[0.0, 0.0, 0.0]"}, {"max_m", "[0.2, 0.0, 0.2]"}}},
      {"material",
       {{"density_kgm3", "1000.0"},
        {"reference_speed_ms", "1.0"},
        {"model", "\"newtonian\""},
        {"mu_Pas", "0.001"}}},
      {"fluid",
       {{"shape", "\"box\""}, {"min_m", "[0.05, 0.0, 0.05]"}, {"max_m", "[0.15, 0.0, 0.15]"}}},
  };
  std::map<std::string, std::string> wall;       // a [[wall]] when not empty
  std::map<std::string, std::string> motion;     // its motion = { ... } when not empty
  std::map<std::string, std::string> aggregate;  // an [[aggregate]] when not empty

  std::string toml() const {
    std::string out;
    for (const auto& [name, keys] : tables) {
      out += name == "fluid" ? "[[fluid]]\n" : "[" + name + "]\n";
      for (const auto& [k, v] : keys) out += k + " = " + v + "\n";
    }
    if (!wall.empty()) {
      out += "[[wall]]\n";
      for (const auto& [k, v] : wall) out += k + " = " + v + "\n";
      if (!motion.empty()) {
        out += "motion = {";
        bool first = true;
        for (const auto& [k, v] : motion) {
          out += std::string(first ? " " : ", ") + k + " = " + v;
          first = false;
        }
        out += " }\n";
      }
    }
    if (!aggregate.empty()) {
      out += "[[aggregate]]\n";
      for (const auto& [k, v] : aggregate) out += k + " = " + v + "\n";
    }
    return out;
  }
};

// The keys of `section` required where `choice` = `value` (or everywhere), with their examples:
// what a table needs besides the key under test.
std::map<std::string, std::string> required_keys(const SectionSpec& section,
                                                 const std::string& choice,
                                                 const std::string& value) {
  std::map<std::string, std::string> keys;
  if (!choice.empty()) keys[choice] = "\"" + value + "\"";
  for (const KeySpec& k : section.keys) {
    const auto& c = k.required;
    const bool needed = c.kind == KeyCondition::Kind::always ||
                        (c.kind == KeyCondition::Kind::when && c.key == choice &&
                         std::find(c.values.begin(), c.values.end(), value) != c.values.end());
    if (needed && !keys.count(k.key)) keys[k.key] = k.example;
  }
  return keys;
}

// The object a section's keys land in, in a parsed scene.
const void* object_of(const std::string& section, const Scene& s) {
  if (section == "fluid") return &s.fluid.at(0);
  if (section == "wall") return &s.walls.at(0);
  if (section == "wall.motion") return &s.walls.at(0).motion;
  if (section == "aggregate") return &s.aggregates.at(0);
  return &s;
}

// The key of a section whose value other keys' conditions name (shape, model, type), if any.
std::string choice_key(const SectionSpec& section) {
  for (const KeySpec& k : section.keys) {
    if (k.applies.kind == KeyCondition::Kind::when) return std::string(k.applies.key);
  }
  return {};
}

std::string unquoted(const std::string& s) {
  return s.size() >= 2 && s.front() == '"' ? s.substr(1, s.size() - 2) : s;
}

TEST(SceneSchema, EveryKeyParsesWithItsExampleAndLandsInTheScene) {
  // Realistic values for the laws' keys, so that each model validates.
  const std::map<std::string, std::string> law = {
      {"tau_y_Pa", "400.0"}, {"mu_p_Pas", "40.0"},    {"mu_Pas", "1.0"},
      {"K_Pasn", "40.0"},    {"mu_Pasn", "40.0"},     {"n", "0.8"},
      {"m_s", "100.0"},      {"mu_max_Pas", "4.0e5"}, {"c_Pas2", "0.1"}};
  Scene defaults;
  defaults.fluid.emplace_back();
  defaults.walls.emplace_back();
  defaults.aggregates.emplace_back();
  int checked = 0;
  for (const SectionSpec& section : scene_schema()) {
    const std::string primary = choice_key(section);
    for (const KeySpec& k : section.keys) {
      SCOPED_TRACE(section.name + "." + k.key);
      ASSERT_FALSE(k.example.empty()) << "every key has an example";
      // The table holds what its condition needs: the key's own condition, or (for the key
      // the conditions name, and for keys without one) the primary key at its example.
      std::string choice = primary, value;
      if (k.applies.kind == KeyCondition::Kind::when) {
        choice = std::string(k.applies.key);
        value = std::string(k.applies.values.front());
      } else if (!primary.empty()) {
        const KeySpec* p = nullptr;
        for (const KeySpec& q : section.keys) p = q.key == primary ? &q : p;
        value = unquoted(k.key == primary ? k.example : p->example);
      }
      std::map<std::string, std::string> keys = required_keys(section, choice, value);
      if (section.name == "material") {
        for (const KeySpec& p : section.keys) {  // the model's own parameters
          const auto& r = p.required;
          if (r.kind == KeyCondition::Kind::when && r.key == "model" &&
              std::find(r.values.begin(), r.values.end(), value) != r.values.end()) {
            keys[p.key] = law.at(p.key);
          }
        }
        if (k.key != "sound_speed_ms") keys["reference_speed_ms"] = "1.0";
      }
      if (section.name == "wall.motion") {  // a motion needs its speed, or a table
        if (value == "rotate" && k.key != "table") keys["omega_rads"] = "3.0";
        if (value == "translate" && k.key != "table") keys["velocity_ms"] = "[0.0, 0.0, 0.1]";
      }
      keys[k.key] = section.name == "material" && law.count(k.key) ? law.at(k.key) : k.example;
      SceneText text;
      if (section.name == "wall") {
        // A lubrication layer is both its keys.
        if (k.key == "lubrication_layer_m") keys["lubrication_viscosity_Pas"] = "0.1";
        if (k.key == "lubrication_viscosity_Pas") keys["lubrication_layer_m"] = "0.002";
        text.wall = keys;
        // A vane and a wall on rings need 3-D.
        if ((keys.count("shape") && keys.at("shape") == "\"vane\"") || k.key == "rings") {
          text.tables["simulation"]["dimension"] = "3";
          text.tables["domain"]["max_m"] = "[0.2, 0.2, 0.2]";
          text.tables["fluid"]["max_m"] = "[0.15, 0.15, 0.15]";
        }
        if (k.key == "motion") text.wall.erase("motion"), text.motion = {{"type", "\"fixed\""}};
      } else if (section.name == "aggregate") {  // a 3-D scene fine enough for its radius
        // The example scan is data/aggregates' (the schema's file name has no folder), in mm: at
        // twice its size it is three spacings across.
        if (keys.count("stl_file")) {
          keys["stl_file"] =
              "\"" + std::string(CONCAL_SOURCE_DIR) + "/data/aggregates/crushed_stone.stl\"";
          if (!keys.count("stl_unit_m") && !keys.count("size_m")) keys["stl_unit_m"] = "0.002";
        }
        text.aggregate = keys;
        text.tables["simulation"]["dimension"] = "3";
        text.tables["simulation"]["particle_spacing_m"] = "0.005";
        text.tables["domain"]["max_m"] = "[0.2, 0.2, 0.2]";
        text.tables["fluid"]["max_m"] = "[0.15, 0.15, 0.15]";
      } else if (section.name == "wall.motion") {
        text.wall = {
            {"shape", "\"plane\""}, {"point_m", "[0.0, 0.0, 0.0]"}, {"normal", "[0.0, 0.0, 1.0]"}};
        text.motion = keys;
      } else if (section.name == "simulation" || section.name == "domain" ||
                 section.name == "material") {
        auto& table = text.tables[section.name];
        if (section.name == "material" && value != "newtonian") table.erase("mu_Pas");
        if (k.key == "sound_speed_ms") table.erase("reference_speed_ms");
        for (auto& [kk, vv] : keys) table[kk] = vv;
      } else {
        text.tables[section.name] = keys;
      }
      Scene parsed;
      try {
        parsed = parse_scene(text.toml(), "schema.toml");
      } catch (const concal::InputError& e) {
        FAIL() << e.what() << "\n" << text.toml();
      }
      // The value landed: the key reads otherwise than its default after the parse (a key whose
      // default is a rule or a fixed word cannot say, and is checked by the parse alone).
      const std::string before = k.show(object_of(section.name, defaults));
      const std::string after = k.show(object_of(section.name, parsed));
      const bool fixed_word = !k.default_text.empty() || before == "required" ||
                              k.type == KeyType::rows || k.type == KeyType::axes ||
                              k.type == KeyType::table || k.key == "name" ||
                              k.key == "packed_neighbours" || before.rfind("1 (hbp)", 0) == 0;
      if (!fixed_word) {
        EXPECT_NE(before, after) << "the example equals the default";
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 60);
}

TEST(SceneSchema, MotionTablesOfBothKindsParse) {
  // A translation table [t, vx, vy, vz] and a rotation table [t, ω]: read as rows, in order.
  SceneText text;
  text.wall = {
      {"shape", "\"plane\""}, {"point_m", "[0.0, 0.0, 0.0]"}, {"normal", "[0.0, 0.0, 1.0]"}};
  text.motion = {{"type", "\"translate\""},
                 {"table", "[[0.0, 0.0, 0.0, 0.0], [0.5, 0.1, 0.0, 0.0]]"}};
  const Scene t = parse_scene(text.toml(), "t.toml");
  ASSERT_EQ(t.walls.at(0).motion.table.size(), 2u);
  EXPECT_DOUBLE_EQ(t.walls[0].motion.table[1].time_s, 0.5);
  EXPECT_DOUBLE_EQ(t.walls[0].motion.table[1].value[0], 0.1);
  text.motion = {{"type", "\"rotate\""},
                 {"axis_point_m", "[0.1, 0.0, 0.1]"},
                 {"table", "[[0.0, 0.0], [1.0, 2.0], [2.0, 2.0]]"}};
  const Scene r = parse_scene(text.toml(), "r.toml");
  ASSERT_EQ(r.walls.at(0).motion.table.size(), 3u);
  EXPECT_DOUBLE_EQ(r.walls[0].motion.table[1].value[0], 2.0);
  // A translation row of the rotation's width is refused with the row's form.
  text.motion = {{"type", "\"translate\""}, {"table", "[[0.0, 0.0], [1.0, 2.0]]"}};
  try {
    parse_scene(text.toml(), "bad.toml");
    FAIL() << "no error";
  } catch (const concal::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("rows must be [t_s, vx_ms, vy_ms, vz_ms]"),
              std::string::npos)
        << e.what();
  }
}

TEST(SceneSchema, TheReferenceFileIsWhatSceneKeysPrints) {
  // Regenerate with: ./build/concal scene-keys > docs/scene-reference.md
  std::ifstream in(std::string(CONCAL_SOURCE_DIR) + "/docs/scene-reference.md");
  ASSERT_TRUE(in) << "docs/scene-reference.md is missing";
  const std::string file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(file, scene_reference_markdown())
      << "docs/scene-reference.md differs from the schema: ./build/concal scene-keys > "
         "docs/scene-reference.md";
}

TEST(SceneSchema, EveryBuiltInSceneParses) {
  for (const auto& entry :
       std::filesystem::directory_iterator(std::string(CONCAL_SOURCE_DIR) + "/data/scenes")) {
    if (entry.path().extension() != ".toml") continue;
    SCOPED_TRACE(entry.path().string());
    EXPECT_NO_THROW(load_scene(entry.path().string()));
  }
}

}  // namespace
