#include "run/recorders.hpp"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "io/atomic_file.hpp"
#include "io/vtk.hpp"

namespace satdem {

void rebase_vtk_names(VtkSeries& series, const std::filesystem::path& from,
                      const std::filesystem::path& to) {
  namespace fs = std::filesystem;
  const fs::path old_dir = fs::weakly_canonical(fs::absolute(from));
  const fs::path new_dir = fs::weakly_canonical(fs::absolute(to));
  if (old_dir == new_dir) return;
  for (auto* list : {&series.spheres, &series.links, &series.projectile}) {
    std::vector<std::pair<double, std::string>> kept;
    for (const auto& [time, name] : *list) {
      const fs::path file = (old_dir / name).lexically_normal();
      if (fs::is_regular_file(file))
        kept.emplace_back(time, file.lexically_relative(new_dir).generic_string());
    }
    *list = std::move(kept);
  }
}

void write_vtk_collections(const VtkSeries& series) {
  if (!series.spheres.empty()) io::write_pvd(series.dir / "spheres.pvd", series.spheres);
  if (!series.links.empty()) io::write_pvd(series.dir / "links.pvd", series.links);
  if (!series.projectile.empty()) io::write_pvd(series.dir / "projectile.pvd", series.projectile);
}

namespace {
/// The projectile's surface: its meridian profile turned about its axis in 24 sectors.
void write_projectile(VtkSeries& series, const Simulation& sim) {
  const Projectile& p = sim.projectile;
  const auto profile = model::projectile_profile(p.shape, 16);
  constexpr int kSectors = 24;
  const Vec3 e1 = p.back_axis.unitOrthogonal(), e2 = p.back_axis.cross(e1);
  std::vector<Vec3> points;
  for (const auto& [xi, rho] : profile)
    for (int k = 0; k < kSectors; ++k) {
      const double t = 2 * kPi * k / kSectors;
      points.push_back(p.tip + xi * p.back_axis + rho * (std::cos(t) * e1 + std::sin(t) * e2));
    }
  std::vector<std::array<Index, 3>> triangles;
  for (std::size_t i = 0; i + 1 < profile.size(); ++i)
    for (int k = 0; k < kSectors; ++k) {
      const auto at = [&](std::size_t ring, int sector) {
        return static_cast<Index>(ring * kSectors + static_cast<std::size_t>(sector % kSectors));
      };
      triangles.push_back({at(i, k), at(i + 1, k), at(i + 1, k + 1)});
      triangles.push_back({at(i, k), at(i + 1, k + 1), at(i, k + 1)});
    }
  const std::string name = fmt::format("projectile_{:09d}.vtp", sim.step_count);
  io::write_vtp_triangles(series.dir / name, points, triangles);
  if (series.projectile.empty() || series.projectile.back().second != name)
    series.projectile.emplace_back(sim.time, name);
}
}  // namespace

void write_vtk(VtkSeries& series, const Simulation& sim, bool with_links, const VtkPieces& pieces) {
  const auto& P = sim.particles;
  const std::size_t n = P.size();
  const int rank = pieces.comm ? pieces.comm->rank() : 0;
  const bool pieced = pieces.comm != nullptr && pieces.comm->size() > 1;
  const auto global = [&](std::size_t i) { return pieces.global.empty() ? i : pieces.global[i]; };
  std::vector<double> intact(n, 0), damage(n, 0);
  for (std::size_t k = 0; k < sim.links.size(); ++k) {
    if (!(sim.links.state[k] & kActive)) continue;
    for (Index i : sim.links.pair[k]) {
      intact[i] += 1;
      damage[i] += sim.links.damage[k];
    }
  }
  // the spheres of this file: the owned ones (every one on one rank), in global order
  std::vector<std::size_t> mine;
  mine.reserve(n);
  for (std::size_t i = 0; i < n; ++i)
    if (sim.owns(i)) mine.push_back(i);
  const std::size_t m_spheres = mine.size();
  std::vector<double> radius(m_spheres), sat(m_spheres), id(m_spheres), group(m_spheres);
  std::vector<double> intact_out(m_spheres), broken(m_spheres), sphere_damage(m_spheres),
      mean_damage(m_spheres);
  std::vector<Vec3> position(m_spheres), disp(m_spheres), velocity(m_spheres), spin(m_spheres);
  for (std::size_t j = 0; j < m_spheres; ++j) {
    const std::size_t i = mine[j];
    const std::size_t g = global(i);
    position[j] = P.position[i];
    disp[j] = P.position[i] - P.initial_position[i];
    velocity[j] = P.velocity[i];
    spin[j] = P.spin[i];
    radius[j] = P.radius[i];
    sat[j] = P.saturation[i];
    id[j] = double(g);
    group[j] = P.group[i];
    // damage of a sphere: its broken links count 1, its intact ones their omega, over its
    // initial links
    const double initial = i < P.initial_links.size() ? P.initial_links[i] : 0.0;
    intact_out[j] = intact[i];
    broken[j] = initial - intact[i];
    sphere_damage[j] = initial > 0 ? (broken[j] + damage[i]) / initial : 0.0;
    mean_damage[j] = intact[i] > 0 ? damage[i] / intact[i] : 1.0;
  }
  const std::string step = fmt::format("{:09d}", sim.step_count);
  const std::string piece = pieced ? fmt::format("_{}", rank) : std::string();
  const std::string sname = "spheres_" + step + piece + ".vtp";
  std::vector<io::VtkScalarField> scalars = {
      {"radius", radius},           {"saturation", sat},
      {"intact_links", intact_out}, {"broken_links", broken},
      {"damage", sphere_damage},    {"mean_intact_link_damage", mean_damage},
      {"boundary_group", group},    {"id", id}};
  if (sim.pore_pressure().size() == n) {  // material.water_model = "pore_pressure"
    std::vector<double> pore(m_spheres);
    for (std::size_t j = 0; j < m_spheres; ++j) pore[j] = 1e-6 * sim.pore_pressure()[mine[j]];
    scalars.push_back({"pore_pressure_MPa", std::move(pore)});
  }
  const std::vector<io::VtkVectorField> vectors = {
      {"displacement", disp}, {"velocity", velocity}, {"spin", spin}};
  io::write_vtp_points(series.dir / sname, position, scalars, vectors);
  // the pieces joined by rank 0 once every rank has written its own
  const auto join = [&](const std::string& stem, const std::vector<io::VtkArrayInfo>& point_data,
                        const std::vector<io::VtkArrayInfo>& cell_data) {
    if (!pieced) return stem + ".vtp";
    pieces.comm->barrier();
    if (rank == 0) {
      std::vector<std::string> names;
      for (int q = 0; q < pieces.comm->size(); ++q)
        names.push_back(fmt::format("{}_{}.vtp", stem, q));
      io::write_pvtp(series.dir / (stem + ".pvtp"), names, point_data, cell_data);
    }
    return stem + ".pvtp";
  };
  std::vector<io::VtkArrayInfo> point_arrays;
  for (const auto& f : scalars) point_arrays.push_back({f.name, 1});
  for (const auto& f : vectors) point_arrays.push_back({f.name, 3});
  series.spheres.emplace_back(sim.time, join("spheres_" + step, point_arrays, {}));
  if (rank == 0) io::write_pvd(series.dir / "spheres.pvd", series.spheres);
  if (sim.projectile.enabled && rank == 0) {
    write_projectile(series, sim);
    io::write_pvd(series.dir / "projectile.pvd", series.projectile);
  }
  if (!with_links) return;
  // the links whose first sphere this rank owns (every link on one rank), between the positions
  // of the spheres it holds
  const std::size_t m = sim.links.size();
  std::vector<std::array<Index, 2>> lines;
  std::vector<double> dmg, sig, pw, cap, slip;
  lines.reserve(m);
  for (std::size_t k = 0; k < m; ++k) {
    if (!(sim.links.state[k] & kActive) ||
        !sim.owns(static_cast<std::size_t>(sim.links.pair[k][0])))
      continue;
    lines.push_back(sim.links.pair[k]);
    dmg.push_back(sim.links.damage[k]);
    sig.push_back(-1e-6 * sim.links.sigma_n[k]);
    pw.push_back(1e-6 * sim.links.water_pressure[k]);
    cap.push_back((sim.links.state[k] & kAtCap) ? 1.0 : 0.0);
    slip.push_back(sim.links.history[k].plastic_slip);
  }
  const std::vector<io::VtkScalarField> cells = {{"damage", dmg},
                                                 {"normal_stress_compression_MPa", sig},
                                                 {"water_pressure_MPa", pw},
                                                 {"at_shear_cap", cap},
                                                 {"plastic_slip", slip}};
  io::write_vtp_lines(series.dir / ("links_" + step + piece + ".vtp"), P.position, lines, cells);
  std::vector<io::VtkArrayInfo> cell_arrays;
  for (const auto& f : cells) cell_arrays.push_back({f.name, 1});
  series.links.emplace_back(sim.time, join("links_" + step, {}, cell_arrays));
  if (rank == 0) io::write_pvd(series.dir / "links.pvd", series.links);
}

/// Least-squares slope of y against x over the rows where lo <= y <= hi.

void HistoryFileRecorder::maybe_flush(const History& h, RunClock::time_point now) {
  if (now - last_ <= std::chrono::seconds(30)) return;
  flush(h);
  last_ = now;
}

void HistoryFileRecorder::flush(const History& h) { io::write_file_atomic(file_, h.csv()); }

void ProgressLine::update(const Scenario& s, const Simulation& sim, const LabTest& test,
                          const Measures& m, std::int64_t steps_before, RunClock::time_point now) {
  if (!enabled_ || now - last_ <= std::chrono::milliseconds(500)) return;
  double frac = double(steps_before) / double(s.max_steps);
  if (s.test.max_axial_strain > 0)
    frac = std::max(frac, std::abs(m.axial_strain) / s.test.max_axial_strain);
  if (s.test.max_mean_stress > 0 && test.phase() == "hydrostatic" &&
      s.test.type != TestType::Triaxial)
    frac = std::max(frac, m.mean_stress / s.test.max_mean_stress);
  const double elapsed = std::chrono::duration<double>(now - loop_start_).count();
  const double eta = frac > 1e-6 ? elapsed * (1 - frac) / frac : 0;
  std::fprintf(
      stderr,
      "\r[%s] step %lld  axial strain %.4f  mean %.1f MPa  q %.1f MPa  %3.0f%%  ETA %.0f s   ",
      test.phase().c_str(), static_cast<long long>(sim.step_count), m.axial_strain,
      1e-6 * m.mean_stress, 1e-6 * m.deviatoric_stress, 100 * frac, eta);
  last_ = now;
}

void ProgressLine::finish() const {
  if (enabled_) std::fprintf(stderr, "\n");
}

}  // namespace satdem
