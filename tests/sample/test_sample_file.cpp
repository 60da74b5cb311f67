#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "sample/generator.hpp"
#include "sample/sample_cache.hpp"
#include "sample/sample_file.hpp"

using namespace satdem;
namespace fs = std::filesystem;

namespace {

sample::Sample small_sample() {
  sample::PackingSpec spec;
  spec.size = {0.03, 0.03, 0.03};
  spec.compacity = 0.5;  // reachable in so small a box (see test_generator.cpp)
  spec.seed = 77;
  return sample::generate_sample(spec);
}

fs::path temp_path(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("satdem_sample_tests_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream b;
  b << in.rdbuf();
  return b.str();
}

void write(const fs::path& p, const std::string& content) {
  std::ofstream(p, std::ios::binary) << content;
}

// Loads `content` from a file and expects an InputError mentioning the file and `what`.
void expect_refused(const std::string& content, const std::string& what) {
  const fs::path p = temp_path("bad.sample");
  write(p, content);
  try {
    sample::load_sample(p);
    FAIL() << "accepted a file that should say: " << what;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(p.string()), std::string::npos) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
  }
}

// Rewrites the checksum so that a deliberate edit of the body is seen by the later checks.
std::string reseal(std::string content) {
  const std::size_t last = content.find_last_of('\n', content.size() - 2);
  content.resize(last + 1);
  char sum[40];
  std::snprintf(sum, sizeof sum, "fnv1a64 %016llx\n",
                static_cast<unsigned long long>(sample::fnv1a64(content)));
  return content + sum;
}

}  // namespace

TEST(SampleFile, RoundTripIsExact) {
  sample::Sample s = small_sample();
  s.seed = 18446744073709551615ULL;  // the largest seed survives too
  s.interaction_radius = 1.0 / 3.0 + 1;
  const fs::path p = temp_path("round.sample");
  sample::save_sample(s, p);
  const sample::Sample t = sample::load_sample(p);
  EXPECT_EQ(t.box_lo, s.box_lo);
  EXPECT_EQ(t.box_hi, s.box_hi);
  EXPECT_EQ(t.centers, s.centers);  // bitwise equal doubles
  EXPECT_EQ(t.radii, s.radii);
  EXPECT_EQ(t.seed, s.seed);
  EXPECT_EQ(t.interaction_radius, s.interaction_radius);
  // Saving the loaded sample gives the same bytes.
  EXPECT_EQ(sample::format_sample(t), read(p));
}

