// The packing by cells (sample/packing_over_ranks.hpp), on the ranks this test runs on (one in
// satdem_parallel_tests; 1, 2 and 4 in satdem_mpi_tests, ctest Mpi.Ranks1/2/4): the same spheres
// to the bit as the packing made by this process alone (Comm::single(), beside it), the
// statistics of compute_statistics() of the gathered whole, a packing that meets the
// specification, and a file written by slices that is save_sample()'s to the byte.
#include <gtest/gtest.h>

#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "parallel/comm.hpp"
#include "sample/interaction_radius.hpp"
#include "sample/packing_over_ranks.hpp"
#include "sample/sample_file.hpp"
#include "sample/sample_file_over_ranks.hpp"
#include "sample/statistics.hpp"

using namespace satdem;
using sample::CellPacking;
using sample::CellPackingOptions;
using sample::PackingSpec;
using sample::SampleSlice;

namespace {

bool identical_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// A box of 8 x 8 x 8 cells (2,499 spheres of the default radii): each rank of four holds 128
/// cells, and its ghosts come from several others. (Its relaxation converges in 4,375
/// iterations; a thinner box, 7 x 7 x 6 cells, took 33,620 to stall at 1e-3, with four
/// collectives per iteration that an oversubscribed machine makes slow.)
PackingSpec small_spec() {
  PackingSpec p;
  p.size = {0.08, 0.08, 0.08};
  p.seed = 1;
  return p;
}

/// small_spec()'s packing made by this process alone, and over the ranks, each made once per
/// process and shared by the tests that read it (they compare and measure it, and change nothing;
/// under the sanitizers a packing takes some 17 s). Every rank runs the tests in the same order,
/// so the ranks make the packing over the ranks together, in the first test that asks for it.
const CellPacking& small_alone() {
  static const CellPacking p =
      sample::generate_by_cells(small_spec(), {}, parallel::Comm::single());
  return p;
}
const CellPacking& small_over_ranks() {
  static const CellPacking p = sample::generate_by_cells(small_spec(), {}, parallel::Comm::world());
  return p;
}

/// Every rank's slice, in global order, on every rank.
sample::Sample gather_slices(const SampleSlice& slice, const parallel::Comm& comm) {
  std::vector<double> mine;
  for (std::size_t k = 0; k < slice.radii.size(); ++k) {
    for (int a = 0; a < 3; ++a) mine.push_back(slice.centers[k][a]);
    mine.push_back(slice.radii[k]);
  }
  const std::vector<double> all = comm.all_gather(mine);
  sample::Sample s;
  s.box_lo = slice.box_lo;
  s.box_hi = slice.box_hi;
  s.seed = slice.seed;
  s.interaction_radius = slice.interaction_radius;
  for (std::size_t k = 0; k + 3 < all.size(); k += 4) {
    s.centers.emplace_back(all[k], all[k + 1], all[k + 2]);
    s.radii.push_back(all[k + 3]);
  }
  return s;
}

void expect_same_samples(const sample::Sample& a, const sample::Sample& b) {
  ASSERT_EQ(a.radii.size(), b.radii.size());
  EXPECT_TRUE(identical_bits(a.interaction_radius, b.interaction_radius));
  for (std::size_t i = 0; i < a.radii.size(); ++i) {
    ASSERT_TRUE(identical_bits(a.radii[i], b.radii[i])) << "sphere " << i;
    for (int c = 0; c < 3; ++c)
      ASSERT_TRUE(identical_bits(a.centers[i][c], b.centers[i][c]))
          << "sphere " << i << " axis " << c;
  }
}

}  // namespace

