#include "report.hpp"

#include <algorithm>
#include <cmath>

#include "output_file.hpp"

namespace umbra::cli {

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::min(v.size() - 1, i == 0 ? 0 : i - 1)];
}

Json json_number(double v) {
  if (std::isnan(v)) return nullptr;
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return v;
}

std::string json_text(const Json& j) { return j.dump(2, ' ', false, Json::error_handler_t::replace); }

void write_json_file(const std::filesystem::path& path, const Json& j) {
  OutputFile file(path);
  file.stream() << json_text(j) << "\n";
  file.commit();
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

}  // namespace umbra::cli
