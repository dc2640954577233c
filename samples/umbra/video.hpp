// The frames of a run as a video: Debian's ffmpeg (apt-get install ffmpeg)
// run as a child process with an argument vector (no shell), no libav*
// linked. The frames (step_NNNN.png, numbers may have gaps) are piped to it
// in step order, so the video holds each frame once; H.264 in MP4, yuv420p,
// dimensions rounded down to even ones.
#pragma once

#include <filesystem>

namespace umbra::cli {

// The message when ffmpeg is missing.
inline constexpr const char* kNeedsFfmpeg = "--video needs ffmpeg: apt-get install ffmpeg";

// Whether an executable `ffmpeg` is on PATH.
bool ffmpeg_available();

// Encodes frames_dir/step_NNNN.png at `fps` frames per second into `mp4`,
// written under a temporary name and renamed when ffmpeg succeeded. Throws
// InputError(mp4) when ffmpeg is missing (kNeedsFfmpeg) or fails (with its
// message), InputError(frames_dir) when there are no frames, and
// std::invalid_argument for an fps that is not a positive finite number.
void encode_video(const std::filesystem::path& frames_dir, const std::filesystem::path& mp4, double fps);

}  // namespace umbra::cli
