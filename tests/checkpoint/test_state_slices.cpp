// Checkpoints by slices (run/state_slices.hpp) in one process: the parts of a running state,
// each encoded as a slice and put together again, are the whole state to the bit; the files of a
// checkpoint written by slices read back whole; damaged slices are refused with the file's name.
// Over MPI ranks: tests/parallel/test_decomposed_mpi.cpp and tests/scenario/mpi_run.sh.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "../parallel/decomposed_fixture.hpp"
#include "core/error.hpp"
#include "io/checkpoint.hpp"
#include "run/state_slices.hpp"

using namespace satdem;
using namespace satdem::testing;
namespace fs = std::filesystem;

namespace {

/// The compression's state after its steps (links broken, contacts touching), with an initial
/// link count per sphere that differs from sphere to sphere (it travels in the slices).
const Simulation& running_state() {
  static const Simulation whole = [] {
    Compression s = compression();
    for (std::size_t i = 0; i < s.whole.particles.size(); ++i)
      s.whole.particles.initial_links[i] = double(i % 13);
    run_whole(s);
    return s.whole;
  }();
  return whole;
}

double cutoff_of_compression() {
  static const double cutoff = compression().cutoff;
  return cutoff;
}

std::vector<StateSlice> slices_of(const Simulation& whole, int parts) {
  const parallel::Partition p = parallel::rcb_partition(whole.particles.position, parts);
  std::vector<StateSlice> slices;
  for (int r = 0; r < parts; ++r) {
    const LocalDomain d = make_local_domain_of_state(whole, p, r, cutoff_of_compression());
    slices.push_back(decode_slice(encode_slice(d, d.sim, whole.particles.size()),
                                  "part " + std::to_string(r), whole.particles.size()));
  }
  return slices;
}

template <class F>
std::string refusal(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(accepted)";
}

}  // namespace

TEST(StateSlices, PartsPutTogetherAreTheWholeState) {
  const Simulation& whole = running_state();
  const std::size_t n = whole.particles.size();
  ASSERT_GT(whole.total_broken_links(), 0u);
  for (const int parts : {1, 2, 3, 4}) {
    std::vector<StateSlice> slices = slices_of(whole, parts);
    std::size_t partners = 0;
    for (const auto& s : slices) partners += s.partner.size();
    if (parts > 1) {
      EXPECT_GT(partners, 0u) << parts << " parts: interactions across the cuts";
    }
    const HeldState h = held_state_of(slices, false, "test");
    ASSERT_EQ(h.global.size(), n) << parts;
    for (std::size_t k = 0; k < n; ++k) {
      ASSERT_EQ(h.global[k], k);
      ASSERT_TRUE(h.owned[k]);
    }
    EXPECT_EQ(first_difference(h.particles, whole.particles), "") << parts << " parts";
    EXPECT_EQ(first_difference(h.links, whole.links), "") << parts << " parts";
    EXPECT_EQ(first_difference(h.contacts, whole.contacts), "") << parts << " parts";
  }
}

TEST(StateSlices, OneSliceHoldsItsPartnersPositions) {
  const Simulation& whole = running_state();
  std::vector<StateSlice> slices = slices_of(whole, 3);
  const StateSlice one = slices[1];
  std::vector<StateSlice> alone{slices[1]};
  const HeldState h = held_state_of(alone, false, "test");
  std::size_t owned = 0, partners = 0;
  for (std::size_t k = 0; k < h.global.size(); ++k) {
    const Vec3& x = h.particles.position[k];
    EXPECT_TRUE(same(x, whole.particles.position[h.global[k]])) << "sphere " << h.global[k];
    (h.owned[k] ? owned : partners) += 1;
  }
  EXPECT_EQ(owned, one.global.size());
  EXPECT_EQ(partners, one.partner.size());
  EXPECT_EQ(h.links.size(), one.link_pair.size());
  for (std::size_t j = 0; j < h.links.size(); ++j) {  // each link's first sphere owned here
    EXPECT_TRUE(h.owned[static_cast<std::size_t>(h.links.pair[j][0])]);
  }
}

