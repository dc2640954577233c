#include "umbra/kernels/boundary.hpp"

namespace umbra::kernels {
namespace {

// Appends a run to out while it has room; counts it always.
struct RunSink {
  std::span<EdgeRun> out;
  std::size_t n = 0;
  void add(std::int32_t x0, std::int32_t y0, std::int32_t x1, std::int32_t y1) {
    if (n < out.size()) out[n] = {x0, y0, x1, y1};
    ++n;
  }
};

// Row line y (between rows y - 1 and y): edge at column c when the cells on
// either side differ.
void row_line(const std::uint8_t* above, const std::uint8_t* below, int width, int y, RunSink& sink) {
  int start = -1;
  for (int c = 0; c < width; ++c) {
    const bool a = above && above[c] != 0, b = below && below[c] != 0;
    if (a != b) {
      if (start < 0) start = c;
    } else if (start >= 0) {
      sink.add(start, y, c, y);
      start = -1;
    }
  }
  if (start >= 0) sink.add(start, y, width, y);
}

// Column line x (between columns x - 1 and x), scanning down the rows.
void column_line(const std::uint8_t* occ, int width, int height, int x, RunSink& sink) {
  int start = -1;
  for (int r = 0; r < height; ++r) {
    const std::uint8_t* row = occ + static_cast<std::size_t>(r) * static_cast<std::size_t>(width);
    const bool l = x > 0 && row[x - 1] != 0, rt = x < width && row[x] != 0;
    if (l != rt) {
      if (start < 0) start = r;
    } else if (start >= 0) {
      sink.add(x, start, x, r);
      start = -1;
    }
  }
  if (start >= 0) sink.add(x, start, x, height);
}

}  // namespace

std::size_t boundary_runs(std::span<const std::uint8_t> occupied, int width, int height, std::span<EdgeRun> out) {
  if (width <= 0 || height <= 0 || occupied.size() < static_cast<std::size_t>(width) * static_cast<std::size_t>(height))
    return 0;
  RunSink sink{out};
  const std::uint8_t* occ = occupied.data();
  const auto w = static_cast<std::size_t>(width);
  for (int y = 0; y <= height; ++y)
    row_line(y > 0 ? occ + (static_cast<std::size_t>(y) - 1) * w : nullptr,
             y < height ? occ + static_cast<std::size_t>(y) * w : nullptr, width, y, sink);
  for (int x = 0; x <= width; ++x) column_line(occ, width, height, x, sink);
  return sink.n;
}

}  // namespace umbra::kernels
