#include "report.hpp"

#include <algorithm>
#include <cmath>

#include "output_file.hpp"
#include "umbra/evaluate.hpp"

namespace umbra::cli {

double percentile(std::vector<double> v, double q) { return evaluation_percentile(std::move(v), q); }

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

std::string csv_field(const std::string& s) { return umbra::csv_field(s); }

}  // namespace umbra::cli
