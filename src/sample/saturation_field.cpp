#include "sample/saturation_field.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>

#include "core/error.hpp"
#include "io/atomic_file.hpp"

namespace satdem::sample {

namespace {

/// Linear interpolation in a table with increasing `at`, held constant outside it.
double interpolate(const std::vector<double>& at, const std::vector<double>& v, double x) {
  if (x <= at.front()) return v.front();
  if (x >= at.back()) return v.back();
  const std::size_t hi = static_cast<std::size_t>(std::upper_bound(at.begin(), at.end(), x) -
                                                  at.begin());  // at[hi - 1] <= x < at[hi]
  const double t = (x - at[hi - 1]) / (at[hi] - at[hi - 1]);
  return v[hi - 1] + t * (v[hi] - v[hi - 1]);
}

/// The cell of x along one grid axis: the lower index and the weight of the upper one, held at
/// the ends.
std::pair<std::size_t, double> cell(const std::vector<double>& g, double x) {
  if (x <= g.front()) return {0, 0.0};
  if (x >= g.back()) return {g.size() - 2, 1.0};
  const std::size_t hi =
      static_cast<std::size_t>(std::upper_bound(g.begin(), g.end(), x) - g.begin());
  return {hi - 1, (x - g[hi - 1]) / (g[hi] - g[hi - 1])};
}

double trilinear(const SaturationTable& t, const Vec3& x) {
  const auto [i, u] = cell(t.grid[0], x[0]);
  const auto [j, v] = cell(t.grid[1], x[1]);
  const auto [k, w] = cell(t.grid[2], x[2]);
  const std::size_t nx = t.grid[0].size(), ny = t.grid[1].size();
  auto at = [&](std::size_t a, std::size_t b, std::size_t c) {
    return t.sr[a + nx * (b + ny * c)];
  };
  double sum = 0;
  for (int c = 0; c < 2; ++c)
    for (int b = 0; b < 2; ++b)
      for (int a = 0; a < 2; ++a)
        sum += (a ? u : 1 - u) * (b ? v : 1 - v) * (c ? w : 1 - w) * at(i + a, j + b, k + c);
  return sum;
}

double depth_below_faces(const Vec3& x, const Vec3& lo, const Vec3& hi) {
  double depth = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) depth = std::min({depth, x[a] - lo[a], hi[a] - x[a]});
  return depth;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> cells;
  for (std::size_t start = 0;;) {
    const std::size_t comma = line.find(',', start);
    cells.push_back(
        trim(line.substr(start, comma == std::string_view::npos ? comma : comma - start)));
    if (comma == std::string_view::npos) return cells;
    start = comma + 1;
  }
}

}  // namespace

int axis_from_name(std::string_view name) {
  return name == "x" ? 0 : name == "y" ? 1 : name == "z" ? 2 : -1;
}

double patchy_saturation(double sr, std::uint64_t seed, std::uint64_t id) {
  // splitmix64 of the pair: a uniform 53-bit fraction in [0, 1)
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ull + id + 0x632BE59BD9B4E019ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  const double u = static_cast<double>(z >> 11) * 0x1.0p-53;
  return u < sr ? 1.0 : 0.0;
}

double sphere_saturation(const SaturationField& f, const Vec3& x, const Vec3& lo, const Vec3& hi,
                         std::uint64_t id) {
  const double sr = saturation_at(f, x, lo, hi);
  return f.patches ? patchy_saturation(sr, f.patch_seed, id) : sr;
}

double saturation_at(const SaturationField& f, const Vec3& x, const Vec3& lo, const Vec3& hi) {
  if (f.skin_saturation >= 0 && depth_below_faces(x, lo, hi) < f.skin_thickness)
    return f.skin_saturation;
  const int a = f.axis;
  double sr = f.uniform;
  switch (f.kind) {
    case SaturationFieldKind::Uniform:
      break;
    case SaturationFieldKind::Layers: {
      const double d = std::max(0.0, x[a] - lo[a]);
      const std::size_t n = f.layers.size();
      std::size_t layer = n - 1;
      if (f.layer_thickness.empty()) {
        const double h = (hi[a] - lo[a]) / double(n);
        layer = std::min(n - 1, static_cast<std::size_t>(d / h));
      } else {
        double top = 0;
        for (std::size_t k = 0; k + 1 < n; ++k) {
          top += f.layer_thickness[k];
          if (d < top) {
            layer = k;
            break;
          }
        }
      }
      sr = f.layers[layer];
      break;
    }
    case SaturationFieldKind::Gradient: {
      const double t = std::clamp((x[a] - lo[a]) / (hi[a] - lo[a]), 0.0, 1.0);
      sr = f.gradient[0] + t * (f.gradient[1] - f.gradient[0]);
      break;
    }
    case SaturationFieldKind::Table: {
      const SaturationTable& t = f.table;
      if (t.coordinate < 0)
        sr = trilinear(t, x);
      else
        sr = interpolate(t.at, t.sr,
                         t.coordinate == 3 ? depth_below_faces(x, lo, hi) : x[t.coordinate]);
      break;
    }
  }
  return std::clamp(sr, 0.0, 1.0);
}

