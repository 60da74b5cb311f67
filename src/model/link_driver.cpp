#include "model/link_driver.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <filesystem>
#include <iterator>

#include "core/error.hpp"

namespace satdem::model {

namespace fs = std::filesystem;

/// Reads the [link] table of a TOML file into the R30A7 preset; every key through set_param
/// (range checks, did-you-mean), then the relations through validate().
LinkParams read_params(const std::string& file) {
  LinkParams p = r30a7();
  if (file.empty()) return p;
  if (!fs::exists(file)) throw InputError(fmt::format("{}: no such parameter file", file));
  toml::table root;
  try {
    root = toml::parse_file(file);
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}:{}:{}: TOML syntax error: {}", file, e.source().begin.line,
                                 e.source().begin.column, e.description()));
  }
  const toml::table* link = root["link"].as_table();
  if (!link) throw InputError(fmt::format("{}: no [link] table of link parameters", file));
  for (const auto& [key, node] : *link) {
    const std::string where = fmt::format("{}:{} [link]", file, node.source().begin.line);
    double value = 0;
    if (const auto* f = node.as_floating_point()) {
      value = f->get();
    } else if (const auto* i = node.as_integer()) {
      value = static_cast<double>(i->get());
    } else {
      throw InputError(fmt::format("{}: key '{}' must be a number", where, key.str()));
    }
    set_param(p, key.str(), value, where);
  }
  validate(p, file);
  return p;
}

void drive_link(const LinkParams& p, double sr, const std::vector<PathPoint>& path,
                std::vector<CurveRow>& out) {
  const InteractionGeometry g{1.0, 1.0, sr};
  LinkHistory h;
  Vec3 stored = Vec3::Zero();
  double eps_s_prev = 0;
  for (const PathPoint& pt : path) {
    InteractionStrain k;
    k.eps_n = pt.eps_n;
    k.eps_s = stored + Vec3(pt.eps_s - eps_s_prev, 0, 0);
    const LinkResponse r = saturated_link(p, g, k, h);
    out.push_back({sr, pt, r});
    h = r.history;
    stored = r.eps_s;
    eps_s_prev = pt.eps_s;
  }
}

const std::vector<std::string_view>& link_curve_columns() {
  static const std::vector<std::string_view> columns = {"eps_n_tension",
                                                        "eps_s",
                                                        "sigma_n_tension_Pa",
                                                        "sigma_total_tension_Pa",
                                                        "water_pressure_compression_Pa",
                                                        "damage",
                                                        "sigma_s_Pa",
                                                        "shear_cap_Pa",
                                                        "broken",
                                                        "eps_s_elastic",
                                                        "plastic_slip",
                                                        "kappa",
                                                        "max_compaction",
                                                        "dissipated_J"};
  return columns;
}

std::vector<double> link_curve_values(const CurveRow& c) {
  const auto& r = c.r;
  return {c.at.eps_n,
          c.at.eps_s,
          r.sigma_n,
          r.sigma_total,
          r.water_pressure,
          r.damage,
          r.sigma_s.x(),
          r.shear_cap,
          r.broken ? 1.0 : 0.0,
          r.eps_s.x(),
          r.history.plastic_slip,
          r.history.kappa,
          r.history.max_compaction,
          r.dissipated};
}

namespace {
/// Number for the CSVs: 10 significant digits, and no "-0".
std::string num(double v) { return fmt::format("{:.10g}", v + 0.0); }
}  // namespace

std::string curve_csv(const std::vector<CurveRow>& rows, bool with_saturation) {
  std::string s;
  if (with_saturation) s += "S_r,";
  const auto& columns = link_curve_columns();
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (i) s += ',';
    s += columns[i];
  }
  s += '\n';
  for (const CurveRow& c : rows) {
    if (with_saturation) s += fmt::format("{:g},", c.saturation);
    const std::vector<double> values = link_curve_values(c);
    for (std::size_t i = 0; i < values.size(); ++i) {
      if (i) s += ',';
      s += num(values[i]);
    }
    s += '\n';
  }
  return s;
}

}  // namespace satdem::model