TEST(PackingByCells, SameSpheresOnAnyNumberOfRanks) {
  const parallel::Comm comm = parallel::Comm::world();
  const CellPacking& alone = small_alone();
  const CellPacking& over = small_over_ranks();
  // the slices are contiguous runs of the order, in rank order
  const std::vector<double> firsts = comm.all_gather(std::vector<double>{double(over.slice.first)});
  const std::vector<double> sizes =
      comm.all_gather(std::vector<double>{double(over.slice.radii.size())});
  double next = 0;
  for (std::size_t q = 0; q < firsts.size(); ++q) {
    EXPECT_EQ(firsts[q], next) << "rank " << q;
    next += sizes[q];
  }
  EXPECT_EQ(double(over.slice.total), next);
  expect_same_samples(gather_slices(over.slice, comm), sample::whole_sample_of(alone.slice));
  // every figure of the run, to the bit
  EXPECT_EQ(sample::to_json(over.statistics).dump(), sample::to_json(alone.statistics).dump());
  EXPECT_EQ(over.report.relaxation_iterations, alone.report.relaxation_iterations);
  EXPECT_EQ(over.report.growth_stages, alone.report.growth_stages);
  EXPECT_EQ(over.report.neighbor_rebuilds, alone.report.neighbor_rebuilds);
}

TEST(PackingByCells, CylinderKeptAndNumberedAgainAlike) {
  const parallel::Comm comm = parallel::Comm::world();
  CellPackingOptions o;
  o.cylinder = true;
  o.interaction_radius = 1.4;  // given, not searched
  const PackingSpec spec = small_spec();
  const CellPacking alone = sample::generate_by_cells(spec, o, parallel::Comm::single());
  const CellPacking over = sample::generate_by_cells(spec, o, comm);
  const sample::Sample whole = gather_slices(over.slice, comm);
  expect_same_samples(whole, sample::whole_sample_of(alone.slice));
  EXPECT_EQ(whole.interaction_radius, 1.4);
  // exactly the box packing's spheres whose centre lies in the cylinder, in their order (the
  // cylinder is cut from the relaxed, clamped box; I_r does not move a sphere)
  const sample::Sample box = sample::whole_sample_of(small_alone().slice);
  const double half = 0.5 * spec.size[0];
  std::vector<std::size_t> inside;
  for (std::size_t i = 0; i < box.centers.size(); ++i)
    if (!(std::hypot(box.centers[i][0] - half, box.centers[i][1] - half) > half))
      inside.push_back(i);
  ASSERT_EQ(whole.radii.size(), inside.size());
  for (std::size_t k = 0; k < inside.size(); ++k) {
    ASSERT_TRUE(identical_bits(whole.radii[k], box.radii[inside[k]])) << k;
    ASSERT_EQ(whole.centers[k], box.centers[inside[k]]) << k;
  }
  EXPECT_EQ(sample::to_json(over.statistics).dump(), sample::to_json(alone.statistics).dump());
}

// The statistics over the ranks against compute_statistics() of the gathered sample: counts,
// histograms, extrema, I_r and the KS distance are the same numbers (the same terms, compared or
// counted); the volumes, the mean radius and the fabric are exact sums in both (since
// 2026-12-21; compute_statistics summed in index order before, within 1e-11), so every figure is
// the same to the bit, and so is the summary's JSON.
TEST(PackingByCells, StatisticsAreThoseOfTheWholeSample) {
  const parallel::Comm comm = parallel::Comm::world();
  const PackingSpec spec = small_spec();
  const CellPacking& over = small_over_ranks();
  const sample::Sample whole = gather_slices(over.slice, comm);
  EXPECT_TRUE(identical_bits(whole.interaction_radius,
                             sample::find_interaction_radius(whole, spec.target_links_per_sphere)));
  const sample::SampleStatistics& a = over.statistics;
  const sample::SampleStatistics b = sample::compute_statistics(whole);
  EXPECT_EQ(a.spheres, b.spheres);
  EXPECT_EQ(a.links, b.links);
  EXPECT_EQ(a.contacts, b.contacts);
  EXPECT_EQ(a.coordination, b.coordination);
  EXPECT_EQ(a.diameters.counts, b.diameters.counts);
  EXPECT_EQ(a.polar_deg.counts, b.polar_deg.counts);
  EXPECT_EQ(a.azimuth_deg.counts, b.azimuth_deg.counts);
  EXPECT_EQ(a.polar_deg.expected, b.polar_deg.expected);
  EXPECT_TRUE(identical_bits(a.r_min, b.r_min));
  EXPECT_TRUE(identical_bits(a.r_max, b.r_max));
  EXPECT_TRUE(identical_bits(a.max_overlap, b.max_overlap));
  EXPECT_TRUE(identical_bits(a.polar_ks_distance, b.polar_ks_distance));
  EXPECT_TRUE(identical_bits(a.links_per_sphere, b.links_per_sphere));
  EXPECT_TRUE(identical_bits(a.sphere_volume, b.sphere_volume));
  EXPECT_TRUE(identical_bits(a.r_mean, b.r_mean));
  for (int p = 0; p < 3; ++p)
    for (int q = 0; q < 3; ++q) EXPECT_TRUE(identical_bits(a.fabric(p, q), b.fabric(p, q)));
  EXPECT_TRUE(identical_bits(a.anisotropy, b.anisotropy));
  EXPECT_EQ(sample::to_json(a).dump(), sample::to_json(b).dump());
}

