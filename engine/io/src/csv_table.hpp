// A CSV file read row by row by column name (io component, internal): the
// first line is a header; columns may come in any order and more may be
// present; empty lines are skipped. Every error is an InputError naming the
// file and line. Fields hold no commas (no quoting): umbra's CSV inputs are
// numbers, names and ';'-separated point lists.
#pragma once

#include <cstddef>
#include <fstream>
#include <istream>
#include <map>
#include <string>
#include <vector>

namespace umbra::csv {

class Table {
 public:
  // Reads the header. `what` names the file kind in messages ("ego CSV").
  // Throws InputError for an empty file or a missing required column.
  Table(std::istream& in, std::string name, std::string what, const std::vector<const char*>& required,
        std::size_t max_rows);
  // Advances to the next non-empty row; false at the end. Throws InputError
  // beyond max_rows rows or on a read error.
  bool next();
  bool has(const std::string& col) const { return col_.count(col) != 0; }
  // The field of `col` in the current row: "" when the column is optional
  // and absent or the row ends before it. Throws InputError when a required
  // field is missing.
  const std::string& text(const std::string& col) const;
  // The field as a finite number. Throws InputError naming the column.
  double number(const std::string& col) const;
  // A whole number in [lo, hi].
  long long whole(const std::string& col, long long lo, long long hi) const;
  int line() const { return line_; }
  const std::string& name() const { return name_; }
  std::size_t rows() const { return rows_; }

 private:
  std::istream& in_;
  std::string name_, what_;
  std::map<std::string, std::size_t> col_;
  std::vector<std::string> required_;
  std::vector<std::string> fields_;
  std::size_t max_rows_, rows_ = 0;
  int line_ = 1;
};

// Opens a regular file for reading; `what` names the file kind in messages.
// Throws InputError when it cannot be opened or is no regular file (a FIFO
// would block in open() until a writer comes).
std::ifstream open_input(const std::string& path, const std::string& what);

// Splits at `sep`, trimming spaces and a trailing '\r' from each field.
std::vector<std::string> split(const std::string& s, char sep);

}  // namespace umbra::csv
