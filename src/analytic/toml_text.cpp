#include "concal/analytic/toml_text.hpp"

#include <fmt/format.h>

#include "concal/analytic/errors.hpp"

namespace concal {

toml::table parse_toml(const std::string& text, const std::string& source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}:{}:{}: not valid TOML: {}", source, e.source().begin.line,
                                 e.source().begin.column, e.description()));
  }
}

}  // namespace concal
