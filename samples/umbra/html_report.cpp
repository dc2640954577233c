#include "html_report.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include "output_file.hpp"
#include "report_page_assets.hpp"  // generated from report_page/ (cmake/UmbraEmbedText.cmake)
#include "umbra/error.hpp"

namespace umbra::cli {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

// ---- SHA-256 (FIPS 180-4) and base64, for the page's CSP hashes.

constexpr std::array<std::uint32_t, 64> kSha256K = {
    0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5,
    0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174,
    0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da,
    0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967,
    0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85,
    0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070,
    0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
    0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2};

std::uint32_t rotr(std::uint32_t x, int n) { return (x >> n) | (x << (32 - n)); }

void sha256_block(std::array<std::uint32_t, 8>& h, const unsigned char* p) {
  std::array<std::uint32_t, 64> w{};
  for (int i = 0; i < 16; ++i)
    w[i] = std::uint32_t(p[4 * i]) << 24 | std::uint32_t(p[4 * i + 1]) << 16 | std::uint32_t(p[4 * i + 2]) << 8 |
           std::uint32_t(p[4 * i + 3]);
  for (int i = 16; i < 64; ++i) {
    const std::uint32_t s0 = rotr(w[i - 15], 7) ^ rotr(w[i - 15], 18) ^ (w[i - 15] >> 3);
    const std::uint32_t s1 = rotr(w[i - 2], 17) ^ rotr(w[i - 2], 19) ^ (w[i - 2] >> 10);
    w[i] = w[i - 16] + s0 + w[i - 7] + s1;
  }
  std::array<std::uint32_t, 8> v = h;  // a b c d e f g h
  for (int i = 0; i < 64; ++i) {
    const std::uint32_t s1 = rotr(v[4], 6) ^ rotr(v[4], 11) ^ rotr(v[4], 25);
    const std::uint32_t ch = (v[4] & v[5]) ^ (~v[4] & v[6]);
    const std::uint32_t t1 = v[7] + s1 + ch + kSha256K[i] + w[i];
    const std::uint32_t s0 = rotr(v[0], 2) ^ rotr(v[0], 13) ^ rotr(v[0], 22);
    const std::uint32_t t2 = s0 + ((v[0] & v[1]) ^ (v[0] & v[2]) ^ (v[1] & v[2]));
    for (int j = 7; j > 0; --j) v[j] = v[j - 1];
    v[4] += t1;
    v[0] = t1 + t2;
  }
  for (int j = 0; j < 8; ++j) h[j] += v[j];
}

std::array<unsigned char, 32> sha256(std::string_view text) {
  std::array<std::uint32_t, 8> h = {0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a,
                                    0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19};
  std::string m(text);
  m += static_cast<char>(0x80);
  while (m.size() % 64 != 56) m += '\0';
  const std::uint64_t bits = static_cast<std::uint64_t>(text.size()) * 8;
  for (int i = 7; i >= 0; --i) m += static_cast<char>((bits >> (8 * i)) & 0xff);
  for (std::size_t off = 0; off < m.size(); off += 64)
    sha256_block(h, reinterpret_cast<const unsigned char*>(m.data() + off));
  std::array<unsigned char, 32> out{};
  for (int i = 0; i < 32; ++i) out[i] = static_cast<unsigned char>(h[i / 4] >> (24 - 8 * (i % 4)));
  return out;
}

std::string base64(const unsigned char* p, std::size_t n) {
  static const char* abc = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string o;
  for (std::size_t i = 0; i < n; i += 3) {
    const std::uint32_t b = std::uint32_t(p[i]) << 16 | (i + 1 < n ? std::uint32_t(p[i + 1]) << 8 : 0) |
                            (i + 2 < n ? std::uint32_t(p[i + 2]) : 0);
    o += abc[(b >> 18) & 63];
    o += abc[(b >> 12) & 63];
    o += i + 1 < n ? abc[(b >> 6) & 63] : '=';
    o += i + 2 < n ? abc[b & 63] : '=';
  }
  return o;
}

// ---- Reading the output directory.

// The bytes of `s` with every sequence that is not UTF-8 (stray, overlong,
// surrogate, beyond U+10FFFF) replaced by U+FFFD. Line breaks stay put.
std::string valid_utf8(std::string_view s) {
  static constexpr std::uint32_t kMin[5] = {0, 0, 0x80, 0x800, 0x10000};
  std::string o;
  o.reserve(s.size());
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    const std::size_t len = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 0;
    bool ok = len > 0 && i + len <= s.size();
    std::uint32_t cp = len == 1 ? c : len == 2 ? (c & 0x1f) : len == 3 ? (c & 0x0f) : (c & 0x07);
    for (std::size_t j = 1; ok && j < len; ++j) {
      const auto d = static_cast<unsigned char>(s[i + j]);
      ok = (d & 0xc0) == 0x80;
      cp = (cp << 6) | (d & 0x3f);
    }
    if (ok && len > 1) ok = cp >= kMin[len] && cp <= 0x10ffff && (cp < 0xd800 || cp > 0xdfff);
    if (!ok) {
      o += "\xef\xbf\xbd";
      ++i;
      continue;
    }
    o.append(s.substr(i, len));
    i += len;
  }
  return o;
}

