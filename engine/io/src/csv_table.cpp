#include "csv_table.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <utility>

#include "umbra/error.hpp"

namespace umbra::csv {

std::ifstream open_input(const std::string& path, const std::string& what) {
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (!ec && std::filesystem::exists(st) && !std::filesystem::is_regular_file(st))
    throw InputError(path, 0, "cannot open " + what + ": not a regular file");
  std::ifstream in(path);
  if (!in) throw InputError(path, 0, "cannot open " + what);
  return in;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string c;
  while (std::getline(ss, c, sep)) {
    while (!c.empty() && (c.back() == '\r' || c.back() == ' ')) c.pop_back();
    while (!c.empty() && c.front() == ' ') c.erase(0, 1);
    out.push_back(c);
  }
  return out;
}

Table::Table(std::istream& in, std::string name, std::string what, const std::vector<const char*>& required,
             std::size_t max_rows)
    : in_(in), name_(std::move(name)), what_(std::move(what)), max_rows_(max_rows) {
  std::string line;
  std::string cols;
  for (const char* r : required) cols += (cols.empty() ? "" : ",") + std::string(r);
  if (!std::getline(in_, line)) throw InputError(name_, 1, "empty " + what_ + " (needs a header " + cols + ")");
  const std::vector<std::string> head = split(line, ',');
  for (std::size_t i = 0; i < head.size(); ++i) col_.emplace(head[i], i);
  for (const char* k : required) {
    required_.emplace_back(k);
    if (!col_.count(k)) throw InputError(name_, 1, what_ + " header lacks the column '" + k + "'");
  }
}

bool Table::next() {
  std::string line;
  while (std::getline(in_, line)) {
    ++line_;
    if (line.empty() || line == "\r") continue;
    if (rows_ >= max_rows_) throw InputError(name_, line_, "more than " + std::to_string(max_rows_) + " rows");
    ++rows_;
    fields_ = split(line, ',');
    return true;
  }
  if (in_.bad()) throw InputError(name_, line_, "read error");
  return false;
}

const std::string& Table::text(const std::string& col) const {
  static const std::string kEmpty;
  const auto it = col_.find(col);
  if (it == col_.end() || it->second >= fields_.size()) {
    if (std::find(required_.begin(), required_.end(), col) == required_.end()) return kEmpty;
    throw InputError(name_, line_, "missing value for '" + col + "'");
  }
  return fields_[it->second];
}

double Table::number(const std::string& col) const {
  const std::string& f = text(col);
  double v = 0;
  try {
    std::size_t pos = 0;
    v = std::stod(f, &pos);
    if (pos != f.size()) throw std::invalid_argument("");
  } catch (const std::exception&) {
    throw InputError(name_, line_, "'" + col + "' value '" + f + "' is not a number");
  }
  if (!std::isfinite(v)) throw InputError(name_, line_, "'" + col + "' is not a finite number");
  return v;
}

long long Table::whole(const std::string& col, long long lo, long long hi) const {
  const double v = number(col);
  if (v != std::floor(v) || v < static_cast<double>(lo) || v > static_cast<double>(hi))
    throw InputError(
        name_, line_,
        "'" + col + "' must be a whole number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return static_cast<long long>(v);
}

}  // namespace umbra::csv
