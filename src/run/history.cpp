#include "run/history.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <stdexcept>

#include "core/error.hpp"
#include "io/atomic_file.hpp"

namespace satdem {

namespace {

using F = ColumnFormat;
/// Integers a double holds exactly (the integer columns are stored as doubles).
constexpr double kMaxExactInteger = 9007199254740992.0;  // 2^53
constexpr double MPa = 1e-6;

HistoryColumn real9(std::string_view name, std::string_view unit,
                    double (*get)(const HistoryRow&)) {
  return {name, unit, F::Real9, get, nullptr};
}
HistoryColumn real6(std::string_view name, std::string_view unit,
                    double (*get)(const HistoryRow&)) {
  return {name, unit, F::Real6, get, nullptr};
}
HistoryColumn integer(std::string_view name, double (*get)(const HistoryRow&)) {
  return {name, "", F::Integer, get, nullptr};
}

}  // namespace

const std::vector<HistoryColumn>& history_columns() {
  // compression positive: the wall stresses are, the Love-Weber tensor (tension positive) is
  // negated
  static const std::vector<HistoryColumn> columns = {
      integer("step", [](const HistoryRow& r) { return double(r.step); }),
      real9("time_s", "s", [](const HistoryRow& r) { return r.time; }),
      {"phase", "", F::Text, nullptr, [](const HistoryRow& r) { return *r.phase; }},
      real9("axial_strain", "1", [](const HistoryRow& r) { return r.m->axial_strain; }),
      real9("deviatoric_axial_strain", "1",
            [](const HistoryRow& r) { return r.m->deviatoric_axial_strain; }),
      real9("strain_x", "1", [](const HistoryRow& r) { return r.m->strain[0]; }),
      real9("strain_y", "1", [](const HistoryRow& r) { return r.m->strain[1]; }),
      real9("strain_z", "1", [](const HistoryRow& r) { return r.m->strain[2]; }),
      real9("volumetric_strain", "1", [](const HistoryRow& r) { return r.m->volumetric_strain; }),
      real9("stress_x_MPa", "MPa", [](const HistoryRow& r) { return MPa * r.m->stress[0]; }),
      real9("stress_y_MPa", "MPa", [](const HistoryRow& r) { return MPa * r.m->stress[1]; }),
      real9("stress_z_MPa", "MPa", [](const HistoryRow& r) { return MPa * r.m->stress[2]; }),
      real9("mean_stress_MPa", "MPa", [](const HistoryRow& r) { return MPa * r.m->mean_stress; }),
      real9("deviatoric_stress_MPa", "MPa",
            [](const HistoryRow& r) { return MPa * r.m->deviatoric_stress; }),
      real9("lw_stress_xx_MPa", "MPa",
            [](const HistoryRow& r) { return -MPa * r.o->stress(0, 0); }),
      real9("lw_stress_yy_MPa", "MPa",
            [](const HistoryRow& r) { return -MPa * r.o->stress(1, 1); }),
      real9("lw_stress_zz_MPa", "MPa",
            [](const HistoryRow& r) { return -MPa * r.o->stress(2, 2); }),
      real6("kinetic_energy_J", "J", [](const HistoryRow& r) { return r.o->kinetic_energy; }),
      real6("unbalanced_force_ratio", "1",
            [](const HistoryRow& r) { return r.o->unbalanced_force; }),
      integer("intact_links", [](const HistoryRow& r) { return double(r.o->intact_links); }),
      integer("broken_links", [](const HistoryRow& r) { return double(r.o->broken_links); }),
      integer("contacts", [](const HistoryRow& r) { return double(r.o->active_contacts); }),
      integer("links_at_cap", [](const HistoryRow& r) { return double(r.o->links_at_cap); }),
  };
  return columns;
}

std::size_t history_column_index(std::string_view name) {
  const auto& columns = history_columns();
  for (std::size_t c = 0; c < columns.size(); ++c)
    if (columns[c].name == name) return c;
  return std::string_view::npos;
}

History::History() : numbers_(history_columns().size()), texts_(history_columns().size()) {
  const auto& columns = history_columns();
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (c > 0) csv_ += ',';
    csv_ += columns[c].name;
  }
  csv_ += '\n';
}

void History::append(const HistoryRow& row) {
  const auto& columns = history_columns();
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (columns[c].format == F::Text)
      texts_[c].push_back(columns[c].text(row));
    else
      numbers_[c].push_back(columns[c].number(row));
  }
  append_csv_line(rows_++);
}

void History::append_csv_line(std::size_t row) {
  const auto& columns = history_columns();
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (c > 0) csv_ += ',';
    switch (columns[c].format) {
      case F::Integer:
        fmt::format_to(std::back_inserter(csv_), "{}", static_cast<long long>(numbers_[c][row]));
        break;
      case F::Real9:
        fmt::format_to(std::back_inserter(csv_), "{:.9g}", numbers_[c][row]);
        break;
      case F::Real6:
        fmt::format_to(std::back_inserter(csv_), "{:.6g}", numbers_[c][row]);
        break;
      case F::Text:
        csv_ += texts_[c][row];
        break;
    }
  }
  csv_ += '\n';
}