// The whole of a regular file; InputError(file) when it is missing or not readable.
std::string read_input_file(const fs::path& file) {
  std::error_code ec;
  const fs::file_status st = fs::status(file, ec);
  if (!fs::exists(st))
    throw InputError(file.string(), 0, "no such file (not an output directory of umbra run or umbra drive?)");
  if (!fs::is_regular_file(st)) throw InputError(file.string(), 0, "not a regular file");
  std::ifstream in(file, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  if (!in.good() && !in.eof()) throw InputError(file.string(), 0, "cannot read the file");
  return ss.str();
}

// One header field: plain, or quoted with "" for a quote (RFC 4180).
std::vector<std::string> header_fields(std::string_view line, const fs::path& file) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted && c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
      out.back() += '"';
      ++i;
    } else if (c == '"' && (quoted || out.back().empty())) {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  if (quoted) throw InputError(file.string(), 1, "a quoted column name is not closed");
  return out;
}

// The lines of `text`, each without its line end; InputError when the last
// one has none (a truncated file).
std::vector<std::string_view> csv_lines(std::string_view text, const fs::path& file) {
  std::vector<std::string_view> lines;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t nl = text.find('\n', pos);
    if (nl == std::string_view::npos)
      throw InputError(file.string(), static_cast<int>(lines.size()) + 1,
                       "the last line has no line end (a truncated file?)");
    std::string_view line = text.substr(pos, nl - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back(line);
    pos = nl + 1;
  }
  if (lines.empty()) throw InputError(file.string(), 1, "empty file: no header");
  return lines;
}

double csv_number(std::string_view field, const std::string& column, const fs::path& file, int line) {
  double v = 0;
  const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), v);
  if (field.empty() || ec != std::errc() || end != field.data() + field.size()) {
    const std::string shown(field.substr(0, 40));
    throw InputError(file.string(), line, "column '" + column + "' is not a number: '" + shown + "'");
  }
  return v;
}

// Steps increase by whole numbers; time_s (when there) does not decrease.
void check_order(const StepsTable& t, const fs::path& file) {
  const std::vector<double>* step = t.column("step");
  const std::vector<double>* time = t.column("time_s");
  for (std::size_t r = 0; r < t.rows(); ++r) {
    const int line = static_cast<int>(r) + 2;
    const double s = (*step)[r];
    if (!std::isfinite(s) || s != std::floor(s) || std::fabs(s) > 1e9)
      throw InputError(file.string(), line, "step is not a whole number");
    if (r > 0 && !(s > (*step)[r - 1]))
      throw InputError(file.string(), line, "steps must increase (this step follows a later or equal one)");
    if (time && (!std::isfinite((*time)[r]) || (r > 0 && (*time)[r] < (*time)[r - 1])))
      throw InputError(file.string(), line, "time_s must be a number that does not decrease");
  }
}

