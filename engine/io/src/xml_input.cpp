// The XML readers' shared file handling (xml_input.hpp).
#include "xml_input.hpp"

#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "umbra/error.hpp"

namespace umbra::io_detail {

std::string read_file_bounded(const std::string& path, std::size_t max_bytes) {
  // Only regular files: a FIFO would block in open() until a writer comes,
  // and a directory or device has no meaningful size.
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (!ec && std::filesystem::exists(st) && !std::filesystem::is_regular_file(st))
    throw InputError(path, 0, "not a regular file");
  const std::string too_big = "file is more than " + std::to_string(max_bytes) + " bytes, beyond the limit";
  // A file already beyond the limit is refused without reading it (the loop
  // below still bounds one that grows while it is read).
  if (const auto size = std::filesystem::file_size(path, ec); !ec && size > max_bytes)
    throw InputError(path, 0, too_big);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, std::string("cannot open file: ") + std::strerror(errno));
  // Read to the end instead of trusting the size from one moment: a file that
  // grows or shrinks while it is read is parsed as what was read (a shortened
  // file then fails as malformed XML), and never past the size limit.
  std::string buf;
  char chunk[1 << 16];
  while (in.read(chunk, sizeof chunk) || in.gcount() > 0) {
    buf.append(chunk, static_cast<std::size_t>(in.gcount()));
    if (buf.size() > max_bytes) throw InputError(path, 0, too_big);
  }
  if (in.bad()) throw InputError(path, 0, "read error");
  return buf;
}

void check_xml_size(std::string_view xml, const std::string& name, std::size_t max_bytes) {
  if (xml.size() > max_bytes)
    throw InputError(
        name, 0, "file is " + std::to_string(xml.size()) + " bytes, beyond the limit of " + std::to_string(max_bytes));
}

void parse_xml_bounded(std::string_view xml, const std::string& name, std::size_t max_bytes, const LineIndex& lines,
                       pugi::xml_document& doc) {
  check_xml_size(xml, name, max_bytes);
  // Entity declarations are how a file makes a parser's memory explode
  // ("billion laughs"); neither format needs them.
  if (auto pos = xml.find("<!ENTITY"); pos != std::string_view::npos)
    throw InputError(name, lines.line_of(static_cast<std::ptrdiff_t>(pos)),
                     "malformed XML: DOCTYPE entity declarations are not supported");
  // No DOCTYPE entity expansion (pugixml never expands custom entities), no
  // processing instructions: nothing in the file can make the parse grow.
  pugi::xml_parse_result res =
      doc.load_buffer(xml.data(), xml.size(), pugi::parse_default & ~pugi::parse_pi, pugi::encoding_auto);
  if (!res) throw InputError(name, lines.line_of(res.offset), std::string("malformed XML: ") + res.description());
  if (xml.find_first_not_of(" \t\r\n") == std::string_view::npos)
    throw InputError(name, 0, "malformed XML: empty file");
}

std::string root_element_name(std::string_view xml) {
  std::size_t i = 0;
  while (true) {
    i = xml.find('<', i);
    if (i == std::string_view::npos || i + 1 >= xml.size()) return "";
    const std::string_view rest = xml.substr(i);
    std::string_view close = ">";
    if (rest.starts_with("<?")) close = "?>";
    else if (rest.starts_with("<!--")) close = "-->";
    else if (rest.starts_with("<!")) close = ">";
    else {
      std::size_t e = i + 1;
      while (e < xml.size() && (std::isalnum(static_cast<unsigned char>(xml[e])) || xml[e] == '_' || xml[e] == ':' ||
                                xml[e] == '-' || xml[e] == '.'))
        ++e;
      return std::string(xml.substr(i + 1, e - i - 1));
    }
    const std::size_t end = xml.find(close, i + 2);
    if (end == std::string_view::npos) return "";
    i = end + close.size();
  }
}

}  // namespace umbra::io_detail
