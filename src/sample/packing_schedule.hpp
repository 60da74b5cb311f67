// The growth schedule and FIRE's settings of the packing generators (generator.cpp, the whole
// sample on one process; packing_over_ranks.cpp, the packing by cells over any number of ranks):
// one set of numbers for both, so that they relax a packing the same way.
#pragma once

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

}  // namespace satdem::sample::packing
