// The scene schema, declared once: every table a scene file may hold, and every key of each with
// its type, unit, default, allowed range, where it applies and one line of help. The parser
// (parse_scene) reads by it: unknown keys are refused with the nearest known one (or the table a
// key belongs in), values are checked against their type and range, keys that do not apply to a
// shape, model or motion are refused. `concal scene-keys` prints it, and docs/scene-reference.md
// is that print (a test keeps the two equal).
//
// Defaults are not written here: each is the value a default-constructed Scene (or Material,
// Shape, Wall, Motion) holds, read through the key's binding, so the struct's initialiser is the
// one place a default is declared.
#pragma once

#include <array>
#include <functional>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "concal/solver/scene.hpp"

namespace concal::solver {

enum class KeyType {
  number,   // a finite number
  integer,  // a whole number
  boolean,  // true or false
  text,     // a string
  vec3,     // [x, y, z], finite numbers
  axes,     // a list of axis names, "x", "y", "z"
  rows,     // a table of rows of numbers ([t_s, ...], times increasing)
  table,    // a sub-table with its own section (a wall's motion)
};

// Where a number may lie: [min, max], either end open.
struct KeyRange {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_open = false, max_open = false;
};

// A value as read from TOML, by its key's type.
struct KeyValue {
  double number = 0;
  long integer = 0;
  bool boolean = false;
  std::string text;
  Vec vec{0, 0, 0};
  std::array<bool, 3> axes{false, false, false};
  std::vector<std::vector<double>> rows;
};

// Where a key applies or is required: always, never, or where another key of its table (read
// before it) has one of some values ("shape" in {"cylinder", "cone"}).
struct KeyCondition {
  enum class Kind { always, never, when } kind = Kind::always;
  std::string_view key;
  std::vector<std::string_view> values;

  static KeyCondition always() { return {}; }
  static KeyCondition never() { return {Kind::never, {}, {}}; }
  static KeyCondition when(std::string_view key, std::vector<std::string_view> values) {
    return {Kind::when, key, std::move(values)};
  }
  std::string describe() const;  // "shape = cylinder|cone"
};

// One key. `store` puts a checked value into the table's object (a Scene, Material, Shape, Wall
// or Motion, as `void*`); `show` says the default, from a default-constructed object.
struct KeySpec {
  std::string key;
  KeyType type = KeyType::number;
  std::string unit;  // "m", "s", "Pa", "kg/m³", ...; "" dimensionless
  KeyRange range{};
  std::vector<std::string> choices;  // a closed set of values (text, or integers written out)
  KeyCondition applies = KeyCondition::always();
  KeyCondition required = KeyCondition::never();
  std::string help;
  std::string example;  // a valid TOML value (the schema test parses each key with it)
  std::function<void(void* object, const KeyValue& value)> store;
  std::function<std::string(const void* object)> show;
  std::string default_text;  // overrides `show` where the default is a rule ("end_time_s / 10")
};

struct SectionSpec {
  std::string name;    // "simulation", "wall", "wall.motion"
  bool array = false;  // [[fluid]], [[wall]]: an array of tables
  bool required = false;
  std::string help;
  std::vector<KeySpec> keys;
};

// The whole schema, in the order of the reference.
const std::vector<SectionSpec>& scene_schema();
const SectionSpec& scene_section(std::string_view name);

// The reference as Markdown (`concal scene-keys`, docs/scene-reference.md).
std::string scene_reference_markdown();

}  // namespace concal::solver
