// The one reader of the CSV files satdem writes (history.csv): a header line, then rows of
// comma-separated cells without quoting. Used by the calibration (it reads back its own runs) and
// by the tests; rows shorter than the header (a file cut by a crash) are skipped.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace satdem::io {

struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;

  /// Position of a column, or header.size() if there is none of that name.
  std::size_t index(std::string_view name) const;
  /// A column as numbers; empty if absent. Throws InputError on a cell that is not a number.
  std::vector<double> column(std::string_view name) const;
  /// A column as text; empty if absent.
  std::vector<std::string> text(std::string_view name) const;
};

CsvTable parse_csv(std::string_view content);
/// Throws InputError (read_regular_file) if the file cannot be read.
CsvTable read_csv(const std::filesystem::path& path);

}  // namespace satdem::io
