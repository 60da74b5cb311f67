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
/// What remains of the whole sample of the "whole" generator: rank 0 alone builds it (0.50 kB per
/// sphere measured at 1,002,173, `satdem sample generate`, 501 MB; a sample file's text with its
/// statistics, 0.37 kB per sphere at 257,658, `satdem sample stats`, before a file was read by
/// slices) and holds it with the messages that hand it out (80 B per sphere) while the parts are
/// set up. Measured at 1,002,173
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
/// A checkpoint of a decomposed run is written by slices: each rank encodes its owned spheres
/// and their interactions into one buffer of their size (run/state_slices.cpp). Measured
/// (2026-12-21, 257,658 spheres, --checkpoint-every 2 against none): on 2 ranks 623 and 609 MB
/// against 494 and 489 MB (0.8 kB per sphere held), on 4 ranks 315-333 against 255-275 MB
/// (0.75 kB). Until then a checkpoint was gathered on rank 0: 1,912 MB there, 4.2 kB per sphere
/// of the run besides its part.
constexpr double kSlicePart = 1000;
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
                       bool root, bool by_slices) {
  const double per_sphere = engine_bytes_per_sphere(links_per_sphere);
  if (ranks <= 1)  // checkpoints fit under the set-up, and so does the generator
    return std::max(kSetupFactor * per_sphere, by_slices ? kCellsStage : 0.0) * spheres;
  const double held = (1 + kGhostShare) * spheres / ranks;
  double part = kPartSetupFactor * held * per_sphere;
  if (root && !by_slices) part += kRootSampleHeld * spheres;
  if (checkpoints) part += kSlicePart * held;
  if (by_slices) return std::max(kCellsStage * held, part);
  return root ? std::max(kWholeSampleStage * spheres, part) : part;
}

std::optional<std::string> memory_shortfall(double spheres, double links_per_sphere, int ranks,
                                            int ranks_on_node, double available_bytes,
                                            bool checkpoints, bool root_here, bool by_slices) {
  const double peak =
      rank_peak_bytes(spheres, links_per_sphere, ranks, checkpoints, false, by_slices);
  const double root_peak =
      rank_peak_bytes(spheres, links_per_sphere, ranks, checkpoints, true, by_slices);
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
  if (root_here && !by_slices) {
    // is it rank 0's whole sample (the "whole" generator), which more ranks do not shrink?
    const double sliced =
        rank_peak_bytes(spheres, links_per_sphere, ranks, checkpoints, true, true) +
        (on_node - 1) * rank_peak_bytes(spheres, links_per_sphere, ranks, checkpoints, false, true);
    if (!(sliced > kUsable * available_bytes))
      return fmt::format(
          "rank 0 builds and measures the whole sample alone (sample.generator = \"whole\", "
          "{:.3g} spheres): it needs about {:.1f} GB, {:.1f} GB with the other {} ranks on its "
          "machine, but {:.1f} GB of memory is available (90 % of it may be used), and more ranks "
          "do not lower it: sample.generator = \"cells\" makes the packing on every rank "
          "together, none holding the whole sample (or give rank 0 a machine of its own)",
          spheres, gb * root_peak, gb * need, on_node - 1, gb * available_bytes);
  }
  return fmt::format(
      "the run needs about {:.1f} GB on each of the {} ranks on this machine ({:.3g} spheres over "
      "{} ranks, {:.0f} links per sphere), {:.1f} GB in all, but {:.1f} GB of memory is "
      "available (90 % of it may be used): use more machines, fewer ranks per machine (more "
      "threads each)",
      gb * peak, on_node, spheres, ranks, links_per_sphere, gb * need, gb * available_bytes);
}

namespace {
/// A resumed run against its checkpoint file's size F (measured 2026-12-21 at 257,658 spheres, a
/// 384 MB file, maximum resident set of `satdem resume` to one more step): one rank 974 MB
/// (2.54 F: the file's bytes, then the decoded state); on several, rank 0 reads and decodes the
/// whole state and migrates it out (1,707 MB on 2 ranks, 1,542 MB on 4: 2.8-3.1 F besides its
/// part), the others hold their part (637 MB on 2 ranks, 329-343 MB on 4: 3.3-3.6 F / ranks).
/// By slices (the same state, 407 MB of slices, 2026-12-21): one rank 975 MB (2.4 F); on M
/// ranks each rank holds its part (3.3-3.5 F / M, the migration's messages included) and the
/// slices it reads while it reads them (0.75 of their bytes): written on 2 and read on 2, 837 and
/// 703 MB; on 4, the two ranks that read a slice each 484 and 478 MB, the two others 329 and 342;
/// written on 4 and read on 4, 360-440 MB.
constexpr double kResumeOne = 2.8;
constexpr double kResumeRoot = 3.4;
constexpr double kResumePart = 4.0;
constexpr double kResumeShare = 1.0;
}  // namespace

double resume_peak_bytes(double file_bytes, int ranks, bool root, const SliceBytes& slices) {
  if (ranks <= 1) return kResumeOne * (file_bytes + slices.total);
  if (slices.count == 0)
    return kResumePart * file_bytes / ranks + (root ? kResumeRoot * file_bytes : 0.0);
  // every rank decodes the manifest; a rank reads ceil(count / ranks) slices at most
  const double share =
      slices.largest * double((slices.count + std::size_t(ranks) - 1) / std::size_t(ranks));
  return kResumePart * slices.total / ranks + kResumeShare * share + kResumeRoot * file_bytes;
}

std::optional<std::string> resume_memory_shortfall(double file_bytes, int ranks, int ranks_on_node,
                                                   double available_bytes, bool root_here,
                                                   const SliceBytes& slices) {
  const int on_node = std::max(1, ranks_on_node);
  const double peak = resume_peak_bytes(file_bytes, ranks, false, slices);
  const double need = ranks > 1 && root_here ? resume_peak_bytes(file_bytes, ranks, true, slices) +
                                                   (on_node - 1) * peak
                                             : on_node * peak;
  if (!(need > kUsable * available_bytes)) return std::nullopt;
  const double gb = 1e-9;
  return fmt::format(
      "resuming it needs about {:.1f} GB on this machine (a checkpoint of {:.1f} GB{}{}), but "
      "{:.1f} GB of memory is available (90 % of it may be used): resume it on a larger "
      "machine{}",
      gb * need, gb * (file_bytes + slices.total),
      slices.count > 0 ? fmt::format(" in {} slices", slices.count) : std::string(),
      ranks > 1 ? fmt::format(" over {} ranks, {} on this machine{}", ranks, on_node,
                              root_here && slices.count == 0
                                  ? ", rank 0 among them: it reads the whole state"
                                  : "")
                : std::string(),
      gb * available_bytes,
      ranks > 1 ? (slices.count == 0 ? ", or with fewer ranks on rank 0's machine"
                                     : ", or on more ranks (each reads and holds less)")
                : "");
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
