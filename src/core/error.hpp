// Errors a user can act on. Every message names the file, the key and what is allowed.
#pragma once

#include <stdexcept>
#include <string>

namespace satdem {

/// A problem with what the user gave us (a scenario, a sample file, a parameter).
/// The CLI prints what() and exits with status 2.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The numerical state became unusable (non-finite values, instability). Exit status 3.
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace satdem
