#include "io/csv.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>

#include "core/error.hpp"
#include "io/atomic_file.hpp"

namespace satdem::io {

namespace {

std::vector<std::string> split(std::string_view line) {
  std::vector<std::string> cells;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    cells.emplace_back(line.substr(
        start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
    if (comma == std::string_view::npos) return cells;
    start = comma + 1;
  }
}

}  // namespace

std::size_t CsvTable::index(std::string_view name) const {
  return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
}

std::vector<double> CsvTable::column(std::string_view name) const {
  std::vector<double> out;
  const std::size_t c = index(name);
  if (c >= header.size()) return out;
  out.reserve(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const std::string& cell = rows[i][c];
    double v = 0;
    const auto [end, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), v);
    if (ec != std::errc() || end != cell.data() + cell.size())
      throw InputError(
          fmt::format("CSV row {}, column '{}': '{}' is not a number", i + 2, name, cell));
    out.push_back(v);
  }
  return out;
}

std::vector<std::string> CsvTable::text(std::string_view name) const {
  std::vector<std::string> out;
  const std::size_t c = index(name);
  if (c >= header.size()) return out;
  for (const auto& r : rows) out.push_back(r[c]);
  return out;
}

CsvTable parse_csv(std::string_view content) {
  CsvTable t;
  bool first = true;
  while (!content.empty()) {
    const std::size_t nl = content.find('\n');
    std::string_view line = content.substr(0, nl);
    content = nl == std::string_view::npos ? std::string_view{} : content.substr(nl + 1);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.empty()) continue;
    if (first) {
      t.header = split(line);
      first = false;
    } else if (auto cells = split(line); cells.size() >= t.header.size()) {
      t.rows.push_back(std::move(cells));
    }
  }
  return t;
}

CsvTable read_csv(const std::filesystem::path& path) {
  return parse_csv(read_regular_file(path, "CSV file"));
}

}  // namespace satdem::io