std::string lower_first(std::string s) {
  if (!s.empty()) s[0] = static_cast<char>(std::tolower(static_cast<unsigned char>(s[0])));
  return s;
}

}  // namespace

const std::vector<double>* StepsTable::column(std::string_view name) const {
  for (std::size_t c = 0; c < columns.size(); ++c)
    if (columns[c] == name) return c < values.size() ? &values[c] : nullptr;
  return nullptr;
}

StepsTable read_steps_csv(const fs::path& file) {
  const std::string text = read_input_file(file);
  const std::vector<std::string_view> lines = csv_lines(text, file);
  StepsTable t;
  t.columns = header_fields(lines[0], file);
  if (std::find(t.columns.begin(), t.columns.end(), "step") == t.columns.end())
    throw InputError(file.string(), 1, "the header has no 'step' column");
  if (lines.size() < 2) throw InputError(file.string(), 1, "no rows after the header");
  t.values.assign(t.columns.size(), {});
  for (std::size_t l = 1; l < lines.size(); ++l) {
    const int line = static_cast<int>(l) + 1;
    std::string_view rest = lines[l];
    std::size_t c = 0;
    for (bool more = true; more; ++c) {
      const std::size_t comma = rest.find(',');
      more = comma != std::string_view::npos;
      if (c < t.columns.size()) t.values[c].push_back(csv_number(rest.substr(0, comma), t.columns[c], file, line));
      if (more) rest.remove_prefix(comma + 1);
    }
    if (c != t.columns.size())
      throw InputError(file.string(), line,
                       std::to_string(c) + " fields, the header has " + std::to_string(t.columns.size()) +
                           (c < t.columns.size() ? " (a truncated line?)" : ""));
  }
  check_order(t, file);
  return t;
}

Json read_summary_json(const fs::path& file) {
  const std::string text = valid_utf8(read_input_file(file));
  Json j;
  try {
    j = Json::parse(text);
  } catch (const Json::parse_error& e) {
    const std::size_t at = std::min<std::size_t>(e.byte > 0 ? e.byte - 1 : 0, text.size());
    const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
    std::string what = e.what();  // "[json.exception.parse_error.101] parse error at line 2, column 3: syntax ..."
    const std::size_t col = what.find(", column ");
    const std::size_t colon = what.find(": ", col == std::string::npos ? 0 : col);
    if (colon != std::string::npos) what = lower_first(what.substr(colon + 2));
    throw InputError(file.string(), line, "not valid JSON: " + what);
  }
  if (!j.is_object()) throw InputError(file.string(), 1, "not a JSON object ({...})");
  return j;
}

double real_time_fps(const StepsTable& steps) {
  const std::vector<double>* t = steps.column("time_s");
  std::vector<double> dt;
  for (std::size_t r = 1; t && r < t->size(); ++r)
    if ((*t)[r] > (*t)[r - 1]) dt.push_back((*t)[r] - (*t)[r - 1]);
  if (dt.empty()) return 10;
  std::nth_element(dt.begin(), dt.begin() + static_cast<long>(dt.size() / 2), dt.end());
  return std::clamp(1.0 / dt[dt.size() / 2], 0.1, 120.0);
}

std::vector<StepFrame> list_step_frames(const fs::path& frames_dir) {
  std::vector<StepFrame> frames;
  std::error_code ec;
  if (!fs::is_directory(frames_dir, ec)) return frames;
  for (const fs::directory_entry& e : fs::directory_iterator(frames_dir, ec)) {
    const std::string name = e.path().filename().string();
    // step_ + 1 to 9 digits + .png
    if (name.size() < 10 || name.size() > 18 || name.rfind("step_", 0) != 0 || !name.ends_with(".png")) continue;
    const std::string digits = name.substr(5, name.size() - 9);
    if (!std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) continue;
    if (!e.is_regular_file(ec)) continue;
    frames.push_back({std::stoi(digits), e.path()});
  }
  std::sort(frames.begin(), frames.end(), [](const StepFrame& a, const StepFrame& b) {
    return a.step != b.step ? a.step < b.step : a.path.filename() < b.path.filename();
  });
  frames.erase(std::unique(frames.begin(), frames.end(),
                           [](const StepFrame& a, const StepFrame& b) {
                             return a.step == b.step;  // step_7.png beside step_0007.png: the first
                           }),
               frames.end());
  return frames;
}