// What the specification asks of any packing (MODEL.md 1), as Generator.DefaultSample... asks of
// the whole-sample generator, on the default box (3,300 spheres). The
// compacity: each cell's draws stop within half a sphere of its
// target, so the whole is within cells x v_max / 2 of it (v_max the largest sphere's volume).
TEST(PackingByCells, MeetsTheSpecification) {
  const parallel::Comm comm = parallel::Comm::world();
  const PackingSpec spec;
  const CellPacking p = sample::generate_by_cells(spec, {}, comm);
  const sample::SampleStatistics& st = p.statistics;
  const double v_max = 4.0 / 3.0 * kPi * std::pow(spec.r_max, 3);
  EXPECT_NEAR(st.compacity, spec.compacity, v_max / 2 / spec.size.prod() * (1 + 1e-9));
  const sample::Sample whole = gather_slices(p.slice, comm);
  const double n = double(whole.radii.size());
  EXPECT_NEAR(st.r_mean, 0.5 * (spec.r_min + spec.r_max),
              4 * (spec.r_max - spec.r_min) / std::sqrt(12 * n));
  std::vector<double> u;
  for (const double r : whole.radii) u.push_back((r - spec.r_min) / (spec.r_max - spec.r_min));
  std::sort(u.begin(), u.end());
  double ks = 0;
  for (std::size_t k = 0; k < u.size(); ++k)
    ks = std::max({ks, double(k + 1) / n - u[k], u[k] - double(k) / n});
  EXPECT_LT(ks, 1.63 / std::sqrt(n));
  EXPECT_LT(st.max_overlap, 1e-4);  // the relaxation's 1e-5 of a radius, and the clamping
  EXPECT_GE(st.r_min, spec.r_min);
  EXPECT_LE(st.r_max, spec.r_max);
  // 12 links per sphere asked: I_r is the midpoint between the K-th and (K+1)-th pair, so the
  // count is K = 6 N to the pair (ties aside)
  EXPECT_NEAR(double(st.links), std::round(spec.target_links_per_sphere * st.spheres / 2), 1.0);
  for (std::size_t k = 0; k < p.slice.radii.size(); ++k)
    for (int a = 0; a < 3; ++a) {
      ASSERT_GE(p.slice.centers[k][a] - p.slice.radii[k], -1e-12);
      ASSERT_LE(p.slice.centers[k][a] + p.slice.radii[k], spec.size[a] + 1e-12);
    }
  // the seams between cells leave no preferred direction: Generator.DefaultSampleIsIsotropic's
  // bounds (0.05 leaves room for the faces' ordering, far below a real preferred direction's
  // 0.6-1; the KS distance far above the ~1/sqrt(L) noise, ~0.012 here)
  EXPECT_LT(st.anisotropy, 0.05) << "noise level " << st.anisotropy_random_level;
  EXPECT_LT(st.polar_ks_distance, 0.05);
  // another seed, another packing
  PackingSpec other = spec;
  other.seed = 2;
  const CellPacking b = sample::generate_by_cells(other, {}, comm);
  EXPECT_FALSE(p.slice.total == b.slice.total && !p.slice.radii.empty() &&
               identical_bits(p.slice.radii[0], b.slice.radii[0]));
}