const std::vector<double>& History::numbers(std::string_view name) const {
  const std::size_t c = history_column_index(name);
  if (c == std::string_view::npos || history_columns()[c].format == F::Text)
    throw std::out_of_range(fmt::format("history: no numeric column '{}'", name));
  return numbers_[c];
}

const std::vector<std::string>& History::texts(std::string_view name) const {
  const std::size_t c = history_column_index(name);
  if (c == std::string_view::npos || history_columns()[c].format != F::Text)
    throw std::out_of_range(fmt::format("history: no text column '{}'", name));
  return texts_[c];
}

History History::parse_csv(std::string_view content, const std::string& source) {
  const auto& columns = history_columns();
  History h;
  std::size_t line_no = 0, pos = 0;
  auto next_cells = [&](std::vector<std::string_view>& cells) {
    const std::size_t end = content.find('\n', pos);
    if (end == std::string_view::npos) return false;  // none left, or a cut last line
    std::string_view line = content.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);  // a copy with CRLF ends
    cells.clear();
    for (std::size_t start = 0;;) {
      const std::size_t comma = line.find(',', start);
      cells.push_back(line.substr(start, comma == std::string_view::npos ? comma : comma - start));
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    return true;
  };
  std::vector<std::string_view> cells;
  if (!next_cells(cells))
    throw InputError(fmt::format("{}: no header line (an empty or cut history)", source));
  for (std::size_t c = 0; c < std::max(cells.size(), columns.size()); ++c) {
    const std::string_view want = c < columns.size() ? columns[c].name : "(none)";
    const std::string_view got = c < cells.size() ? cells[c] : "(none)";
    if (want != got)
      throw InputError(fmt::format(
          "{}: column {} of the header is '{}', this version writes '{}' (a history of another "
          "version of satdem, or not a history.csv)",
          source, c + 1, got, want));
  }
  while (next_cells(cells)) {
    if (cells.size() == 1 && cells[0].empty()) continue;  // a blank line
    if (cells.size() != columns.size())
      throw InputError(fmt::format("{}: line {} has {} cells, the header {}", source, line_no,
                                   cells.size(), columns.size()));
    for (std::size_t c = 0; c < columns.size(); ++c) {
      const std::string_view cell = cells[c];
      if (columns[c].format == F::Text) {
        h.texts_[c].emplace_back(cell);
        continue;
      }
      double v = 0;
      const auto [end, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), v);
      const bool number = ec == std::errc() && end == cell.data() + cell.size() && !cell.empty();
      if (!number || (columns[c].format == F::Integer &&
                      (!(std::abs(v) <= kMaxExactInteger) || v != std::floor(v))))
        throw InputError(fmt::format("{}: line {}, column '{}': '{}' is not {}", source, line_no,
                                     columns[c].name, cell,
                                     columns[c].format == F::Integer ? "an integer" : "a number"));
      h.numbers_[c].push_back(v);
    }
    h.append_csv_line(h.rows_++);
  }
  return h;
}

History History::read_csv(const std::filesystem::path& path) {
  return parse_csv(io::read_regular_file(path, "history file"), path.string());
}

void History::put(io::ByteWriter& w) const {
  const auto& columns = history_columns();
  w.put<std::uint64_t>(columns.size());
  w.put<std::uint64_t>(rows_);
  for (std::size_t c = 0; c < columns.size(); ++c) {
    w.put_string(columns[c].name);
    if (columns[c].format == F::Text) {
      for (const auto& t : texts_[c]) w.put_string(t);
    } else {
      w.put_vector(numbers_[c]);
    }
  }
}

History History::get(io::ByteReader& r) {
  const auto& columns = history_columns();
  History h;
  const auto count = r.get<std::uint64_t>("history.columns");
  if (count != columns.size())
    r.fail(fmt::format("damaged: the history has {} columns, this version writes {}", count,
                       columns.size()));
  const auto rows = r.get<std::uint64_t>("history.rows");
  for (std::size_t c = 0; c < columns.size(); ++c) {
    const std::string name = r.get_string("history.column");
    if (name != columns[c].name)
      r.fail(fmt::format("damaged: history column {} is '{}', expected '{}'", c, name,
                         columns[c].name));
    if (columns[c].format == F::Text) {
      for (std::uint64_t k = 0; k < rows; ++k) h.texts_[c].push_back(r.get_string("history.text"));
    } else {
      h.numbers_[c] = r.get_vector<double>("history.values", rows);
      if (columns[c].format == F::Integer)
        for (const double v : h.numbers_[c])
          if (!(std::abs(v) <= kMaxExactInteger) || v != std::floor(v))
            r.fail(fmt::format("damaged: history column '{}' holds {:g}, not an integer",
                               columns[c].name, v));
    }
  }
  h.rows_ = rows;
  for (std::size_t k = 0; k < h.rows_; ++k) h.append_csv_line(k);
  return h;
}

}  // namespace satdem
