// umbra's error policy, one type per cause (docs/design.md, "Errors"):
//   InputError            unusable input: a file, a configuration value, an
//                         ego state or a scenario the engine cannot use.
//                         Programs print "error: FILE:LINE: what" and exit 2.
//   std::invalid_argument misuse of the API by a caller's code (a parameter
//                         no input could produce: a non-positive dt passed in
//                         code, a cap the module cannot honour). Exit 2 in the
//                         programs too, since their options reach it.
//   std::length_error     more work than the capacity sized at construction
//                         (obstacles, trajectories). Exit 2.
//   InternalError         a failure inside umbra or a library it uses (GEOS),
//                         not caused by the input. Exit 3: please report it.
//   Usage errors          of the programs' options: exit 1 (samples/).
#pragma once

#include <stdexcept>
#include <string>

namespace umbra {

class InputError : public std::runtime_error {
 public:
  InputError(const std::string& file, int line, const std::string& what)
      : std::runtime_error(format(file, line, what)), file_(file), line_(line) {}
  const std::string& file() const { return file_; }
  int line() const { return line_; }

  static std::string format(const std::string& file, int line, const std::string& what) {
    std::string s = file;
    if (line > 0) s += ":" + std::to_string(line);
    return s + ": " + what;
  }

 private:
  std::string file_;
  int line_;
};

// A failure that no input explains (e.g. a GEOS overlay that fails even
// after snap-rounding).
class InternalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Exit codes shared by every program.
inline constexpr int kExitUsage = 1;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitInternal = 3;

}  // namespace umbra
