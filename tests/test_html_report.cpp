// umbra report's C++ side (samples/umbra/html_report.cpp): the CSP hashes,
// escaping for HTML and for JSON inside <script>, reading steps.csv and
// summary.json (defects named by line), frames with gaps. The page itself in
// a browser: tests/cli_report.sh.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "html_report.hpp"
#include "umbra/error.hpp"

namespace umbra::cli {
namespace {

namespace fs = std::filesystem;

struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() /
           ("umbra_html_report_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  fs::path write(const std::string& name, const std::string& text) const {
    std::ofstream(path / name, std::ios::binary) << text;
    return path / name;
  }
};

// The InputError's line, or -1 when `read` does not throw one.
template <class Read>
int error_line(Read&& read, std::string* what = nullptr) {
  try {
    read();
  } catch (const InputError& e) {
    if (what) *what = e.what();
    return e.line();
  }
  return -1;
}

TEST(HtmlReport, CspHashIsSha256InBase64) {
  // Python's hashlib: base64(sha256(m)); lengths around the padding's 55/56/64.
  EXPECT_EQ(csp_hash_source(""), "'sha256-47DEQpj8HBSa+/TImW+5JCeuQeRkm5NMpJWZG3hSuFU='");
  EXPECT_EQ(csp_hash_source("abc"), "'sha256-ungWv48Bz+pBQUDeXa4iI7ADYaOWF3qctBD/YfIAFa0='");
  EXPECT_EQ(csp_hash_source(std::string(55, 'a')), "'sha256-n0OQ+NMMLdkuyfCVtl4rmumwqSWlJY4kHJ8ekQ9zQxg='");
  EXPECT_EQ(csp_hash_source(std::string(56, 'a')), "'sha256-s1Q5pKxvCUi21vnjxq8PX1kM4g8b3nCQ73lwaG7Gc4o='");
  EXPECT_EQ(csp_hash_source(std::string(63, 'a')), "'sha256-fT50oF19sVvOStnsBljqmOPwbu7PFrTG//LaRX3cLzQ='");
  EXPECT_EQ(csp_hash_source(std::string(64, 'a')), "'sha256-/+BU/nrgy23GXDr5th1SCfQ5hR20PQulmXM33xVGaOs='");
  EXPECT_EQ(csp_hash_source(std::string(119, 'a')), "'sha256-MeulHDE6XAgiat8Y1KNZz9/Y0ugWsT9K+VL36mWE3Ps='");
  EXPECT_EQ(csp_hash_source(std::string(1000, 'a')), "'sha256-Qe3s5C1j6Nm/UVqbppMuHCDLyfWl0TRkWttdsblzfqM='");
}

TEST(HtmlReport, HtmlEscapeCoversTextAndAttributes) {
  EXPECT_EQ(html_escape("\"><img src=x onerror='alert(1)'>&amp;"),
            "&quot;&gt;&lt;img src=x onerror=&#39;alert(1)&#39;&gt;&amp;amp;");
  EXPECT_EQ(html_escape("plain text, ü"), "plain text, ü");
}

TEST(HtmlReport, ScriptJsonCannotCloseItsElement) {
  nlohmann::ordered_json j = {{"</script><script>alert(1)</script>", "<!-- a\u2028b\u2029c & ]]>"},
                              {"bad", std::string("\xff\xfe", 2)}};
  const std::string s = script_json(j);
  for (const char* c : {"<", ">", "&", "\u2028", "\u2029", "\xff"}) EXPECT_EQ(s.find(c), std::string::npos) << c;
  EXPECT_NE(s.find("\\u003c/script\\u003e"), std::string::npos);
  EXPECT_NE(s.find("\\u2028"), std::string::npos);
  // Still the same JSON (bytes that were not UTF-8 as U+FFFD).
  const auto back = nlohmann::ordered_json::parse(s);
  EXPECT_EQ(back.begin().key(), "</script><script>alert(1)</script>");
  EXPECT_EQ(back["</script><script>alert(1)</script>"], "<!-- a\u2028b\u2029c & ]]>");
  EXPECT_EQ(back["bad"], "\ufffd\ufffd");
}

TEST(HtmlReport, ReadsStepsCsv) {
  TempDir d;
  const StepsTable t =
      read_steps_csv(d.write("steps.csv", "step,time_s,\"a,\"\"b\"\"\",x\n0,0.0,1,nan\n3,0.3,2,inf\n"));
  ASSERT_EQ(t.columns, (std::vector<std::string>{"step", "time_s", "a,\"b\"", "x"}));
  ASSERT_EQ(t.rows(), 2u);
  EXPECT_EQ((*t.column("step"))[1], 3);
  EXPECT_TRUE(std::isnan((*t.column("x"))[0]));
  EXPECT_TRUE(std::isinf((*t.column("x"))[1]));
  EXPECT_EQ(t.column("nope"), nullptr);
  EXPECT_NEAR(real_time_fps(t), 1 / 0.3, 1e-9);
}

TEST(HtmlReport, StepsCsvDefectsNameTheirLine) {
  TempDir d;
  std::string what;
  const std::string h = "step,time_s,v\n";
  EXPECT_EQ(error_line([&] { read_steps_csv(d.path / "missing.csv"); }, &what), 0);
  EXPECT_NE(what.find("no such file"), std::string::npos);
  EXPECT_EQ(error_line([&] { read_steps_csv(d.write("s.csv", "")); }), 1);
  EXPECT_EQ(error_line([&] { read_steps_csv(d.write("s.csv", h)); }, &what), 1);
  EXPECT_NE(what.find("no rows"), std::string::npos);
  EXPECT_EQ(error_line([&] { read_steps_csv(d.write("s.csv", "time_s,v\n0,1\n")); }), 1);
  EXPECT_EQ(error_line([&] { read_steps_csv(d.write("s.csv", h + "0,0,1\n1,0.1,2")); }, &what), 3);
  EXPECT_NE(what.find("no line end"), std::string::npos);
  EXPECT_EQ(error_line([&] { read_steps_csv(d.write("s.csv", h + "0,0,1\n1,0.1\n")); }, &what), 3);
  EXPECT_NE(what.find("2 fields, the header has 3"), std::string::npos);
  EXPECT_EQ(error_line([&] { read_steps_csv(d.write("s.csv", h + "0,0,1,4\n")); }), 2);
  EXPECT_EQ(error_line([&] { read_steps_csv(d.write("s.csv", h + "0,0,1\n1,0.1,x2\n")); }, &what), 3);
  EXPECT_NE(what.find("column 'v' is not a number: 'x2'"), std::string::npos);
  EXPECT_EQ(error_line([&] { read_steps_csv(d.write("s.csv", h + "0,0,1\n1,0.1,\n")); }), 3);
  EXPECT_EQ(error_line([&] { read_steps_csv(d.write("s.csv", h + "1,0,1\n1,0.1,2\n")); }), 3);
  EXPECT_EQ(error_line([&] { read_steps_csv(d.write("s.csv", h + "0.5,0,1\n")); }), 2);
  EXPECT_EQ(error_line([&] { read_steps_csv(d.write("s.csv", h + "0,0.2,1\n1,0.1,2\n")); }), 3);
  EXPECT_EQ(error_line([&] { read_steps_csv(d.write("s.csv", "\"step,v\n")); }), 1);
}

TEST(HtmlReport, ReadsSummaryJson) {
  TempDir d;
  const auto j = read_summary_json(d.write("summary.json", "{\"z\": 1, \"a\": \"x\xff\"}\n"));
  EXPECT_EQ(j.begin().key(), "z");  // the file's order
  EXPECT_EQ(j["a"], "x\ufffd");
  std::string what;
  EXPECT_EQ(error_line([&] { read_summary_json(d.write("s.json", "{\n  \"a\": 1,\n  \"b\": \n")); }, &what), 4);
  EXPECT_NE(what.find("not valid JSON"), std::string::npos);
  EXPECT_EQ(error_line([&] { read_summary_json(d.write("s.json", "{\n  \"a\": 1,\n  \"b\" 2\n}\n")); }), 3);
  EXPECT_EQ(error_line([&] { read_summary_json(d.write("s.json", "")); }), 1);
  EXPECT_EQ(error_line([&] { read_summary_json(d.write("s.json", "[1]")); }, &what), 1);
  EXPECT_NE(what.find("not a JSON object"), std::string::npos);
  EXPECT_EQ(error_line([&] { read_summary_json(d.path / "none.json"); }), 0);
}

TEST(HtmlReport, FramesInStepOrderWithGaps) {
  TempDir d;
  fs::create_directories(d.path / "frames");
  for (const char* n : {"step_0010.png", "step_0002.png", "step_0100.png", "step_0003.png.tmp", "other.png",
                        "step_x.png", "<img src=x>.png"})
    d.write(std::string("frames/") + n, "");
  const std::vector<StepFrame> f = list_step_frames(d.path / "frames");
  ASSERT_EQ(f.size(), 3u);
  EXPECT_EQ(f[0].step, 2);
  EXPECT_EQ(f[1].step, 10);
  EXPECT_EQ(f[2].step, 100);
  EXPECT_TRUE(list_step_frames(d.path / "none").empty());
}

TEST(HtmlReport, WritesOnePageWithTheStringsAsText) {
  TempDir d;
  d.write("steps.csv", "step,time_s,occluded_area_m2\n0,0,1\n1,0.1,2\n");
  d.write("summary.json", "{\"scenario\": \"<script>alert(1)</script>\", \"author\": \"\\\"><img src=x>\"}");
  fs::create_directories(d.path / "frames");
  d.write("frames/step_0001.png", "");
  write_html_report(d.path);
  std::ifstream in(d.path / "report.html");
  const std::string page((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(page.find("<script>alert"), std::string::npos);
  EXPECT_EQ(page.find("<img src=x"), std::string::npos);
  EXPECT_NE(page.find("&lt;script&gt;alert(1)&lt;/script&gt;"), std::string::npos);
  EXPECT_NE(page.find("&quot;&gt;&lt;img src=x&gt;"), std::string::npos);
  EXPECT_NE(page.find("\"frames\":[null,\"frames/step_0001.png\"]"), std::string::npos);
  EXPECT_NE(page.find("Content-Security-Policy"), std::string::npos);
  std::size_t urls = 0;  // the SVG namespace only: nothing loads from the network
  for (std::size_t at = page.find("://"); at != std::string::npos; at = page.find("://", at + 1)) ++urls;
  EXPECT_EQ(urls, 1u);
  EXPECT_NE(page.find("http://www.w3.org/2000/svg"), std::string::npos);
}

}  // namespace
}  // namespace umbra::cli