TEST(StateSlices, DamagedSlicesAreRefused) {
  const Simulation& whole = running_state();
  const std::size_t n = whole.particles.size();
  std::vector<StateSlice> slices = slices_of(whole, 2);
  {  // a slice read twice
    std::vector<StateSlice> twice{slices[0], slices[1], slices[0]};
    EXPECT_NE(refusal([&] { held_state_of(twice, false, "ck"); }).find("is in two slices"),
              std::string::npos);
  }
  {  // a partner somewhere else than its sphere
    std::vector<StateSlice> moved = slices;
    ASSERT_FALSE(moved[0].partner.empty());
    moved[0].partner_position[0].x() += 1e-9;
    EXPECT_NE(refusal([&] { held_state_of(moved, false, "ck"); }).find("as another's partner"),
              std::string::npos);
  }
  {  // the projectile's springs missing from an impact's slice
    std::vector<StateSlice> copy = slices;
    EXPECT_NE(refusal([&] { held_state_of(copy, true, "ck"); }).find("lacks the projectile"),
              std::string::npos);
  }
  // the bytes: a slice's fields after its header (32 bytes) and its section's name and size
  const parallel::Partition p = parallel::rcb_partition(whole.particles.position, 2);
  const LocalDomain d = make_local_domain_of_state(whole, p, 0, cutoff_of_compression());
  const std::string good = encode_slice(d, d.sim, n);
  constexpr std::size_t kFields = io::kCheckpointHeaderSize + 4 + 5 + 8;
  auto patched = [&](std::size_t offset, std::uint64_t value) {
    std::string b = good;
    std::memcpy(b.data() + offset, &value, sizeof value);
    const std::uint64_t h = io::fnv1a64(std::string_view(b).substr(io::kCheckpointHeaderSize));
    std::memcpy(b.data() + 24, &h, sizeof h);  // the checksum made right: the reader must look
    return b;
  };
  EXPECT_NO_THROW(decode_slice(good, "s", n));
  EXPECT_NO_THROW(decode_slice(good, "s", 0));  // its own count
  EXPECT_NE(refusal([&] { decode_slice(good, "s", n + 1); }).find("the manifest says"),
            std::string::npos);
  EXPECT_NE(refusal([&] {
              decode_slice(patched(kFields, 0), "s", 0);
            }).find("a slice of a run of 0 spheres"),
            std::string::npos);
  // the first sphere's index past the run's count, or after the second's
  EXPECT_NE(refusal([&] {
              decode_slice(patched(kFields + 16, n + 5), "s", n);
            }).find("slice sphere 0 is sphere"),
            std::string::npos);
  std::uint64_t second = 0;
  std::memcpy(&second, good.data() + kFields + 24, sizeof second);
  EXPECT_NE(
      refusal([&] { decode_slice(patched(kFields + 16, second), "s", n); }).find("out of order"),
      std::string::npos);
  {  // a byte changed without its checksum
    std::string b = good;
    b[b.size() / 2] ^= 1;
    EXPECT_NE(refusal([&] { decode_slice(b, "s.satdem-slice", n); }).find("s.satdem-slice"),
              std::string::npos);
  }
  EXPECT_NE(
      refusal([&] { decode_slice(good.substr(0, good.size() - 9), "s", n); }).find("s: truncated"),
      std::string::npos);
}

