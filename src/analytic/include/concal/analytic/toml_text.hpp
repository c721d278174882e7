// A TOML file's text as a table, or InputError "FILE:LINE:COLUMN: not valid TOML: ..." — the one
// place every TOML reader (scenes, vane geometries, grading curves) turns a syntax error into the
// user's message.
#pragma once

#include <string>

#include <toml++/toml.h>

namespace concal {

toml::table parse_toml(const std::string& text, const std::string& source);

}  // namespace concal