std::string html_escape(std::string_view s) {
  std::string o;
  o.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      case '\'': o += "&#39;"; break;
      case '\0': o += "\xef\xbf\xbd"; break;
      default: o += c;
    }
  }
  return o;
}

std::string script_json(const Json& j) {
  const std::string text = j.dump(-1, ' ', false, Json::error_handler_t::replace);
  std::string o;
  o.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '<') {
      o += "\\u003c";
    } else if (c == '>') {
      o += "\\u003e";
    } else if (c == '&') {
      o += "\\u0026";
    } else if (c == '\xe2' && i + 2 < text.size() && text[i + 1] == '\x80' &&
               (text[i + 2] == '\xa8' || text[i + 2] == '\xa9')) {
      o += text[i + 2] == '\xa8' ? "\\u2028" : "\\u2029";  // line and paragraph separators
      i += 2;
    } else {
      o += c;
    }
  }
  return o;
}

std::string csp_hash_source(std::string_view text) {
  const std::array<unsigned char, 32> d = sha256(text);
  return "'sha256-" + base64(d.data(), d.size()) + "'";
}

namespace {

// The keys of summary.json that are the run's parameters (the rest are its results).
bool is_parameter(const std::string& key) {
  static const char* kKeys[] = {"scenario",       "variant",  "mode",         "profile",
                                "cadence_steps",  "tracking", "update_every", "resolution_m",
                                "sensor_range_m", "safety",   "rmax"};
  return std::any_of(std::begin(kKeys), std::end(kKeys), [&](const char* k) { return key == k; });
}

// A summary value as a person reads it: strings as they are, fractions to
// six significant digits, lists of scalars joined.
std::string display_value(const Json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_float()) {
    char b[32];
    std::snprintf(b, sizeof b, "%.6g", v.get<double>());
    return b;
  }
  if (v.is_array() && std::none_of(v.begin(), v.end(), [](const Json& e) { return e.is_structured(); })) {
    std::string s;
    for (const Json& e : v) s += (s.empty() ? "" : ", ") + display_value(e);
    return s.empty() ? "none" : s;
  }
  return v.dump(-1, ' ', false, Json::error_handler_t::replace);
}

// The rows of one table: every key of `summary` that is (or is not) a parameter.
std::string summary_rows(const Json& summary, bool parameters) {
  std::string rows;
  for (const auto& [key, value] : summary.items()) {
    if (is_parameter(key) != parameters) continue;
    rows += "<tr><th>" + html_escape(key) + "</th><td title=\"" +
            html_escape(value.dump(-1, ' ', false, Json::error_handler_t::replace)) + "\">" +
            html_escape(display_value(value)) + "</td></tr>\n";
  }
  return rows.empty() ? "<tr><td>none</td></tr>\n" : rows;
}

std::string string_or(const Json& summary, const char* key, const std::string& fallback) {
  const auto it = summary.find(key);
  return it != summary.end() && it->is_string() ? it->get<std::string>() : fallback;
}

