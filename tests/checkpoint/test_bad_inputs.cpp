// Hostile input: every malformed sample file of tests/sample/bad is refused with its message
// (expected.txt), and every damaged checkpoint is refused by `satdem resume` with exit status 2,
// the file's name and what is wrong.
#include <fmt/format.h>

#include <cstring>
#include <fstream>

#include "checkpoint_helpers.hpp"
#include "core/error.hpp"
#include "io/checkpoint.hpp"
#include "sample/sample_file.hpp"

namespace fs = std::filesystem;
using namespace satdem;
using namespace satdem::testing;

TEST(BadSamples, EachIsRefusedWithItsMessage) {
  const fs::path dir = fs::path(SATDEM_TEST_DATA) / "sample" / "bad";
  std::ifstream index(dir / "expected.txt");
  std::string line;
  int count = 0;
  while (std::getline(index, line)) {
    if (line.empty() || line[0] == '#') continue;
    const auto bar = line.find(" | ");
    ASSERT_NE(bar, std::string::npos) << line;
    const fs::path file = dir / line.substr(0, bar);
    const std::string expected = line.substr(bar + 3);
    ASSERT_TRUE(fs::exists(file)) << file;
    ++count;
    try {
      sample::load_sample(file);
      ADD_FAILURE() << file.filename() << " was accepted";
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(expected), std::string::npos) << file.filename() << ": " << what;
      EXPECT_NE(what.find(file.string()), std::string::npos) << file.filename() << ": " << what;
    }
  }
  EXPECT_GE(count, 20);
  // and through the binary, with exit status 2
  const auto r = run_satdem("sample stats " + (dir / "negative_radius.satdem").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("radius -0.003 must be > 0"), std::string::npos) << r.output;
}

TEST(BadSamples, DeviceIsNotASampleFile) {
  try {
    sample::load_sample("/dev/zero");
    ADD_FAILURE() << "/dev/zero was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not a regular file"), std::string::npos) << e.what();
  }
}

namespace {

/// Rewrites the header checksum so that a damaged payload reaches the section reader.
std::string resign(std::string file) {
  const std::uint64_t sum = io::fnv1a64(std::string_view(file).substr(io::kCheckpointHeaderSize));
  std::memcpy(file.data() + 24, &sum, 8);
  return file;
}

}  // namespace

TEST(BadCheckpoints, EachIsRefusedWithWhatIsWrong) {
  const fs::path source = fresh_dir("bad_ckpt_source");
  auto r = run_satdem("run " + short_compression().string() + " --out " + source.string() +
                      " --quiet -j1 --checkpoint-every 1000");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string good = read_file(source / "checkpoint.satdem-ckpt");
  ASSERT_GT(good.size(), 1000u);
  struct Case {
    std::string name, bytes, message;
  };
  std::vector<Case> cases;
  std::string flipped = good;
  flipped[good.size() / 2] ^= 0x01;
  cases.push_back({"flipped_byte", flipped, "checksum mismatch"});
  cases.push_back({"truncated", good.substr(0, good.size() / 3),
                   "truncated: the header declares a payload of"});
  cases.push_back({"header_only", good.substr(0, 32), "truncated"});
  std::string magic = good;
  magic.replace(0, 8, "SATDEMCX");
  cases.push_back({"wrong_magic", magic, "not a satdem checkpoint (wrong magic"});
  std::string version = good;
  version[8] = static_cast<char>(io::kCheckpointVersion + 1);
  cases.push_back(
      {"wrong_version", version,
       fmt::format("unsupported checkpoint format version {}", io::kCheckpointVersion + 1)});
  cases.push_back({"sample_file_instead", read_file(source / "sample.satdem"), "wrong magic"});
  cases.push_back({"empty", "", "wrong magic"});
  // damage inside a section, behind a valid checksum: the sizes are checked field by field
  std::string cut = good;
  cut.resize(good.size() - 9);
  const std::uint64_t payload = cut.size() - io::kCheckpointHeaderSize;
  std::memcpy(cut.data() + 16, &payload, 8);
  cases.push_back({"resigned_truncated_section", resign(cut), "section 'lab_test': truncated"});
  std::string renamed = good;
  const auto pos = renamed.find("simulation");
  ASSERT_NE(pos, std::string::npos);
  renamed.replace(pos, 10, "simulatioN");
  cases.push_back({"resigned_missing_section", resign(renamed), "has no section 'simulation'"});
  for (const auto& c : cases) {
    const fs::path dir = fresh_dir("bad_ckpt_" + c.name);
    fs::create_directories(dir);
    {
      std::ofstream out(dir / "checkpoint.satdem-ckpt", std::ios::binary);
      out << c.bytes;
    }
    r = run_satdem("resume " + dir.string() + " --quiet");
    EXPECT_EQ(r.status, 2) << c.name << ": " << r.output;
    EXPECT_NE(r.output.find((dir / "checkpoint.satdem-ckpt").string()), std::string::npos)
        << c.name << ": " << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.name << ": " << r.output;
    EXPECT_FALSE(fs::exists(dir / "summary.json"))
        << c.name << ": a refused checkpoint must not start a run";
  }
}
