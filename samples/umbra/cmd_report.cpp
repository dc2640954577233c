// umbra report DIR: the HTML page of a run's or drive's output directory,
// and with --video its frames as an MP4.
#include <cstdio>
#include <string>

#include "commands.hpp"
#include "html_report.hpp"
#include "options.hpp"
#include "umbra/error.hpp"
#include "video.hpp"

namespace umbra::cli {
namespace {

const char* kHelp =
    "usage: umbra report DIR [--video FILE.mp4] [--fps F]\n"
    "\n"
    "Writes DIR/report.html from the output directory of umbra run or umbra drive\n"
    "(DIR/steps.csv, DIR/summary.json and, written with --frames, DIR/frames/): a step\n"
    "slider over the frames (arrow keys too), the occluded area (tracked and memoryless),\n"
    "velocity, risk and agent curves with a cursor at the slider's step (click a curve\n"
    "to go there), and the run's parameters and summary. The page needs no network:\n"
    "script and data are inside it, the frames beside it (keep DIR together).\n"
    "report.html#step=N opens it at time step N.\n"
    "\n"
    "options:\n"
    "  --video FILE.mp4  also encode DIR/frames/step_NNNN.png in step order as H.264\n"
    "                    (yuv420p) with Debian's ffmpeg (apt-get install ffmpeg)\n"
    "  --fps F           the video's frames per second (default: real time, one over\n"
    "                    the median time_s step of steps.csv)\n"
    "  -h, --help        this help\n"
    "\n"
    "Exit 0 on success, 1 for a usage error, 2 when DIR lacks steps.csv or summary.json,\n"
    "either is malformed (\"error: FILE:LINE: what\"), or --video has no ffmpeg or frames.\n";

}  // namespace

int cmd_report(const Args& args) {
  std::string dir, video;
  double fps = 0;
  const auto stop = parse_or_exit(
      [&] {
        OptionSet set("report");
        set.app().add_option("DIR", dir)->required();
        set.app().add_option("--video", video);
        set.app().add_option("--fps", fps)->check(number_in(0.01, 1000));
        set.parse(args);
        if (fps > 0 && video.empty()) throw UsageError("--fps needs --video FILE.mp4; see umbra report --help");
      },
      kHelp);
  if (stop) return *stop;
  if (!video.empty() && !ffmpeg_available()) {  // before any work
    print_error(video + ": " + kNeedsFfmpeg + " (no ffmpeg on PATH)");
    return kExitBadInput;
  }
  write_html_report(dir);
  std::printf("wrote %s\n", (std::filesystem::path(dir) / "report.html").string().c_str());
  if (!video.empty()) {
    if (fps <= 0) fps = real_time_fps(read_steps_csv(std::filesystem::path(dir) / "steps.csv"));
    encode_video(std::filesystem::path(dir) / "frames", video, fps);
    std::printf("wrote %s (%g frames per second)\n", video.c_str(), fps);
  }
  return 0;
}

}  // namespace umbra::cli
