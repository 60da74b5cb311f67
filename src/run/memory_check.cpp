#include "run/memory_check.hpp"

#include <fmt/format.h>
#include <sys/resource.h>

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <limits>
#include <sstream>

namespace satdem {

namespace {
constexpr double kSphereArrays = 258;  ///< B per sphere (bench/RESULTS.md, section 3)
/// B per link: the 14 arrays of an interaction (237 B, 221 before the link history gained the
/// shear-enhanced compaction's two values) and its two entries in the gather's adjacency (2 x 8 B):
/// 253 B, the 237 B of capacity per link bench/RESULTS.md measured plus those 16 B
constexpr double kInteractionArrays = 237;
constexpr double kBytesPerLink = kInteractionArrays + 2 * sizeof(std::int64_t);
/// contact entries per sphere allowed for: none at the start (the engine measured 1,648-1,688 B
/// per sphere at 1e6, against 258 + 6 x 237 = 1,680 for the spheres and links alone, with the
/// history of that date), about one
/// per sphere once a compressed sample has cracked
constexpr double kContactsPerSphere = 1;
constexpr double kGhostShare = 0.2;  ///< a rank's ghosts, against its own spheres
/// A run's peak against the engine's arrays: the set-up (the link search, the first step's contact
/// candidates, the pore water's pairs, the first VTK files' text) holds more than the engine's
/// arrays alone. Measured (2026-12-21, `/usr/bin/time -v satdem run scenarios/triaxial.toml
/// --set sample.file=... --set time.max_steps=1 --threads 1`, maximum resident set, the
/// recommended model at 10 links per sphere): 1,327 MB at 257,658 spheres (5.15 kB each) and
/// 4,812 MB at 1,002,173 (4.80 kB), 2.9 and 2.7 times the 1.78 kB of engine_bytes_per_sphere(10).
/// (2026-12-20, at 12 links per sphere: 4.76 kB, 2.35 times.)
constexpr double kSetupFactor = 3.0;
/// A decomposed run's part, set up by regions (no rank builds the whole simulation): measured on
/// the same runs at 1,002,173 spheres, 1,875 MB per rank on 2 ranks and 985 MB on 4, 3.6 kB per
/// sphere held (owned or ghost), 2.03 times engine_bytes_per_sphere(10).
constexpr double kPartSetupFactor = 2.2;
/// What remains of the whole sample: rank 0 alone builds it (the generator, 0.50 kB per sphere
/// measured at 1,002,173, `satdem sample generate`, 501 MB; or the sample file's text with its
/// statistics, 0.37 kB per sphere at 257,658, `satdem sample stats`) and holds it with the
/// messages that hand it out (80 B per sphere) while the parts are set up. Measured at 1,002,173
/// spheres on 8 ranks: rank 0 540 MB, the others 513-516 MB (530 MB each when every rank read the
/// file), when every rank also held each sphere's initial links (16 B per sphere of the run while
/// they were summed; since 2026-12-21 a field of each sphere, in its part).
constexpr double kWholeSampleStage = 550;
/// The packing by cells (sample.generator = "cells"): every rank makes its share of it, none
/// holds the whole. Measured (2026-12-21, `satdem sample generate --generator cells`, one
/// process, maximum resident set): 227 MB at 298,697 spheres, 0.76 kB per sphere (the relaxation's
/// arrays and Verlet lists, the statistics' pairs, the slices); per sphere held on a rank, with
/// its ghosts.
constexpr double kCellsStage = 800;
constexpr double kRootSampleHeld = 80;
/// A checkpoint of a decomposed run is gathered on rank 0 (the whole state in one process, then
/// encoded): measured on 2 ranks at 257,658 spheres with --checkpoint-every, rank 0 1,912 MB
/// against the other rank's 839 MB, 4.2 kB per sphere of the run on rank 0 besides its part (8.6 kB
/// before the arriving interactions were held in one list, 2026-12-21); the other ranks encode
/// their part for it, 839 MB against 495 MB without checkpoints, 2.7 kB per sphere held.
constexpr double kGatherRoot = 4600;
constexpr double kGatherPart = 2900;
constexpr double kUsable = 0.9;  ///< of the available memory

/// A number read from the first line of a file, or a negative value.
double read_number(const char* path) {
  std::ifstream f(path);
  std::string word;
  if (!(f >> word)) return -1;
  try {
    return std::stod(word);
  } catch (...) {
    return -1;  // "max" (no limit) or not a number
  }
}
}  // namespace

double interaction_array_bytes() { return kInteractionArrays; }

double engine_bytes_per_sphere(double links_per_sphere) {
  return kSphereArrays + 0.5 * links_per_sphere * kBytesPerLink +
         kContactsPerSphere * kBytesPerLink;
}

double rank_peak_bytes(double spheres, double links_per_sphere, int ranks, bool checkpoints,
                       bool root, bool by_cells) {
  const double per_sphere = engine_bytes_per_sphere(links_per_sphere);
  if (ranks <= 1)  // checkpoints fit under the set-up, and so does the generator
    return std::max(kSetupFactor * per_sphere, by_cells ? kCellsStage : 0.0) * spheres;
  const double held = (1 + kGhostShare) * spheres / ranks;
  double part = kPartSetupFactor * held * per_sphere;
  if (root && !by_cells) part += kRootSampleHeld * spheres;
  if (checkpoints) part += kGatherPart * held + (root ? kGatherRoot * spheres : 0.0);
  if (by_cells) return std::max(kCellsStage * held, part);
  return root ? std::max(kWholeSampleStage * spheres, part) : part;
}

std::optional<std::string> memory_shortfall(double spheres, double links_per_sphere, int ranks,
                                            int ranks_on_node, double available_bytes,
                                            bool checkpoints, bool root_here, bool by_cells) {
  const double peak =
      rank_peak_bytes(spheres, links_per_sphere, ranks, checkpoints, false, by_cells);
  const double root_peak =
      rank_peak_bytes(spheres, links_per_sphere, ranks, checkpoints, true, by_cells);
  const int on_node = std::max(1, ranks_on_node);
  const double need = root_here && ranks > 1 ? root_peak + (on_node - 1) * peak : peak * on_node;
  if (!(need > kUsable * available_bytes)) return std::nullopt;
  const double gb = 1e-9;
  if (ranks <= 1)
    return fmt::format(
        "the run needs about {:.1f} GB ({:.3g} spheres at about {:.1f} kB each while it is set "
        "up, {:.0f} links per sphere), but {:.1f} GB of memory is available (90 % of it may be "
        "used): use a smaller sample, larger spheres, or a larger machine",
        gb * need, spheres, 1e-3 * kSetupFactor * engine_bytes_per_sphere(links_per_sphere),
        links_per_sphere, gb * available_bytes);
  const bool root_heavy = root_here && checkpoints;
  return fmt::format(
      "the run needs about {:.1f} GB on each of the {} ranks on this machine ({:.3g} spheres over "
      "{} ranks, {:.0f} links per sphere{}), {:.1f} GB in all, but {:.1f} GB of memory is "
      "available (90 % of it may be used): use more machines, fewer ranks per machine (more "
      "threads each){}",
      gb * peak, on_node, spheres, ranks, links_per_sphere,
      root_heavy ? fmt::format("; rank 0 gathers each checkpoint, {:.1f} GB", gb * root_peak)
                 : std::string(),
      gb * need, gb * available_bytes,
      root_heavy ? ", or more memory on rank 0's machine (it gathers the whole state to write a "
                   "checkpoint, at --checkpoint-every and at a stop signal)"
                 : "");
}

namespace {
/// A resumed run against its checkpoint file's size F (measured 2026-12-21 at 257,658 spheres, a
/// 384 MB file, maximum resident set of `satdem resume` to one more step): one rank 974 MB
/// (2.54 F: the file's bytes, then the decoded state); on several, rank 0 reads and decodes the
/// whole state and migrates it out (1,707 MB on 2 ranks, 1,542 MB on 4: 2.8-3.1 F besides its
/// part), the others hold their part (637 MB on 2 ranks, 329-343 MB on 4: 3.3-3.6 F / ranks).
constexpr double kResumeOne = 2.8;
constexpr double kResumeRoot = 3.4;
constexpr double kResumePart = 4.0;
}  // namespace

double resume_peak_bytes(double file_bytes, int ranks, bool root, double slice_bytes) {
  if (ranks <= 1) return kResumeOne * (file_bytes + slice_bytes);
  return kResumePart * (file_bytes + slice_bytes) / ranks +
         (root || slice_bytes > 0 ? kResumeRoot * file_bytes : 0.0);
}

std::optional<std::string> resume_memory_shortfall(double file_bytes, int ranks, int ranks_on_node,
                                                   double available_bytes, bool root_here,
                                                   double slice_bytes) {
  const int on_node = std::max(1, ranks_on_node);
  const double peak = resume_peak_bytes(file_bytes, ranks, false, slice_bytes);
  const double need =
      ranks > 1 && root_here
          ? resume_peak_bytes(file_bytes, ranks, true, slice_bytes) + (on_node - 1) * peak
          : on_node * peak;
  if (!(need > kUsable * available_bytes)) return std::nullopt;
  const double gb = 1e-9;
  return fmt::format(
      "resuming it needs about {:.1f} GB on this machine (a checkpoint of {:.1f} GB{}), but "
      "{:.1f} GB of memory is available (90 % of it may be used): resume it on a larger "
      "machine{}",
      gb * need, gb * (file_bytes + slice_bytes),
      ranks > 1 ? fmt::format(" over {} ranks, {} on this machine{}", ranks, on_node,
                              root_here && slice_bytes == 0
                                  ? ", rank 0 among them: it reads the whole state"
                                  : "")
                : std::string(),
      gb * available_bytes, ranks > 1 ? ", or with fewer ranks on rank 0's machine" : "");
}

double available_memory_bytes() {
  double available = std::numeric_limits<double>::infinity();
  std::ifstream meminfo("/proc/meminfo");
  for (std::string line; std::getline(meminfo, line);) {
    if (line.rfind("MemAvailable:", 0) != 0) continue;
    std::istringstream in(line.substr(13));
    double kb = 0;
    if (in >> kb) available = 1024 * kb;
    break;
  }
  // an address-space limit (ulimit -v) less what this process has mapped already
  rlimit as{};
  if (::getrlimit(RLIMIT_AS, &as) == 0 && as.rlim_cur != RLIM_INFINITY) {
    std::ifstream status("/proc/self/status");
    double mapped = 0;
    for (std::string line; std::getline(status, line);)
      if (line.rfind("VmSize:", 0) == 0) {
        std::istringstream in(line.substr(7));
        in >> mapped;
        mapped *= 1024;
      }
    available = std::min(available, std::max(0.0, double(as.rlim_cur) - mapped));
  }
  const double limit = read_number("/sys/fs/cgroup/memory.max");
  const double used = read_number("/sys/fs/cgroup/memory.current");
  if (limit > 0 && used >= 0) available = std::min(available, std::max(0.0, limit - used));
  return available;
}

}  // namespace satdem