// A checkpoint written by slices through the collective writer on a one-rank communicator (every
// rank count runs this code; the MPI tests and mpi_run.sh run it on several): read back whole, the
// folders alternate and the older is removed; a damaged or foreign slice is refused by name.
TEST(StateSlices, FilesOfACheckpointBySlices) {
  const Simulation& whole = running_state();
  const std::size_t n = whole.particles.size();
  const fs::path dir = fs::temp_directory_path() / "satdem_state_slices_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path file = dir / "state.satdem-ckpt";
  const parallel::Comm one = parallel::Comm::single();
  const parallel::Partition p = parallel::rcb_partition(whole.particles.position, 1);
  const LocalDomain d = make_local_domain_of_state(whole, p, 0, cutoff_of_compression());
  ScenarioSource source;
  source.text = "# a scenario's text";
  RunState st;
  st.summary = {{"spheres", n}};
  const LabTest::State test;
  save_state_by_slices(file, source, d, d.sim, test, st, one);
  EXPECT_TRUE(fs::is_directory(slices_folder(file, 0)));
  EXPECT_FALSE(fs::exists(slices_folder(file, 1)));
  {
    const DecodedState back = read_state(file);
    ASSERT_TRUE(back.slices.has_value());
    EXPECT_EQ(back.slices->spheres, n);
    EXPECT_EQ(back.source.text, source.text);
    EXPECT_EQ(first_difference(back.sim.particles, whole.particles), "");
    EXPECT_EQ(first_difference(back.sim.links, whole.links), "");
    EXPECT_EQ(first_difference(back.sim.contacts, whole.contacts), "");
    EXPECT_EQ(back.sim.total_broken_links(), whole.total_broken_links());
    EXPECT_EQ(back.sim.step_count, whole.step_count);
    EXPECT_FALSE(back.sim.neighbor_state().valid);
  }
  const std::string first_slice =
      io::read_checkpoint_file(slices_folder(file, 0) / "slice-00000.satdem-slice");
  save_state_by_slices(file, source, d, d.sim, test, st, one);  // the next one: the other folder
  EXPECT_FALSE(fs::exists(slices_folder(file, 0)));
  const fs::path slice = slices_folder(file, 1) / "slice-00000.satdem-slice";
  ASSERT_TRUE(fs::exists(slice));
  EXPECT_NO_THROW(read_state(file));
  {  // a slice of another checkpoint (its manifest's checksum differs)
    std::string other = first_slice;
    other[other.size() - 1] ^= 1;  // another state
    const std::uint64_t h = io::fnv1a64(std::string_view(other).substr(io::kCheckpointHeaderSize));
    std::memcpy(other.data() + 24, &h, sizeof h);
    const std::string kept = io::read_checkpoint_file(slice);
    std::ofstream(slice, std::ios::binary) << other;
    const std::string why = refusal([&] { read_state(file); });
    EXPECT_NE(why.find("not the slice the checkpoint"), std::string::npos) << why;
    EXPECT_NE(why.find(slice.string()), std::string::npos) << why;
    std::ofstream(slice, std::ios::binary) << kept;
  }
  {  // a slice missing
    fs::rename(slice, dir / "elsewhere");
    const std::string why = refusal([&] { read_state(file); });
    EXPECT_NE(why.find(slice.string() + ": missing"), std::string::npos) << why;
    EXPECT_NE(refusal([&] { validate_checkpoint_file(file); }).find(": missing"),
              std::string::npos);
    fs::rename(dir / "elsewhere", slice);
  }
  EXPECT_EQ(validate_checkpoint_file(file), st.steps);  // satdem resume --check
  {  // a crash after a manifest's rename left the older folder: the next save writes over that
     // one, never into the folder the manifest names
    fs::create_directories(slices_folder(file, 0));
    std::ofstream(slices_folder(file, 0) / "slice-00000.satdem-slice") << "a stale slice";
    save_state_by_slices(file, source, d, d.sim, test, st, one);
    EXPECT_FALSE(fs::exists(slices_folder(file, 1)));
    EXPECT_NO_THROW(read_state(file));
    save_state_by_slices(file, source, d, d.sim, test, st, one);  // and back to the other
    EXPECT_FALSE(fs::exists(slices_folder(file, 0)));
    EXPECT_TRUE(fs::exists(slices_folder(file, 1)));
  }
  {  // the manifest's sphere count against its summary
    RunState wrong = st;
    wrong.summary = {{"spheres", n + 1}};
    save_state_by_slices(file, source, d, d.sim, test, wrong, one);
    EXPECT_NE(refusal([&] { read_state(file); }).find("its summary says"), std::string::npos);
  }
  // the folders go with the checkpoint (a run started again with --force)
  remove_checkpoint(file);
  EXPECT_FALSE(fs::exists(file));
  EXPECT_FALSE(fs::exists(slices_folder(file, 0)));
  EXPECT_FALSE(fs::exists(slices_folder(file, 1)));
  fs::remove_all(dir);
}
