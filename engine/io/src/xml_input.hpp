// What the XML readers (CommonRoad, Lanelet2) share: a bounded file read, a
// parse that cannot grow, and byte offsets as line numbers. Internal to
// engine/io.
#pragma once

#include <algorithm>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include <pugixml.hpp>

namespace umbra::io_detail {

// Maps byte offsets of the parsed buffer to 1-based line numbers.
class LineIndex {
 public:
  explicit LineIndex(std::string_view text) {
    starts_.push_back(0);
    for (std::size_t i = 0; i < text.size(); ++i)
      if (text[i] == '\n') starts_.push_back(i + 1);
  }
  int line_of(std::ptrdiff_t offset) const {
    if (offset < 0) return 0;
    auto it = std::upper_bound(starts_.begin(), starts_.end(), static_cast<std::size_t>(offset));
    return static_cast<int>(it - starts_.begin());
  }

 private:
  std::vector<std::size_t> starts_;
};

// The whole of a regular file, at most max_bytes. Throws InputError (not a
// regular file, cannot open, read error, too large).
std::string read_file_bounded(const std::string& path, std::size_t max_bytes);

// Throws InputError when xml is beyond max_bytes (before any index of it is built).
void check_xml_size(std::string_view xml, const std::string& name, std::size_t max_bytes);

// Parses xml into doc without entity declarations or processing instructions
// (nothing in the file can make the parse grow). Throws InputError "NAME:LINE:
// malformed XML: ..." and for a file beyond max_bytes or an empty one.
void parse_xml_bounded(std::string_view xml, const std::string& name, std::size_t max_bytes, const LineIndex& lines,
                       pugi::xml_document& doc);

// The name of the first element (after the XML declaration, comments and a
// DOCTYPE), or "" when there is none. Does not parse the document.
std::string root_element_name(std::string_view xml);

}  // namespace umbra::io_detail
