// Output files written under a temporary name beside the final one and
// renamed into place once complete: a failed write (a full disk, a file size
// limit, a directory that is not writable) leaves no file that looks
// complete, only a clear error.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>

namespace umbra::cli {

class OutputFile {
 public:
  // Opens `path`'s temporary sibling. Throws InputError(path) when it cannot
  // (with the system's reason).
  explicit OutputFile(std::filesystem::path path);
  ~OutputFile();  // removes the temporary file unless committed
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  std::ofstream& stream() { return out_; }
  // Flushes, checks every write succeeded, closes and renames into place.
  // Throws InputError(path) otherwise (the temporary file is removed).
  void commit();
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_, tmp_;
  std::ofstream out_;
  bool committed_ = false;
};

// The directory `dir` exists (created if needed); throws InputError(dir) with
// the system's reason when it cannot be created or is not a directory.
void make_output_dir(const std::filesystem::path& dir);

// For writers that take a file name (Cairo's PNGs): `write(tmp)` writes the
// temporary sibling, which then replaces `path`. Throws InputError(path).
template <class Write>
void write_atomically(const std::filesystem::path& path, Write&& write);

// The temporary sibling of `path` (same directory, so the rename is atomic).
std::filesystem::path temporary_sibling(const std::filesystem::path& path);
// Renames `tmp` onto `path`; throws InputError(path) with the reason.
void replace_file(const std::filesystem::path& tmp, const std::filesystem::path& path);

template <class Write>
void write_atomically(const std::filesystem::path& path, Write&& write) {
  const std::filesystem::path tmp = temporary_sibling(path);
  try {
    write(tmp.string());
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw;
  }
  replace_file(tmp, path);
}

}  // namespace umbra::cli