TEST(SampleFile, FnvMatchesKnownValues) {
  // Published FNV-1a 64 test vectors.
  EXPECT_EQ(sample::fnv1a64(""), 0xcbf29ce484222325ULL);
  EXPECT_EQ(sample::fnv1a64("a"), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(sample::fnv1a64("foobar"), 0x85944171f73967e8ULL);
}

TEST(SampleFile, CorruptedByteIsRefused) {
  const std::string good = sample::format_sample(small_sample());
  // Flip one digit in the middle of the sphere lines.
  std::string bad = good;
  std::size_t pos = bad.size() / 2;
  while (!std::isdigit(static_cast<unsigned char>(bad[pos]))) ++pos;
  bad[pos] = bad[pos] == '5' ? '6' : '5';
  expect_refused(bad, "checksum mismatch");
}

TEST(SampleFile, TruncatedFileIsRefused) {
  const std::string good = sample::format_sample(small_sample());
  expect_refused(good.substr(0, good.size() / 2), "truncated");
  expect_refused(good.substr(0, good.size() - 1), "truncated");
  // A file cut exactly at a line end loses its checksum line.
  const std::size_t cut = good.find_last_of('\n', good.size() - 2);
  expect_refused(good.substr(0, cut + 1), "truncated");
  expect_refused("", "empty");
}

TEST(SampleFile, WrongMagicIsRefused) {
  std::string bad = sample::format_sample(small_sample());
  bad[0] = 'S';
  expect_refused(bad, "not a satdem sample file");
  expect_refused("PK\x03\x04 binary junk\n", "not a satdem sample file");
}

TEST(SampleFile, WrongVersionIsRefused) {
  std::string bad = sample::format_sample(small_sample());
  bad.replace(0, 15, "satdem-sample 2");
  expect_refused(bad, "unsupported sample format version 2");
  bad.replace(0, 15, "satdem-sample x");
  expect_refused(bad, "version 'x' is not a number");
}

TEST(SampleFile, ContentDefectsBehindAValidChecksumAreRefused) {
  const std::string good = sample::format_sample(small_sample());
  auto replace_line = [&](std::size_t index, const std::string& text) {
    std::string s = good;
    std::size_t start = 0;
    for (std::size_t i = 0; i < index; ++i) start = s.find('\n', start) + 1;
    s.replace(start, s.find('\n', start) - start, text);
    return reseal(s);
  };
  expect_refused(replace_line(1, "spheres 3"), "declares 3 spheres");
  expect_refused(replace_line(1, "spheres -3"), "not an unsigned integer");
  expect_refused(replace_line(2, "box_lo 0 0"), "'box_lo' needs 3 values");
  expect_refused(replace_line(3, "box_hi 0.03 0.03 -1"), "box_hi must exceed box_lo");
  expect_refused(replace_line(5, "interaction_radius 0.5"), "interaction_radius");
  expect_refused(replace_line(5, "interaction_radius nan"), "not finite");
  expect_refused(replace_line(7, "0.01 0.01 0.01 -0.002"), "radius");
  expect_refused(replace_line(7, "0.01 0.01 inf 0.002"), "not finite");
  expect_refused(replace_line(7, "0.01 0.01 0.0 0.002"), "not inside the box");
  expect_refused(replace_line(7, "0.01 0.01 0.01"), "needs 4 numbers");
  expect_refused(replace_line(7, "0.01 0.01 0.01 2mm"), "not a number");
  expect_refused(replace_line(4, "sed 1"), "expected header key 'seed'");
}

TEST(SampleFile, MissingFileAndDirectoryAreInputErrors) {
  EXPECT_THROW(sample::load_sample(temp_path("does_not_exist.sample")), InputError);
  EXPECT_THROW(sample::load_sample(fs::temp_directory_path()), InputError);
}

TEST(SampleFile, EveryPrefixIsRefusedWithoutCrashing) {
  // A cheap stand-in for fuzzing: every prefix and every single-byte change of a small file
  // must give an InputError, never another exception or a crash.
  sample::Sample s;
  s.box_hi = {1, 1, 1};
  s.centers = {{0.5, 0.5, 0.5}, {0.2, 0.2, 0.2}};
  s.radii = {0.1, 0.1};
  s.interaction_radius = 1.5;
  const std::string good = sample::format_sample(s);
  for (std::size_t n = 0; n < good.size(); ++n)
    EXPECT_THROW(sample::parse_sample(good.substr(0, n), "prefix"), InputError) << n;
  for (std::size_t i = 0; i < good.size(); ++i) {
    std::string bad = good;
    bad[i] ^= 0x20;
    EXPECT_THROW(sample::parse_sample(bad, "flip"), InputError) << i;
  }
  EXPECT_NO_THROW(sample::parse_sample(good, "good"));
}

// The sample cache gives the generator's sample bit for bit, from a fresh entry and from one it
// wrote before; a damaged entry is replaced, and another spec has another entry.
TEST(SampleCache, GivesTheGeneratedSampleAndReplacesADamagedEntry) {
  sample::PackingSpec spec;
  spec.size = {0.03, 0.03, 0.03};
  spec.compacity = 0.5;
  spec.seed = 77;
  const fs::path dir = temp_path("cache");
  fs::remove_all(dir);
  const sample::Sample g = small_sample();  // the same spec, generated without the cache
  const fs::path entry = dir / sample::sample_cache_name(spec);
  for (int pass = 0; pass < 3; ++pass) {
    if (pass == 2) {  // a damaged entry: one byte changed, the checksum no longer matches
      std::string bytes = read(entry);
      bytes[bytes.size() / 2] ^= 1;
      std::ofstream(entry, std::ios::binary) << bytes;
    }
    const sample::Sample c = sample::cached_generate_sample(spec, dir);
    EXPECT_EQ(c.centers, g.centers) << "pass " << pass;  // bitwise equal doubles
    EXPECT_EQ(c.radii, g.radii) << "pass " << pass;
    EXPECT_EQ(c.box_lo, g.box_lo);
    EXPECT_EQ(c.box_hi, g.box_hi);
    EXPECT_EQ(c.seed, g.seed);
    ASSERT_TRUE(fs::exists(entry)) << "pass " << pass;
    EXPECT_NO_THROW(sample::load_sample(entry)) << "pass " << pass;
  }
  // the entry is what is read: another valid sample planted under this spec's name comes back
  sample::PackingSpec planted_spec = spec;
  planted_spec.seed = 78;
  const sample::Sample planted = sample::generate_sample(planted_spec);
  ASSERT_NE(planted.centers, g.centers);
  sample::save_sample(planted, entry);
  EXPECT_EQ(sample::cached_generate_sample(spec, dir).centers, planted.centers);
  sample::PackingSpec other = spec;
  other.seed = 78;
  EXPECT_NE(sample::sample_cache_name(other), sample::sample_cache_name(spec));
  other = spec;
  other.r_max = std::nextafter(spec.r_max, 1.0);  // one ulp is another packing
  EXPECT_NE(sample::sample_cache_name(other), sample::sample_cache_name(spec));
  // no folder: no cache, the same sample
  EXPECT_EQ(sample::cached_generate_sample(spec, fs::path()).centers, g.centers);
}
