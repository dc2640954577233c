#include "umbra/ego_csv.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

#include "umbra/error.hpp"

namespace umbra {
namespace {
// Rows beyond this many are rejected: the ego CSV is read whole.
constexpr std::size_t kMaxCsvRows = 10'000'000;
}  // namespace

EgoPath read_ego_csv(const std::string& path) {
  // Only regular files: a FIFO would block in open() until a writer comes.
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (!ec && std::filesystem::exists(st) && !std::filesystem::is_regular_file(st))
    throw InputError(path, 0, "cannot open ego CSV: not a regular file");
  std::ifstream in(path);
  if (!in) throw InputError(path, 0, "cannot open ego CSV");
  return read_ego_csv(in, path);
}

EgoPath read_ego_csv(std::istream& in, const std::string& path) {
  std::string line;
  if (!std::getline(in, line))
    throw InputError(path, 1, "empty ego CSV (needs a header step,x,y,orientation,velocity)");
  auto split = [](const std::string& s) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    std::string c;
    while (std::getline(ss, c, ',')) {
      while (!c.empty() && (c.back() == '\r' || c.back() == ' ')) c.pop_back();
      while (!c.empty() && c.front() == ' ') c.erase(0, 1);
      out.push_back(c);
    }
    return out;
  };
  std::map<std::string, std::size_t> col;
  auto head = split(line);
  for (std::size_t i = 0; i < head.size(); ++i) col[head[i]] = i;
  for (const char* k : {"step", "x", "y", "orientation", "velocity"})
    if (!col.count(k)) throw InputError(path, 1, std::string("ego CSV header lacks the column '") + k + "'");
  EgoPath e;
  int ln = 1, last = -1;
  while (std::getline(in, line)) {
    ++ln;
    if (line.empty() || line == "\r") continue;
    if (e.states.size() >= kMaxCsvRows) throw InputError(path, ln, "more than 10,000,000 rows");
    auto f = split(line);
    auto num = [&](const char* k) {
      const std::size_t i = col[k];
      if (i >= f.size()) throw InputError(path, ln, std::string("missing value for '") + k + "'");
      try {
        std::size_t pos = 0;
        double v = std::stod(f[i], &pos);
        if (pos != f[i].size()) throw std::invalid_argument("");
        if (!std::isfinite(v)) throw InputError(path, ln, std::string("'") + k + "' is not a finite number");
        return v;
      } catch (const InputError&) {
        throw;
      } catch (const std::exception&) {
        throw InputError(path, ln, std::string("'") + k + "' value '" + f[i] + "' is not a number");
      }
    };
    const double st = num("step");
    if (st != std::floor(st) || st < 0 || st > 1e7) throw InputError(path, ln, "step must be a whole number >= 0");
    if (static_cast<int>(st) <= last) throw InputError(path, ln, "steps must increase");
    last = static_cast<int>(st);
    const double x = num("x"), y = num("y");
    if (std::abs(x) > 1e8 || std::abs(y) > 1e8) throw InputError(path, ln, "absurd ego position");
    e.steps.push_back(last);
    e.states.push_back({Vec2(x, y), num("orientation"), num("velocity")});
  }
  if (in.bad()) throw InputError(path, ln, "read error");
  if (e.states.empty()) throw InputError(path, ln, "ego CSV has no rows");
  return e;
}

}  // namespace umbra