SaturationTable parse_saturation_table(std::string_view text, const std::string& source) {
  std::vector<std::string_view> header;
  std::vector<std::vector<double>> rows;
  std::vector<std::size_t> row_line;
  std::size_t line_no = 0;
  for (std::size_t pos = 0; pos <= text.size();) {
    const std::size_t end = std::min(text.find('\n', pos), text.size());
    const std::string_view line = trim(text.substr(pos, end - pos));
    pos = end + 1;
    ++line_no;
    if (line.empty() || line.front() == '#') continue;  // blank lines and comments
    const auto cells = split(line);
    if (header.empty()) {
      header = cells;
      continue;
    }
    if (cells.size() != header.size())
      throw InputError(fmt::format("{}: line {} has {} values, the header names {} columns", source,
                                   line_no, cells.size(), header.size()));
    std::vector<double> row;
    for (std::size_t c = 0; c < cells.size(); ++c) {
      double v = 0;
      const auto [p, ec] = std::from_chars(cells[c].data(), cells[c].data() + cells[c].size(), v);
      if (ec != std::errc() || p != cells[c].data() + cells[c].size() || cells[c].empty() ||
          !std::isfinite(v))
        throw InputError(fmt::format("{}: line {}, column '{}': '{}' is not a number", source,
                                     line_no, header[c], cells[c]));
      row.push_back(v);
    }
    const double sr = row.back();
    if (!(sr >= 0 && sr <= 1))
      throw InputError(fmt::format("{}: line {}, column 'saturation': {} is outside [0, 1]", source,
                                   line_no, cells.back()));
    rows.push_back(std::move(row));
    row_line.push_back(line_no);
  }
  const std::string names = fmt::format("{}", fmt::join(header, ","));
  const bool profile =
      header.size() == 2 && header[1] == "saturation" &&
      (header[0] == "x_m" || header[0] == "y_m" || header[0] == "z_m" || header[0] == "depth_m");
  const bool grid = header.size() == 4 && header[0] == "x_m" && header[1] == "y_m" &&
                    header[2] == "z_m" && header[3] == "saturation";
  if (!profile && !grid)
    throw InputError(fmt::format(
        "{}: the header is '{}'; a saturation table has the columns '<x_m|y_m|z_m|depth_m>,"
        "saturation' (a profile) or 'x_m,y_m,z_m,saturation' (a regular grid)",
        source, header.empty() ? std::string("(none)") : names));
  SaturationTable t;
  if (profile) {
    t.coordinate = header[0] == "depth_m" ? 3 : axis_from_name(header[0].substr(0, 1));
    if (rows.size() < 2)
      throw InputError(
          fmt::format("{}: a profile needs at least two rows, it has {}", source, rows.size()));
    for (std::size_t r = 0; r < rows.size(); ++r) {
      if (r > 0 && !(rows[r][0] > rows[r - 1][0]))
        throw InputError(
            fmt::format("{}: line {}: {} = {:g} does not increase (the row before "
                        "has {:g})",
                        source, row_line[r], header[0], rows[r][0], rows[r - 1][0]));
      t.at.push_back(rows[r][0]);
      t.sr.push_back(rows[r][1]);
    }
    return t;
  }
  for (int a = 0; a < 3; ++a) {
    auto& g = t.grid[a];
    for (const auto& r : rows) g.push_back(r[a]);
    std::sort(g.begin(), g.end());
    g.erase(std::unique(g.begin(), g.end()), g.end());
    if (g.size() < 2)
      throw InputError(
          fmt::format("{}: the grid has {} value(s) of {}; it needs at least two "
                      "along each axis",
                      source, g.size(), header[a]));
  }
  const std::size_t nx = t.grid[0].size(), ny = t.grid[1].size(), nz = t.grid[2].size();
  if (rows.size() != nx * ny * nz)
    throw InputError(
        fmt::format("{}: {} rows, but the grid's {} x {} x {} values of x_m, y_m, "
                    "z_m need {}: every combination once (a regular grid)",
                    source, rows.size(), nx, ny, nz, nx * ny * nz));
  t.sr.assign(rows.size(), -1.0);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    std::size_t idx[3];
    for (int a = 0; a < 3; ++a)
      idx[a] = static_cast<std::size_t>(
          std::lower_bound(t.grid[a].begin(), t.grid[a].end(), rows[r][a]) - t.grid[a].begin());
    const std::size_t k = idx[0] + nx * (idx[1] + ny * idx[2]);
    if (t.sr[k] >= 0)
      throw InputError(fmt::format("{}: line {}: the point ({:g}, {:g}, {:g}) is given twice",
                                   source, row_line[r], rows[r][0], rows[r][1], rows[r][2]));
    t.sr[k] = rows[r][3];
  }
  return t;
}

SaturationTable read_saturation_table(const std::filesystem::path& path) {
  return parse_saturation_table(io::read_regular_file(path, "saturation table"), path.string());
}

}  // namespace satdem::sample
