// `satdem link`: drives one unit link (D0 = 1, A = 1) of the saturated law along a strain path,
// or along the built-in paths of the paper's link figures (Fig. 2, 3, 5, 6), and writes the
// response as CSV (and PNG through scripts/plot_link.py for the figures).
//
// Conventions of the link CSVs are the law's: strains and stresses tension positive, the water
// pressure compression positive (MODEL.md 6); the plots say which way each axis points.
#include <fmt/format.h>
#include <toml++/toml.h>

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cli/commands.hpp"
#include "cli/python_script.hpp"
#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "model/link_driver.hpp"
#include "model/link_params.hpp"
#include "model/saturated_law.hpp"

namespace satdem::cli {

namespace {

namespace fs = std::filesystem;
using model::curve_csv;
using model::CurveRow;
using model::PathPoint;
using model::read_params;

void drive(const model::LinkParams& p, double sr, const std::vector<PathPoint>& path,
           std::vector<CurveRow>& out) {
  model::drive_link(p, sr, path, out);
}

std::string trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t\r");
  return std::string(s.substr(first, last - first + 1));
}

double parse_number(const std::string& cell, const std::string& file, std::size_t row,
                    const char* column) {
  double v = 0;
  const char* end = cell.data() + cell.size();
  const auto [ptr, ec] = std::from_chars(cell.data(), end, v);
  if (cell.empty() || ec != std::errc() || ptr != end || !std::isfinite(v)) {
    throw InputError(fmt::format("{}: row {}, column '{}': '{}' is not a finite number", file, row,
                                 column, cell));
  }
  return v;
}

/// PATH.csv: header `eps_n,eps_s`, one state per row (tension positive). Blank lines are skipped.
std::vector<PathPoint> read_path(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw InputError(fmt::format("{}: cannot open the strain path file", file));
  std::string line;
  std::size_t row = 0;
  if (!std::getline(in, line) || trim(line) != "eps_n,eps_s") {
    throw InputError(
        fmt::format("{}: row 1: the header must be 'eps_n,eps_s', got '{}'", file, trim(line)));
  }
  ++row;
  std::vector<PathPoint> path;
  while (std::getline(in, line)) {
    ++row;
    if (trim(line).empty()) continue;
    const auto comma = line.find(',');
    if (comma == std::string::npos || line.find(',', comma + 1) != std::string::npos) {
      throw InputError(fmt::format("{}: row {}: expected 2 cells 'eps_n,eps_s', got '{}'", file,
                                   row, trim(line)));
    }
    PathPoint pt;
    pt.eps_n = parse_number(trim(line.substr(0, comma)), file, row, "eps_n");
    pt.eps_s = parse_number(trim(line.substr(comma + 1)), file, row, "eps_s");
    path.push_back(pt);
  }
  if (path.empty()) throw InputError(fmt::format("{}: no strain states after the header", file));
  return path;
}

void check_saturation(double sr) {
  if (!(sr >= 0 && sr <= 1)) {
    throw InputError(fmt::format("--sr {:g}: the saturation ratio S_r must be in [0, 1]", sr));
  }
}

/// Appends a straight leg from the last point (or from 0) to `to` in steps of at most `step`.
void leg(std::vector<PathPoint>& path, double to_n, double step, double to_s = 0) {
  const PathPoint from = path.empty() ? PathPoint{} : path.back();
  const double span = std::max(std::abs(to_n - from.eps_n), std::abs(to_s - from.eps_s));
  const int n = std::max(1, static_cast<int>(std::ceil(span / step - 1e-9)));
  for (int i = 1; i <= n; ++i) {
    const double f = static_cast<double>(i) / n;
    path.push_back({from.eps_n + f * (to_n - from.eps_n), from.eps_s + f * (to_s - from.eps_s)});
  }
}

/// The built-in paths of the paper's link figures, for the given parameters.
std::vector<CurveRow> figure_rows(const std::string& name, const model::LinkParams& p) {
  std::vector<CurveRow> rows;
  std::vector<PathPoint> path{{0, 0}};
  if (name == "fig2") {  // damage and tensile stress vs strain, with one secant unloading
    const double e0 = p.eps_0, ef = p.eps_f;
    leg(path, 6 * e0, e0 / 50);
    leg(path, 0, e0 / 50);
    leg(path, 1.1 * ef, e0 / 50);
    drive(p, 0, path, rows);
  } else if (name == "fig3") {  // cyclic compression through the three phases
    const double el = p.eps_el, pl = p.eps_pl, step = el / 40;
    leg(path, 1.5 * p.eps_0, p.eps_0 / 20);  // a little tension first (zoom A)
    leg(path, 0, p.eps_0 / 20);
    for (double e : {0.5 * el, el + 0.25 * (pl - el), el + 0.6 * (pl - el), pl + 0.5 * (pl - el)}) {
      leg(path, -e, step);
      leg(path, 0, step);
    }
    leg(path, -(pl + 0.9 * (pl - el)), step);
    drive(p, 0, path, rows);
  } else if (name == "fig5") {  // dry vs S_r = 44 %, with the water pressure
    // to twice the dry compaction strain, stopping short of the closure of the pores
    // (phi_i + 3 eps_n = 0), where the water term of eq. 26 vanishes
    double e_end = 2 * p.eps_pl;
    if (p.phi_i > 0) e_end = std::min(e_end, 0.95 * p.phi_i / 3);
    leg(path, -e_end, p.eps_el / 40);
    for (double sr : {0.0, 0.44}) drive(p, sr, path, rows);
  } else if (name == "fig6") {  // shear cap vs normal stress for S_r = 0, 44, 78, 100 %
    // the paper's Fig. 6 draws the surface of each S_r as a consolidated link sees it; with
    // lambda_gate = 1 a wet link uses it only past its consolidation point, so draw it ungated
    model::LinkParams surface = p;
    surface.lambda_gate = 0;
    path = {{p.eps_0, 0}};
    leg(path, -0.5 * p.eps_pl, p.eps_0 / 20);
    for (double sr : {0.0, 0.44, 0.78, 1.0}) drive(surface, sr, path, rows);
  } else {
    throw InputError(fmt::format("--figure '{}': expected fig2, fig3, fig5, fig6 or all", name));
  }
  return rows;
}

/// Runs `python3 scripts/plot_link.py`; returns its exit status (or -1 if it could not start).
int plot(const std::string& name, const fs::path& csv, const fs::path& png) {
  return run_python_script("plot_link.py",
                           {"--figure", name, "--csv", csv.string(), "--out", png.string()});
}

struct Options {
  double saturation = 0;
  bool saturation_given = false;
  std::string params;
  std::string path;
  std::string out;
  std::string figure;
};

int run(const Options& o) {
  const model::LinkParams p = read_params(o.params);
  if (o.out.empty()) throw InputError("satdem link: --out is required");
  if (!o.figure.empty()) {
    const fs::path dir(o.out);
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec)
      throw InputError(fmt::format("{}: cannot create the output folder: {}", o.out, ec.message()));
    std::vector<std::string> names{o.figure};
    if (o.figure == "all") names = {"fig2", "fig3", "fig5", "fig6"};
    int status = 0;
    for (const std::string& name : names) {
      const std::vector<CurveRow> rows = figure_rows(name, p);
      const fs::path csv = dir / (name + ".csv"), png = dir / (name + ".png");
      io::write_file_atomic(csv, curve_csv(rows, true));
      const int rc = plot(name, csv, png);
      if (rc != 0) {
        fmt::print(stderr, "satdem link: plotting {} failed ({}); the data are kept in {}\n",
                   png.string(),
                   rc < 0 ? "python could not be started" : fmt::format("exit status {}", rc),
                   csv.string());
        status = 1;
      } else {
        fmt::print("{}: written {} and {}\n", name, csv.string(), png.string());
      }
    }
    return status;
  }
  if (o.path.empty()) throw InputError("satdem link: give --path PATH.csv (or --figure NAME)");
  if (!o.saturation_given) throw InputError("satdem link: --sr S is required with --path");
  check_saturation(o.saturation);
  const std::vector<PathPoint> path = read_path(o.path);
  std::vector<CurveRow> rows;
  drive(p, o.saturation, path, rows);
  io::write_file_atomic(o.out, curve_csv(rows, false));
  return 0;
}

}  // namespace

