#include "video.hpp"

#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "html_report.hpp"
#include "output_file.hpp"
#include "umbra/error.hpp"

extern char** environ;

namespace umbra::cli {
namespace {

namespace fs = std::filesystem;

// The first executable `ffmpeg` in PATH's directories (an empty entry is the
// current directory; without PATH, /usr/bin and /bin).
std::optional<fs::path> find_ffmpeg() {
  const char* env = std::getenv("PATH");
  const std::string path = env ? env : "/usr/bin:/bin";
  for (std::size_t start = 0; start <= path.size();) {
    std::size_t end = path.find(':', start);
    if (end == std::string::npos) end = path.size();
    const std::string dir = path.substr(start, end - start);
    const fs::path exe = fs::path(dir.empty() ? "." : dir) / "ffmpeg";
    std::error_code ec;
    if (fs::is_regular_file(exe, ec) && ::access(exe.c_str(), X_OK) == 0) return exe;
    start = end + 1;
  }
  return std::nullopt;
}

// fps as ffmpeg's rational P/Q (10/3, not 3.33333: the video's time base
// stays exact) when one with Q <= 1001 is within 1e-6; else as a decimal.
std::string fps_text(double fps) {
  for (long long q = 1; q <= 1001; ++q) {
    const double p = std::round(fps * static_cast<double>(q));
    if (p >= 1 && std::fabs(p / static_cast<double>(q) - fps) <= 1e-6 * fps)
      return std::to_string(static_cast<long long>(p)) + "/" + std::to_string(q);
  }
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", fps);
  return b;
}

// PNGs on stdin at `fps`, each frame once (-xerror: a frame that does not
// decode fails the run instead of being dropped); H.264, yuv420p, even dimensions,
// MP4 (named explicitly: the temporary name has no .mp4), into `out` through
// file: (so no part of the path reads as another protocol).
std::vector<std::string> ffmpeg_args(const fs::path& exe, double fps, const fs::path& out) {
  return {exe.string(),
          "-hide_banner",
          "-nostats",
          "-loglevel",
          "error",
          "-xerror",
          "-y",
          "-f",
          "image2pipe",
          "-framerate",
          fps_text(fps),
          "-c:v",
          "png",
          "-i",
          "pipe:0",
          "-vf",
          "scale=trunc(iw/2)*2:trunc(ih/2)*2",
          "-c:v",
          "libx264",
          "-pix_fmt",
          "yuv420p",
          "-movflags",
          "+faststart",
          "-f",
          "mp4",
          "file:" + fs::absolute(out).string()};
}

struct Fd {
  int fd = -1;
  Fd() = default;
  explicit Fd(int f) : fd(f) {}
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  ~Fd() { reset(); }
  void reset() {
    if (fd >= 0) ::close(fd);
    fd = -1;
  }
};

// A temporary file for ffmpeg's messages, removed at the end.
struct LogFile {
  std::string path;
  Fd fd;
  LogFile() {
    path = (fs::temp_directory_path() / "umbra-ffmpeg-XXXXXX").string();
    fd.fd = ::mkostemp(path.data(), O_CLOEXEC);
    if (fd.fd < 0) throw InputError(path, 0, std::string("cannot create ffmpeg's log: ") + std::strerror(errno));
  }
  LogFile(const LogFile&) = delete;
  LogFile& operator=(const LogFile&) = delete;
  ~LogFile() { ::unlink(path.c_str()); }
  // Its last lines, joined (at most ~400 characters).
  std::string tail() const {
    std::ifstream in(path);
    std::vector<std::string> lines;
    for (std::string l; std::getline(in, l);)
      if (!l.empty()) lines.push_back(l);
    std::string s;
    for (std::size_t i = lines.size() > 3 ? lines.size() - 3 : 0; i < lines.size(); ++i)
      s += (s.empty() ? "" : "; ") + lines[i];
    return s.size() > 400 ? s.substr(s.size() - 400) : s.empty() ? "no message" : s;
  }
};

// Starts args[0] with stdin from `in`, stdout and stderr into `log`, SIGPIPE
// at its default.
pid_t spawn(const std::vector<std::string>& args, int in, int log) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, in, 0);
  posix_spawn_file_actions_adddup2(&fa, log, 1);
  posix_spawn_file_actions_adddup2(&fa, log, 2);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t def;
  sigemptyset(&def);
  sigaddset(&def, SIGPIPE);
  posix_spawnattr_setsigdefault(&attr, &def);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGDEF);
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = ::posix_spawn(&pid, argv[0], &fa, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) throw InputError(args[0], 0, std::string("cannot run ffmpeg: ") + std::strerror(rc));
  return pid;
}

