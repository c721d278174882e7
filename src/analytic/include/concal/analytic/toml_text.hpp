// A TOML file's text as a table, or InputError "FILE:LINE:COLUMN: not valid TOML: ..." — the one
// place every TOML reader (scenes, vane geometries, grading curves) turns a syntax error into the
// user's message.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include <toml++/toml.h>

namespace concal {

toml::table parse_toml(const std::string& text, const std::string& source);

// The entry of a reader's key list (entries with a `name`) that a file's key names; nullptr for a
// key the reader does not know (which it refuses naming the file's line).
template <class Key, std::size_t N>
const Key* find_key(const Key (&keys)[N], std::string_view name) {
  for (const Key& k : keys) {
    if (name == k.name) return &k;
  }
  return nullptr;
}

}  // namespace concal