// The JSON the page's script reads: columns, values per column, the frame of
// each row (relative to the page, or null), the summary.
Json page_data(const std::string& kind, const StepsTable& steps, const Json& summary, const fs::path& dir) {
  std::map<int, std::string> frame_of_step;
  for (const StepFrame& f : list_step_frames(dir / "frames"))
    frame_of_step.emplace(f.step, "frames/" + f.path.filename().string());  // step_NNNN.png: safe in a URL
  Json frames = Json::array();
  for (double s : *steps.column("step")) {
    const auto it = frame_of_step.find(static_cast<int>(s));
    frames.push_back(it == frame_of_step.end() ? Json(nullptr) : Json(it->second));
  }
  Json data = {{"kind", kind}, {"columns", steps.columns}, {"data", steps.values}};
  data["frames"] = std::move(frames);
  data["summary"] = summary;
  return data;
}

std::string page_head(const std::string& title) {
  const std::string csp = "default-src 'none'; img-src 'self' file: data:; script-src " +
                          csp_hash_source(assets::kErrorHookJs) + " " + csp_hash_source(assets::kReportJs) +
                          "; style-src " + csp_hash_source(assets::kReportCss) +
                          "; base-uri 'none'; form-action 'none'";
  std::string h =
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
      "<meta http-equiv=\"Content-Security-Policy\" content=\"" +
      html_escape(csp) + "\">\n<title>" + html_escape(title) + "</title>\n<style>";
  h += assets::kReportCss;
  return h + "</style>\n</head>\n";
}

std::string page_body(const std::string& kind, const Json& summary, const Json& data) {
  std::string b = "<body>\n<header><h1>umbra " + kind + " report</h1><p class=\"scenario\">" +
                  html_escape(string_or(summary, "scenario", "(no scenario in summary.json)")) +
                  "</p></header>\n<pre id=\"errors\" hidden></pre>\n<script>";
  b += assets::kErrorHookJs;
  b += "</script>\n<main>\n<section id=\"viewer\" class=\"card\">\n"
       "<figure><img id=\"frame\" alt=\"\" hidden><figcaption id=\"frame-note\"></figcaption></figure>\n"
       "<div class=\"controls\"><button id=\"prev\" type=\"button\" title=\"previous step (left arrow)\">&#9664;"
       "</button><input id=\"slider\" type=\"range\" min=\"0\" max=\"0\" value=\"0\" step=\"1\" "
       "aria-label=\"step\"><button id=\"next\" type=\"button\" title=\"next step (right arrow)\">&#9654;</button>"
       "<button id=\"play\" type=\"button\">&#9654; play</button></div>\n<output id=\"step-label\"></output>\n"
       "<p class=\"hint\">&larr; &rarr; a step, PgUp/PgDn ten, Home/End, space plays; click or drag on a curve "
       "to go there. Link to a step: report.html#step=N.</p>\n</section>\n<section id=\"charts\"></section>\n"
       "<section id=\"tables\">\n<div class=\"card\"><h2>Parameters</h2><table>\n" +
       summary_rows(summary, true) + "</table></div>\n<div class=\"card\"><h2>Summary</h2><table>\n" +
       summary_rows(summary, false) +
       "</table></div>\n<div class=\"card\"><h2>Values at the step</h2><table id=\"step-table\"></table></div>\n"
       "</section>\n</main>\n<noscript><p>The slider and the curves need JavaScript; the tables above are "
       "complete without it.</p></noscript>\n<script type=\"application/json\" id=\"umbra-data\">" +
       script_json(data) + "</script>\n<script>";
  b += assets::kReportJs;
  return b + "</script>\n</body>\n</html>\n";
}

}  // namespace

void write_html_report(const fs::path& dir) {
  const StepsTable steps = read_steps_csv(dir / "steps.csv");
  const Json summary = read_summary_json(dir / "summary.json");
  const std::string kind = summary.contains("mode") || steps.column("candidates") ? "drive" : "run";
  const std::string scenario = string_or(summary, "scenario", "");
  const std::string title =
      "umbra " + kind + " report" + (scenario.empty() ? "" : ": " + fs::path(scenario).filename().string());
  OutputFile file(dir / "report.html");
  file.stream() << page_head(title) << page_body(kind, summary, page_data(kind, steps, summary, dir));
  file.commit();
}

}  // namespace umbra::cli