// All of [p, p + n) into fd; false when the reader has gone (EPIPE).
bool write_all(int fd, const char* p, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    p += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

// Every frame's bytes into fd, in order; false when ffmpeg stopped reading.
// SIGPIPE is blocked in this thread meanwhile (a write then fails with
// EPIPE) and a pending one consumed, so the process is not killed.
bool feed_frames(int fd, const std::vector<StepFrame>& frames) {
  sigset_t pipe_set, old;
  sigemptyset(&pipe_set);
  sigaddset(&pipe_set, SIGPIPE);
  pthread_sigmask(SIG_BLOCK, &pipe_set, &old);
  struct Restore {
    sigset_t pending, mask;
    ~Restore() {
      const timespec zero{0, 0};
      while (sigtimedwait(&pending, nullptr, &zero) > 0) {}
      pthread_sigmask(SIG_SETMASK, &mask, nullptr);
    }
  } restore{pipe_set, old};
  std::vector<char> buf(1 << 16);
  for (const StepFrame& f : frames) {
    std::ifstream in(f.path, std::ios::binary);
    if (!in) throw InputError(f.path.string(), 0, "cannot read the frame");
    char sig[8] = {};
    in.read(sig, sizeof sig);
    if (in.gcount() != 8 || std::memcmp(sig, "\x89PNG\r\n\x1a\n", 8) != 0)
      throw InputError(f.path.string(), 0, "not a PNG file");
    if (!write_all(fd, sig, sizeof sig)) return false;
    while (in) {
      in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
      if (!write_all(fd, buf.data(), static_cast<std::size_t>(in.gcount()))) return false;
    }
    if (in.bad()) throw InputError(f.path.string(), 0, "cannot read the frame");
  }
  return true;
}

int wait_for(pid_t pid) {
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return -1;
  return status;
}

std::string exit_text(int status) {
  if (status == -1) return "lost";
  if (WIFSIGNALED(status)) return "killed by signal " + std::to_string(WTERMSIG(status));
  return "exit " + std::to_string(WEXITSTATUS(status));
}

// Runs ffmpeg on the frames into `tmp`; ffmpeg's wait status and whether it
// read every frame. Rethrows (after ffmpeg ended) when a frame is unreadable.
std::pair<int, bool> run_ffmpeg(const fs::path& exe, const std::vector<StepFrame>& frames, const fs::path& tmp,
                                double fps, const LogFile& log) {
  int p[2];
  if (::pipe2(p, O_CLOEXEC) != 0) throw InputError(tmp.string(), 0, std::string("pipe: ") + std::strerror(errno));
  Fd read_end(p[0]), write_end(p[1]);
  const pid_t pid = spawn(ffmpeg_args(exe, fps, tmp), read_end.fd, log.fd.fd);
  read_end.reset();
  std::exception_ptr failure;
  bool fed = false;
  try {
    fed = feed_frames(write_end.fd, frames);
  } catch (...) {
    failure = std::current_exception();
  }
  write_end.reset();  // end of input: ffmpeg finishes the file
  const int status = wait_for(pid);
  if (failure) std::rethrow_exception(failure);
  return {status, fed};
}

}  // namespace

bool ffmpeg_available() { return find_ffmpeg().has_value(); }

void encode_video(const fs::path& frames_dir, const fs::path& mp4, double fps) {
  if (!std::isfinite(fps) || fps <= 0) throw std::invalid_argument("encode_video: fps must be a positive number");
  const std::optional<fs::path> exe = find_ffmpeg();
  if (!exe) throw InputError(mp4.string(), 0, std::string(kNeedsFfmpeg) + " (no ffmpeg on PATH)");
  const std::vector<StepFrame> frames = list_step_frames(frames_dir);
  if (frames.empty())
    throw InputError(frames_dir.string(), 0, "no frames (step_NNNN.png) to encode: write them with --frames");
  if (mp4.has_parent_path()) make_output_dir(mp4.parent_path());
  const fs::path tmp = temporary_sibling(mp4);
  LogFile log;
  std::pair<int, bool> r{-1, false};
  try {
    r = run_ffmpeg(*exe, frames, tmp, fps, log);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  const bool ok = r.first != -1 && WIFEXITED(r.first) && WEXITSTATUS(r.first) == 0;
  if (!ok || !r.second) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw InputError(mp4.string(), 0,
                     "ffmpeg failed (" + exit_text(r.first) + (r.second ? "" : ", did not read every frame") +
                         "): " + log.tail() + " (nothing written there)");
  }
  replace_file(tmp, mp4);
}

}  // namespace umbra::cli
