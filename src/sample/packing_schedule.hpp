// The growth schedule and FIRE's settings of the packing generators (generator.cpp, the whole
// sample on one process; packing_over_ranks.cpp, the packing by cells over any number of ranks):
// one set of numbers for both, so that they relax a packing the same way.
#pragma once

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include "core/error.hpp"

namespace satdem::sample::packing {

inline constexpr double kMaxCompacity = 0.64;
inline constexpr double kMaxSpheres = 5e7;
inline constexpr double kMaxLinksPerSphere = 40;

// Growth schedule. The first stage starts at this compacity (random placement there overlaps
// little and relaxes in a few iterations); each stage multiplies the radius scale by 1 + g, with
// g adapted to how hard the previous stage was.
inline constexpr double kStartCompacity = 0.10;
inline constexpr double kGrowthStart = 0.02, kGrowthMin = 0.002, kGrowthMax = 0.05;
// A stage ends when the largest overlap / smaller radius is below this (the last one: kFinalTol).
inline constexpr double kStageTol = 1e-2;
inline constexpr double kFinalTol = 1e-5;
inline constexpr long kStageMaxIterations = 4000;
inline constexpr long kFinalMaxIterations = 200000;
// A relaxation whose best overlap has not halved over this many iterations is jammed: the
// energy has a positive minimum there (unjammed ones halve it every few hundred iterations).
inline constexpr long kStallIterations = 10000;
// Above this final overlap the compacity is taken as unreachable (jammed).
inline constexpr double kAcceptedOverlap = 1e-2;

// FIRE (Bitzek et al. 2006; the semi-implicit update and the half-step back-off of Guenole et
// al. 2020), in units where the overlap stiffness and every mass are 1.
// kDtMax = 0.5 was the fastest of 0.25, 0.4, 0.6 and 1 on the default sample (1 oscillates).
inline constexpr double kDtStart = 0.1, kDtMax = 0.5, kDtMin = 1e-3;
inline constexpr int kFireNmin = 5;
inline constexpr double kFireFinc = 1.1, kFireFdec = 0.5, kFireAlpha0 = 0.1, kFireFalpha = 0.99;

// The loops: sums over fixed chunks combined in chunk order (the same bits for any thread
// count); below kParallelFrom spheres the loops run serially (the work per iteration is too
// small to pay for the fork and the barrier, a loss on a loaded machine); the force loop reads
// the neighbour kReadAhead entries on (the lists are padded by as many entries).
inline constexpr int kChunk = 4096;
inline constexpr int kParallelFrom = 20000;
inline constexpr int kReadAhead = 32;

/// FIRE's time step and mixing, and when a relaxation ends (its overlap below the tolerance, its
/// iterations spent, or stalled: its best overlap not halved in kStallIterations).
struct Fire {
  double dt = kDtStart, alpha = kFireAlpha0;
  int positive_steps = 0;
  double best = HUGE_VAL;
  long best_it = 0;

  /// After iteration `it`'s forces: whether the relaxation is over.
  bool done(long it, double overlap, double tol, long max_iter) {
    if (overlap < 0.5 * best) {
      best = overlap;
      best_it = it;
    }
    return overlap < tol || it >= max_iter || it - best_it > kStallIterations;
  }
  /// The step and mixing for the power F . v; returns whether to back off (the power not
  /// positive: half a step back, velocities zeroed).
  bool adapt(double power) {
    const bool back_off = !(power > 0);
    if (!back_off) {
      if (++positive_steps > kFireNmin) {
        dt = std::min(dt * kFireFinc, kDtMax);
        alpha *= kFireFalpha;
      }
    } else {
      positive_steps = 0;
      dt = std::max(dt * kFireFdec, kDtMin);
      alpha = kFireAlpha0;
    }
    return back_off;
  }
};

/// What the growth in stages did.
struct Growth {
  int stages = 0;
  long iterations = 0;       ///< FIRE iterations over all stages
  double overlap = 0;        ///< the last stage's largest overlap / smaller radius
  double reached_scale = 0;  ///< the radius scale of the last stage before the final one
};

/// The growth schedule: the radii scaled from the value that gives kStartCompacity (the spheres
/// drawn fill `compacity` of the box at scale 1) up to 1, in stages, each relaxed by
/// relax(scale, tolerance, max_iterations) -> {iterations, largest overlap}; each stage grows
/// the scale by 1 + g, g adapted to the iterations of the previous one.
template <class Relax>
Growth grow_in_stages(double compacity, Relax&& relax) {
  Growth g;
  double scale = std::min(1.0, std::cbrt(kStartCompacity / compacity));
  double growth = kGrowthStart;
  g.reached_scale = scale;
  for (;;) {
    const bool last = scale >= 1;
    const auto [it, ov] = relax(scale, last ? kFinalTol : kStageTol,
                                last ? kFinalMaxIterations : kStageMaxIterations);
    ++g.stages;
    g.iterations += it;
    g.overlap = ov;
    if (last) break;
    if (it < 50) growth = std::min(growth * 1.5, kGrowthMax);
    if (it > 300) growth = std::max(growth / 1.5, kGrowthMin);
    g.reached_scale = scale;
    // Capping the steps at 0.005 above compacity 0.5 (a slower quench) gave neither a faster
    // nor a denser final state in tests.
    scale = std::min(1.0, scale * (1 + growth));
  }
  return g;
}

/// The InputError naming sample.compacity when the last stage's overlap says the packing jammed
/// (`target` asked, `compacity` drawn at scale 1).
inline void check_not_jammed(const Growth& g, double target, double compacity) {
  if (g.overlap > kAcceptedOverlap)
    throw InputError(fmt::format(
        "sample: sample.compacity = {} cannot be reached in this box: the packing jams (largest "
        "overlap {:.3g} of a radius after {} iterations; the last relaxed stage had compacity "
        "{:.3f}). Faces lower the reachable compacity in a box only a few diameters wide: "
        "lower sample.compacity or enlarge sample.size_m",
        target, g.overlap, g.iterations, compacity * std::pow(g.reached_scale, 3)));
}

}  // namespace satdem::sample::packing
