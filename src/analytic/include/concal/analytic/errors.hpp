// The user-error channel: bad input or invalid parameters, reported with a message that says what
// to fix. Broken internal invariants are not reported this way.
#pragma once

#include <stdexcept>
#include <string>

namespace concal {

// A parameter value that no model accepts (negative viscosity, n outside its range, ...).
class InvalidParameter : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Input that cannot be used: a file, line and problem are in the message.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace concal