TEST(PackingByCells, FileWrittenBySlicesIsSaveSamples) {
  const parallel::Comm comm = parallel::Comm::world();
  const CellPacking& p = small_over_ranks();
  const sample::Sample whole = gather_slices(p.slice, comm);
  // one folder for every rank (one job on one machine), named by rank 0's process
  const std::vector<double> pid = comm.all_gather(
      comm.rank() == 0 ? std::vector<double>{double(::getpid())} : std::vector<double>{});
  const auto dir = std::filesystem::temp_directory_path() /
                   ("satdem_packing_" + std::to_string(static_cast<long>(pid.at(0))));
  if (comm.rank() == 0) std::filesystem::create_directories(dir);
  comm.barrier();
  sample::save_sample_over_ranks(p.slice, dir / "by_slices.satdem", comm);
  if (comm.rank() == 0) {
    sample::save_sample(whole, dir / "whole.satdem");
    EXPECT_EQ(io::read_regular_file(dir / "by_slices.satdem", "sample"),
              io::read_regular_file(dir / "whole.satdem", "sample"));
    expect_same_samples(sample::load_sample(dir / "by_slices.satdem"), whole);
  }
  comm.barrier();
  // a folder that cannot be written: an InputError on every rank, nothing left behind
  EXPECT_THROW(sample::save_sample_over_ranks(p.slice, dir / "missing" / "s.satdem", comm),
               InputError);
  comm.barrier();
  if (comm.rank() == 0) {
    EXPECT_FALSE(std::filesystem::exists(dir / "missing"));
    std::filesystem::remove_all(dir);
  }
}

