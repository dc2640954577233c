#include "output_file.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "umbra/error.hpp"

namespace umbra::cli {

std::filesystem::path temporary_sibling(const std::filesystem::path& path) {
  return path.parent_path() / ("." + path.filename().string() + ".tmp-" + std::to_string(::getpid()));
}

void replace_file(const std::filesystem::path& tmp, const std::filesystem::path& path) {
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw InputError(path.string(), 0, "cannot write the file: " + ec.message());
  }
}

void make_output_dir(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir))
    throw InputError(
        dir.string(), 0,
        "cannot create the output directory" + (ec ? ": " + ec.message() : std::string(": not a directory")));
}

OutputFile::OutputFile(std::filesystem::path path) : path_(std::move(path)), tmp_(temporary_sibling(path_)) {
  errno = 0;
  out_.open(tmp_, std::ios::binary | std::ios::trunc);
  if (!out_)
    throw InputError(path_.string(), 0,
                     std::string("cannot write the file") + (errno ? std::string(": ") + std::strerror(errno) : ""));
}

OutputFile::~OutputFile() {
  if (committed_) return;
  out_.close();
  std::error_code ec;
  std::filesystem::remove(tmp_, ec);
}

void OutputFile::commit() {
  errno = 0;
  out_.flush();
  const bool ok = static_cast<bool>(out_);
  const int err = errno;
  out_.close();
  if (!ok || out_.fail()) {
    std::error_code ec;
    std::filesystem::remove(tmp_, ec);
    throw InputError(path_.string(), 0,
                     std::string("cannot write the file") + (err ? std::string(": ") + std::strerror(err) : "") +
                         " (nothing written there)");
  }
  replace_file(tmp_, path_);
  committed_ = true;
}

}  // namespace umbra::cli
