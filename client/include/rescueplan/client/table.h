// A small text table for the client's reports: aligned columns for people (numbers right-aligned,
// text left-aligned) and CSV for tools (RFC 4180 quoting).
//
// Thread-safety: a value; not shared between threads.
#pragma once

#include <string>
#include <vector>

namespace rescueplan::client {

class Table {
 public:
  explicit Table(std::vector<std::string> headers) : headers_(std::move(headers)) {}
  // Adds a row; shorter rows are padded with empty cells.
  void AddRow(std::vector<std::string> cells);
  std::size_t rows() const { return rows_.size(); }

  // Columns separated by two spaces, a dashed rule under the header, every line ending in '\n'.
  std::string ToText() const;
  // Header line then rows, comma-separated, quoted where needed.
  std::string ToCsv() const;

 private:
  std::vector<std::string> headers_;
  std::vector<std::vector<std::string>> rows_;
};

}  // namespace rescueplan::client
