// `satdem sample`: generates packings (sample/generator.hpp) into sample files
// (docs/SAMPLE_FORMAT.md) and reports their statistics (paper 4.1, Figs. 7 and 8a), with PNG
// plots through scripts/plot_sample.py. Lengths are in metres.
#include <fmt/format.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "cli/commands.hpp"
#include "cli/python_script.hpp"
#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "sample/generator.hpp"
#include "sample/sample_file.hpp"
#include "sample/statistics.hpp"

namespace satdem::cli {

namespace {

namespace fs = std::filesystem;

struct GenerateOptions {
  std::vector<double> size;
  std::vector<double> radii;
  double compacity = sample::PackingSpec{}.compacity;
  std::uint64_t seed = sample::PackingSpec{}.seed;
  double links = sample::PackingSpec{}.target_links_per_sphere;
  std::string out;
};

struct StatsOptions {
  std::string file;
  std::string json;
  std::string plots;
};

void print_summary(const sample::SampleStatistics& st) {
  fmt::print(
      "spheres {}  compacity {:.4f}  radii [{:.4g}, {:.4g}] m  I_r {:.4f}  links {}  "
      "links/sphere {:.3f}  contacts {}  anisotropy {:.4f} (random-noise level {:.4f})  "
      "polar KS {:.4f}  max overlap {:.3g} of a radius\n",
      st.spheres, st.compacity, st.r_min, st.r_max, st.interaction_radius, st.links,
      st.links_per_sphere, st.contacts, st.anisotropy, st.anisotropy_random_level,
      st.polar_ks_distance, st.max_overlap);
}

int generate(const GenerateOptions& o) {
  sample::PackingSpec spec;
  if (!o.size.empty()) spec.size = {o.size[0], o.size[1], o.size[2]};
  if (!o.radii.empty()) {
    spec.r_min = o.radii[0];
    spec.r_max = o.radii[1];
  }
  spec.compacity = o.compacity;
  spec.seed = o.seed;
  spec.target_links_per_sphere = o.links;
  sample::validate(spec, "satdem sample generate");
  sample::GenerationReport rep;
  const sample::Sample s = sample::generate_sample(spec, &rep);
  sample::save_sample(s, o.out);
  fmt::print(
      "{}: generated in {:.2f} s ({} growth stages, {} relaxation iterations, {} neighbour "
      "searches)\n",
      o.out, rep.seconds, rep.growth_stages, rep.relaxation_iterations, rep.neighbor_rebuilds);
  print_summary(sample::compute_statistics(s));
  return 0;
}

/// Runs `python3 scripts/plot_sample.py`; returns its exit status (-1 if it could not start).
int plot(const fs::path& json, const fs::path& dir) {
  return run_python_script("plot_sample.py", {"--stats", json.string(), "--out", dir.string()});
}

int stats(const StatsOptions& o) {
  const sample::Sample s = sample::load_sample(o.file);
  const sample::SampleStatistics st = sample::compute_statistics(s);
  print_summary(st);
  nlohmann::json j = sample::to_json(st);
  j["file"] = o.file;
  j["seed"] = s.seed;
  const std::string text = j.dump(2) + "\n";
  if (!o.json.empty()) io::write_file_atomic(o.json, text);
  if (o.plots.empty()) return 0;

  const fs::path dir(o.plots);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec)
    throw InputError(fmt::format("{}: cannot create the plot folder: {}", o.plots, ec.message()));
  const fs::path json = dir / "sample_stats.json";
  io::write_file_atomic(json, text);
  const int rc = plot(json, dir);
  if (rc != 0) {
    fmt::print(stderr, "satdem sample stats: plotting failed ({}); the data are kept in {}\n",
               rc < 0 ? "python could not be started" : fmt::format("exit status {}", rc),
               json.string());
    return 1;
  }
  fmt::print("plots: {} and {}\n", (dir / "size_histogram.png").string(),
             (dir / "orientation.png").string());
  return 0;
}

}  // namespace

void register_sample_command(CLI::App& app, Context& ctx) {
  auto* sub = app.add_subcommand("sample", "Generate sphere packings and report their statistics");
  sub->require_subcommand(1);

  auto* gen = sub->add_subcommand(
      "generate",
      "Generate a dense, random, isotropic packing in the box [0, LX] x [0, LY] x [0, LZ] "
      "(lengths in metres) and write it as a sample file");
  auto g = std::make_shared<GenerateOptions>();
  gen->add_option("--size", g->size, "box edges LX LY LZ [m] (default 0.07 0.07 0.14)")
      ->expected(3);
  gen->add_option("--radii", g->radii,
                  "smallest and largest radius RMIN RMAX [m] (default 0.002 0.004; "
                  "0.001 0.002 for the paper's diameters of 2-4 mm)")
      ->expected(2);
  gen->add_option("--compacity", g->compacity, "sphere volume / box volume, in (0, 0.64]")
      ->capture_default_str();
  gen->add_option("--seed", g->seed, "random seed")->capture_default_str();
  gen->add_option("--links", g->links, "mean number of links per sphere that sets I_r")
      ->capture_default_str();
  gen->add_option("--out", g->out, "sample file to write")->required();
  gen->callback([g, &ctx] { ctx.exit_code = generate(*g); });

  auto* st = sub->add_subcommand(
      "stats",
      "Print the statistics of a sample file: compacity, links per sphere, size and link "
      "orientation distributions, fabric anisotropy");
  auto s = std::make_shared<StatsOptions>();
  st->add_option("FILE", s->file, "sample file")->required();
  st->add_option("--json", s->json, "write the statistics as JSON here");
  st->add_option("--plots", s->plots,
                 "write size_histogram.png and orientation.png (and sample_stats.json) here");
  st->callback([s, &ctx] { ctx.exit_code = stats(*s); });
}

}  // namespace satdem::cli