void register_link_command(CLI::App& app, Context& ctx) {
  auto* sub = app.add_subcommand(
      "link",
      "Drive one unit link (D0 = 1, A = 1) of the saturated law along a strain path, or along the "
      "paths of the paper's link figures. The CSV keeps the law's signs and says so in its column "
      "names: eps_n_tension, sigma_n_tension_Pa, sigma_total_tension_Pa (tension positive), "
      "water_pressure_compression_Pa and max_compaction (compression positive).");
  auto opts = std::make_shared<Options>();
  auto* sr =
      sub->add_option("--sr", opts->saturation, "saturation ratio S_r of the link, in [0, 1]");
  sub->add_option("--params", opts->params,
                  "TOML file with a [link] table of link parameters (default: R30A7 preset)");
  sub->add_option("--path", opts->path, "strain path CSV, header 'eps_n,eps_s', tension positive");
  sub->add_option("--out", opts->out, "CURVE.csv (with --path) or output folder (with --figure)");
  sub->add_option("--figure", opts->figure,
                  "fig2 | fig3 | fig5 | fig6 | all: the paper's link figures");
  sub->callback([opts, sr, &ctx] {
    opts->saturation_given = sr->count() > 0;
    ctx.exit_code = run(*opts);
  });
}

}  // namespace satdem::cli
