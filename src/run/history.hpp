// The history of a run (history.csv, docs/OUTPUTS.md): one row every output.history_every steps
// and one for the final state. The columns are declared once, in history_columns(): each has
// its name (with its unit, as history.csv heads it), its unit, how it is written, and how its
// value is read from the state of the row. The CSV writer and the APIs (Run::history(), the
// Python module) all read that table.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "engine/simulation.hpp"
#include "io/checkpoint.hpp"
#include "loading/lab_test.hpp"

namespace satdem {

/// The state one history row is taken from: the wall measures and the observation of one
/// instant, its step, time and the test's phase.
struct HistoryRow {
  std::int64_t step = 0;
  double time = 0;
  const std::string* phase = nullptr;
  const Measures* m = nullptr;
  const Observation* o = nullptr;
};

/// How a column is stored and written: an integer, a real with 9 or 6 significant digits, text.
enum class ColumnFormat { Integer, Real9, Real6, Text };

struct HistoryColumn {
  std::string_view name;  ///< as in history.csv's header, unit included ("stress_x_MPa")
  std::string_view unit;  ///< "1" for a dimensionless quantity, "" for a count or text
  ColumnFormat format;
  double (*number)(const HistoryRow&);     ///< the value (not Text); an integer is exact below 2^53
  std::string (*text)(const HistoryRow&);  ///< the value (Text only)
};

/// Every column of history.csv, in order.
const std::vector<HistoryColumn>& history_columns();

/// The index of the column named `name` in history_columns(); npos if none.
std::size_t history_column_index(std::string_view name);

class History {
 public:
  History();
  /// Appends one row: its values and its CSV line.
  void append(const HistoryRow& row);
  std::size_t rows() const { return rows_; }
  /// A numeric column's values (empty for a Text column).
  const std::vector<double>& numbers(std::size_t column) const { return numbers_[column]; }
  /// A Text column's values (empty for a numeric one).
  const std::vector<std::string>& texts(std::size_t column) const { return texts_[column]; }
  /// The numbers of the column named `name`; throws std::out_of_range if there is none.
  const std::vector<double>& numbers(std::string_view name) const;
  /// The texts of the Text column named `name` ("phase"); throws std::out_of_range if none.
  const std::vector<std::string>& texts(std::string_view name) const;
  /// history.csv: its header and every row.
  const std::string& csv() const { return csv_; }

  /// Reads a history.csv back through history_columns(): the header must name this version's
  /// columns in order, each cell is read by its column's format. A last line without its newline
  /// (a file cut while a run was killed) is left out. Throws InputError naming `source`, the line
  /// and the column for anything else. The rows read give the same CSV text again.
  static History parse_csv(std::string_view content, const std::string& source);
  /// parse_csv() of a file; throws InputError if it cannot be read.
  static History read_csv(const std::filesystem::path& path);

  /// Checkpoint section part: the column names and values (the CSV text is derived again).
  void put(io::ByteWriter& w) const;
  static History get(io::ByteReader& r);

 private:
  void append_csv_line(std::size_t row);
  std::size_t rows_ = 0;
  std::vector<std::vector<double>> numbers_;
  std::vector<std::vector<std::string>> texts_;
  std::string csv_;
};

}  // namespace satdem
