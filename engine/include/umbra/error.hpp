// Errors for input that cannot be used. The message reads "FILE:LINE: what is
// wrong" (LINE omitted when unknown); command-line programs print it after
// "error: " and exit with code 2.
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

// Exit code for unusable input, shared by every program.
inline constexpr int kExitBadInput = 2;

}  // namespace umbra