// A sample file read over the ranks (sample/sample_file_over_ranks.hpp): the slices, put
// together, are load_sample()'s spheres to the bit, contiguous in rank order; each defect gives
// load_sample()'s message on every rank (the checksum, a line that is not a sphere's, the count,
// a sphere outside the box, a truncated file, another kind of file, an empty line).
TEST(SampleFileOverRanks, SlicesAreTheFileAndDefectsTheSameMessages) {
  const parallel::Comm comm = parallel::Comm::world();
  namespace fs = std::filesystem;
  // one name per launch (the ranks of one mpiexec share its pid as their parent)
  const fs::path dir =
      fs::temp_directory_path() / ("satdem_sample_over_ranks_" + std::to_string(::getppid()) + "_" +
                                   std::to_string(comm.size()));
  sample::Sample smp = sample::whole_sample_of(small_alone().slice);
  const std::string good = sample::format_sample(smp);
  // the file with its checksum line made right again, so that the reader looks past it
  const auto mend = [](std::string text) {
    const std::size_t last = text.find_last_of('\n', text.size() - 2);
    text.resize(last + 1);
    return text + sample::format_sample_checksum(sample::fnv1a64(text));
  };
  const auto line_start = [&](std::size_t line) {  // 1-based
    std::size_t pos = 0;
    for (std::size_t k = 1; k < line; ++k) pos = good.find('\n', pos) + 1;
    return pos;
  };
  const std::size_t n = smp.radii.size(), middle = 7 + 2 * n / 3;  // a sphere line
  std::vector<std::pair<std::string, std::string>> files{{"good", good}};
  {
    std::string t = good;
    t[line_start(middle) + 3] = t[line_start(middle) + 3] == '1' ? '2' : '1';
    files.emplace_back("checksum", t);
    t = good;
    t.insert(line_start(middle), "0.01 zero 0.01 0.003\n");
    files.emplace_back("not_a_number", mend(t));
    t = good;
    t.insert(line_start(middle), "\n");
    files.emplace_back("empty_line", mend(t));
    t = good;
    t.replace(line_start(2), good.find('\n', line_start(2)) - line_start(2),
              "spheres " + std::to_string(n + 1));
    files.emplace_back("count", mend(t));
    t = good;
    t.insert(line_start(middle), "10 0.01 0.01 0.003\n");
    t.replace(line_start(2), good.find('\n', line_start(2)) - line_start(2),
              "spheres " + std::to_string(n + 1));
    files.emplace_back("outside", mend(t));
    files.emplace_back("truncated", good.substr(0, good.size() / 2));
    t = good;
    t[0] = 'S';
    files.emplace_back("magic", mend(t));
  }
  if (comm.rank() == 0) {
    fs::create_directories(dir);
    for (const auto& [name, text] : files) io::write_file_atomic(dir / (name + ".satdem"), text);
  }
  comm.barrier();
  for (const auto& [name, text] : files) {
    const fs::path path = dir / (name + ".satdem");
    std::string whole_error, over_error;
    sample::Sample whole;
    try {
      whole = sample::load_sample(path);
    } catch (const InputError& e) {
      whole_error = e.what();
    }
    SampleSlice slice;
    try {
      slice = sample::read_sample_over_ranks(path, comm);
    } catch (const InputError& e) {
      over_error = e.what();
    }
    EXPECT_EQ(over_error, whole_error) << name;
    if (name == "good") {
      ASSERT_EQ(over_error, "");
      EXPECT_EQ(slice.total, n);
      EXPECT_EQ(slice.seed, whole.seed);
      EXPECT_TRUE(identical_bits(slice.interaction_radius, whole.interaction_radius));
      for (int a = 0; a < 3; ++a) {
        EXPECT_TRUE(identical_bits(slice.box_lo[a], whole.box_lo[a]));
        EXPECT_TRUE(identical_bits(slice.box_hi[a], whole.box_hi[a]));
      }
      // contiguous in rank order: each rank's first is the count before it
      const double mine[2] = {double(slice.first), double(slice.radii.size())};
      const std::vector<double> all = comm.all_gather(mine);
      double before = 0;
      for (std::size_t r = 0; r < all.size(); r += 2) {
        EXPECT_EQ(all[r], before) << "rank " << r / 2;
        before += all[r + 1];
      }
      if (comm.size() > 1) {
        EXPECT_LT(slice.radii.size(), n) << "every rank reads a share";
      }
      expect_same_samples(gather_slices(slice, comm), whole);
    } else {
      EXPECT_NE(over_error, "") << name;
    }
  }
  comm.barrier();
  if (comm.rank() == 0) fs::remove_all(dir);
}

