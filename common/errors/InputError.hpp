// Errors in what a user gave us (files, JSON fields, command-line values).
// The message always names the file, the place in it and what was expected.
#pragma once
#include <stdexcept>
#include <string>

namespace needle {

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A computation that cannot go on (solver failure, NaN, negative counts).
class ComputationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace needle
