// Internal to engine/io: a whole file read into memory, bounded.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>

#include "umbra/error.hpp"

namespace umbra::io_detail {

// The file's bytes; InputError naming `path` when it is not a regular file,
// cannot be read or holds more than max_bytes (`what` names the kind of file
// in the messages). Only regular files: a FIFO would block in open().
inline std::string read_bounded_file(const std::string& path, std::size_t max_bytes, const std::string& what) {
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(st)) throw InputError(path, 0, "cannot open " + what + ": no such file");
  if (!std::filesystem::is_regular_file(st)) throw InputError(path, 0, "cannot open " + what + ": not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "cannot open " + what);
  std::string text;
  char buf[65536];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    text.append(buf, static_cast<std::size_t>(in.gcount()));
    if (text.size() > max_bytes)
      throw InputError(path, 0, what + " is larger than " + std::to_string(max_bytes) + " bytes");
  }
  if (in.bad()) throw InputError(path, 0, "cannot read " + what);
  return text;
}

}  // namespace umbra::io_detail
