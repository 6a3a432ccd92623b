// Small Markdown helpers for the experiment reports: fixed-precision numbers (locale
// independent, so reports are the same everywhere) and pipe tables with aligned columns.
//
// Thread-safety: values and pure functions.
#pragma once

#include <string>
#include <vector>

namespace rescueplan::client::experiment {

// `value` with `digits` decimals ("-" for NaN, "inf" for infinities).
std::string Fixed(double value, int digits);
// A fraction as "a/n (p %)" with one decimal.
std::string CountShare(long a, long n);

class MarkdownTable {
 public:
  explicit MarkdownTable(std::vector<std::string> header) : header_(std::move(header)) {}
  void AddRow(std::vector<std::string> row) { rows_.push_back(std::move(row)); }
  // Header, separator (first column left-aligned, the others right-aligned) and rows, padded so
  // the columns line up in a plain-text view too. Ends with '\n'.
  std::string Render() const;

 private:
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> rows_;
};

}  // namespace rescueplan::client::experiment
