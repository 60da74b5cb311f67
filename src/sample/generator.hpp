// Dense, random, isotropic sphere packings in a cuboid box (MODEL.md 1).
//
// Method (a growth-and-relaxation compaction, in the spirit of Lubachevsky-Stillinger or YADE's
// randomDensePack, but with soft spheres and energy minimisation instead of event-driven
// dynamics):
//  1. Radii are drawn uniform in [r_min, r_max] until the total sphere volume is the target
//     compacity times the box volume (to within half a sphere).
//  2. Centres are drawn uniform in the box, each at least its radius from every face.
//  3. The radii are scaled by s < 1 and grown in stages to s = 1; after each growth the overlaps
//     are removed by minimising the harmonic overlap energy sum(delta^2 / 2) over sphere pairs and
//     the six faces (which act as walls) with FIRE (Bitzek et al. 2006, semi-implicit variant).
//     Below the jamming compacity (about 0.64) this energy can reach zero, so the final overlaps
//     are tiny; above, generation fails with an InputError naming sample.compacity.
//  4. Centres are clamped into the box (each sphere inside, possibly touching a face) and the
//     spheres are reordered along a Morton (Z-order) curve on a cubic 2^21 grid over the box.
// The random sequence comes from std::mt19937_64 with hand-written uniform draws; every sum is
// taken in a fixed order, so a seed gives the same sample on any machine and thread count.
#pragma once

#include <cstdint>
#include <string_view>

#include "core/types.hpp"
#include "sample/sample.hpp"

namespace satdem::sample {

/// What to generate. Defaults: the paper's 70 x 70 x 140 mm cuboid, radii 2-4 mm (MODEL.md 1),
/// compacity 0.60, 12 links per sphere.
struct PackingSpec {
  Vec3 size{0.07, 0.07, 0.14};          ///< box edges [m] (key sample.size_m); box at the origin
  double r_min = 0.002;                 ///< smallest radius [m] (sample.r_min_m)
  double r_max = 0.004;                 ///< largest radius [m] (sample.r_max_m)
  double compacity = 0.60;              ///< sphere volume / box volume (sample.compacity)
  std::uint64_t seed = 1;               ///< random seed (sample.seed)
  double target_links_per_sphere = 12;  ///< sets I_r (sample.links_per_sphere)
};

/// Figures of a generation run, for logs and reports.
struct GenerationReport {
  Index spheres = 0;
  int growth_stages = 0;
  long relaxation_iterations = 0;  ///< FIRE iterations over all stages
  int neighbor_rebuilds = 0;
  double max_overlap = 0;  ///< largest overlap / smaller radius of the pair, after clamping
  double seconds = 0;      ///< wall-clock time of generate_sample
};

/// Throws InputError "<where>: sample.<key> ..." for r_min <= 0, r_max < r_min, a box edge not
/// larger than 2 r_max, compacity outside (0, 0.64], links per sphere outside (0, 40], non-finite
/// values, or a box that would hold more than 5e7 spheres (5e7 per rank for the packing by cells
/// over `ranks` ranks, each of which holds its share: packing_over_ranks.hpp).
void validate(const PackingSpec& spec, std::string_view where, int ranks = 1);

/// Generates the packing and sets its interaction radius for spec.target_links_per_sphere.
/// Validates the spec first (where = "sample"). `report` may be null.
Sample generate_sample(const PackingSpec& spec, GenerationReport* report = nullptr);

/// The low 21 bits of v with two zero bits inserted after each: spread_bits(x) | spread_bits(y) <<
/// 1 | spread_bits(z) << 2 is the Morton (Z-order) code of the cell (x, y, z).
std::uint64_t spread_bits(std::uint64_t v);

/// Reorders the spheres of `s` along the Morton curve described above (stable for equal codes).
void sort_along_morton_curve(Sample& s);

/// A uniform double in [0, 1) from the top 53 bits of one draw (independent of the standard
/// library's distributions, so the sequence is the same everywhere).
inline double uniform01(std::uint64_t draw) { return double(draw >> 11) * 0x1.0p-53; }

}  // namespace satdem::sample
