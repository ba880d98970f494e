#pragma once
/// \file error.hpp
/// The one exception type of spraypath. Every stage throws `spraypath::Error` with a message a
/// user can act on (which file, which line or byte, what was expected). The library never prints.

#include <stdexcept>
#include <string>

namespace spraypath {

/// What kind of failure an `Error` reports; the command line maps each kind to its exit code.
enum class ErrorKind {
  usage = 2,      ///< an option or argument is wrong (exit code 2)
  bad_input = 3,  ///< an input file or value cannot be used (exit code 3)
  output = 4,     ///< an output could not be written (exit code 4)
  unsafe = 5,     ///< the path cannot be made safe: some motion comes too close to the part (exit code 5)
};

/// The exception thrown by every spraypath function.
class Error : public std::runtime_error {
 public:
  Error(ErrorKind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
  /// The category, which decides the exit code of the command-line tool.
  [[nodiscard]] ErrorKind kind() const noexcept { return kind_; }
  /// The process exit code for this error (2 usage, 3 bad input, 4 output failure, 5 unsafe path).
  [[nodiscard]] int exitCode() const noexcept { return static_cast<int>(kind_); }

 private:
  ErrorKind kind_;
};

}  // namespace spraypath