// A sample file read and measured by slices (read_sample_over_ranks() then measure_slices(), what
// `satdem run` does with sample.file on any number of ranks) against what one process makes of
// the file whole, computed here from the sample layer's own functions (build_sample()'s steps):
// load_sample(), the cylinder cut by the formula of the impact test's target, then
// find_interaction_radius() and compute_statistics(). The file is the whole-sample generator's
// (its order is the generator's, not a spatial one, so the slices are scattered in space) moved
// to a box that does not start at the origin. With and without the cylinder, I_r found or given:
// the same spheres in the same order, the same I_r and statistics to the bit, and slices that
// are contiguous runs of the new order.
TEST(SampleFileOverRanks, MeasuredSlicesAreTheWholeFilesSample) {
  const parallel::Comm comm = parallel::Comm::world();
  namespace fs = std::filesystem;
  const fs::path dir =
      fs::temp_directory_path() /
      ("satdem_measure_slices_" + std::to_string(::getppid()) + "_" + std::to_string(comm.size()));
  const fs::path file = dir / "moved.satdem";
  PackingSpec spec = small_spec();
  spec.size = {0.06, 0.05, 0.07};  // not a cube: the cylinder's radius is the smaller half-width
  spec.compacity = 0.5;            // the whole generator jams at 0.6 in a box this small
  if (comm.rank() == 0) {
    sample::Sample smp = sample::generate_sample(spec);
    const Vec3 lo(0.013, -0.021, 0.0052);
    for (Vec3& x : smp.centers) x += lo;
    smp.box_lo += lo;
    smp.box_hi += lo;
    fs::create_directories(dir);
    sample::save_sample(smp, file);
  }
  comm.barrier();
  const sample::Sample read = sample::load_sample(file);
  struct Case {
    bool cylinder;
    double interaction_radius;
  };
  for (const Case c : {Case{false, 0.0}, Case{true, 0.0}, Case{true, 1.35}}) {
    SCOPED_TRACE(::testing::Message()
                 << "cylinder " << c.cylinder << ", I_r " << c.interaction_radius);
    sample::Sample ref = read;
    if (c.cylinder) {
      const double cx = 0.5 * (ref.box_lo[0] + ref.box_hi[0]);
      const double cy = 0.5 * (ref.box_lo[1] + ref.box_hi[1]);
      const double half =
          0.5 * std::min(ref.box_hi[0] - ref.box_lo[0], ref.box_hi[1] - ref.box_lo[1]);
      std::vector<Vec3> x;
      std::vector<double> r;
      for (std::size_t i = 0; i < ref.radii.size(); ++i)
        if (std::hypot(ref.centers[i][0] - cx, ref.centers[i][1] - cy) <= half)
          x.push_back(ref.centers[i]), r.push_back(ref.radii[i]);
      ASSERT_LT(r.size(), ref.radii.size());
      ASSERT_GT(r.size(), ref.radii.size() / 2);  // pi 25^2 / (60 x 50): 0.65 of this box
      ref.centers = std::move(x);
      ref.radii = std::move(r);
    }
    ref.interaction_radius = c.interaction_radius > 0 ? c.interaction_radius
                                                      : sample::find_interaction_radius(
                                                            ref, spec.target_links_per_sphere);
    CellPackingOptions o;
    o.cylinder = c.cylinder;
    o.interaction_radius = c.interaction_radius;
    const CellPacking m = sample::measure_slices(sample::read_sample_over_ranks(file, comm), o,
                                                 spec.target_links_per_sphere, comm);
    const sample::Sample whole = gather_slices(m.slice, comm);
    expect_same_samples(whole, ref);
    for (int a = 0; a < 3; ++a) {
      EXPECT_TRUE(identical_bits(whole.box_lo[a], read.box_lo[a]));
      EXPECT_TRUE(identical_bits(whole.box_hi[a], read.box_hi[a]));
    }
    EXPECT_EQ(m.slice.seed, read.seed);
    EXPECT_EQ(m.slice.total, ref.radii.size());
    EXPECT_EQ(sample::to_json(m.statistics).dump(),
              sample::to_json(sample::compute_statistics(ref)).dump());
    const double mine[2] = {double(m.slice.first), double(m.slice.radii.size())};
    const std::vector<double> all = comm.all_gather(mine);
    double before = 0;
    for (std::size_t q = 0; q < all.size(); q += 2) {
      EXPECT_EQ(all[q], before) << "rank " << q / 2;
      before += all[q + 1];
    }
    EXPECT_EQ(before, double(ref.radii.size()));
  }
  // links per sphere that no I_r reaches: the same InputError on every rank
  std::string error;
  try {
    sample::measure_slices(sample::read_sample_over_ranks(file, comm), {}, 1e4, comm);
  } catch (const InputError& e) {
    error = e.what();
  }
  std::string whole_error;
  try {
    sample::find_interaction_radius(read, 1e4);
  } catch (const InputError& e) {
    whole_error = e.what();
  }
  EXPECT_NE(error, "");
  EXPECT_EQ(error, whole_error);
  comm.barrier();
  if (comm.rank() == 0) fs::remove_all(dir);
}
