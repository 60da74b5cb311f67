#include "sample/sample_file.hpp"

#include "io/checkpoint.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <span>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "core/error.hpp"
#include "io/atomic_file.hpp"

namespace satdem::sample {

namespace {

constexpr std::string_view kMagic = "satdem-sample";
constexpr std::string_view kChecksumKey = "fnv1a64";
constexpr std::string_view kColumns = "# x_m y_m z_m radius_m";

// Centres may sit on the box faces up to this fraction of the largest box edge: the generator
// clamps x into [lo + r, hi - r], and (hi - r) + r can round one ulp above hi.
constexpr double kInsideTolerance = 1e-9;

// Lines of the content, without their '\n'; the last one must end with '\n' too.
struct Line {
  std::string_view text;
  std::size_t number;  // 1-based
};

std::vector<std::string_view> split_words(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && line[i] == ' ') ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ') ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

class Parser {
 public:
  explicit Parser(std::string_view name) : name_(name) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(fmt::format("{}: {}", name_, what));
  }
  [[noreturn]] void fail(std::size_t line, const std::string& what) const {
    throw InputError(fmt::format("{}:{}: {}", name_, line, what));
  }

  double number(std::string_view word, std::size_t line, std::string_view what) const {
    double v = 0;
    const auto [end, ec] = std::from_chars(word.data(), word.data() + word.size(), v);
    if (ec != std::errc() || end != word.data() + word.size())
      fail(line, fmt::format("{}: '{}' is not a number", what, word));
    if (!std::isfinite(v)) fail(line, fmt::format("{}: '{}' is not finite", what, word));
    return v;
  }

  std::uint64_t unsigned_integer(std::string_view word, std::size_t line,
                                 std::string_view what) const {
    std::uint64_t v = 0;
    const auto [end, ec] = std::from_chars(word.data(), word.data() + word.size(), v);
    if (ec != std::errc() || end != word.data() + word.size())
      fail(line, fmt::format("{}: '{}' is not an unsigned integer", what, word));
    return v;
  }

  // "key v1 v2 ..." with exactly `count` values.
  std::vector<std::string_view> keyed(const Line& line, std::string_view key,
                                      std::size_t count) const {
    auto words = split_words(line.text);
    if (words.empty() || words[0] != key)
      fail(line.number, fmt::format("expected header key '{}'", key));
    if (words.size() != count + 1)
      fail(line.number, fmt::format("'{}' needs {} value{}, found {}", key, count,
                                    count == 1 ? "" : "s", words.size() - 1));
    words.erase(words.begin());
    return words;
  }

  Vec3 vec3(const Line& line, std::string_view key) const {
    const auto w = keyed(line, key, 3);
    return {number(w[0], line.number, key), number(w[1], line.number, key),
            number(w[2], line.number, key)};
  }

 private:
  std::string_view name_;
};

void check_box(const Vec3& box_lo, const Vec3& box_hi, double interaction_radius,
               const auto& fail) {
  for (int a = 0; a < 3; ++a)
    if (!(std::isfinite(box_lo[a]) && std::isfinite(box_hi[a]) && box_hi[a] > box_lo[a]))
      fail(fmt::format("box_hi must exceed box_lo on every axis (axis {})", a));
  if (!(std::isfinite(interaction_radius) && interaction_radius >= 1))
    fail(fmt::format("interaction_radius = {} must be >= 1", interaction_radius));
}

// spheres numbered from `first`
void check_spheres(const Vec3& box_lo, const Vec3& box_hi, std::span<const Vec3> centers,
                   std::span<const double> radii, std::size_t first, const auto& fail) {
  if (centers.size() != radii.size()) fail("centres and radii differ in number");
  const double tol = kInsideTolerance * (box_hi - box_lo).maxCoeff();
  for (std::size_t i = 0; i < radii.size(); ++i) {
    const double r = radii[i];
    const Vec3& x = centers[i];
    if (!(std::isfinite(r) && r > 0))
      fail(fmt::format("sphere {}: radius {} must be > 0", first + i, r));
    if (!x.allFinite()) fail(fmt::format("sphere {}: centre is not finite", first + i));
    for (int a = 0; a < 3; ++a)
      if (x[a] - r < box_lo[a] - tol || x[a] + r > box_hi[a] + tol)
        fail(fmt::format("sphere {} (centre [{}, {}, {}], radius {}) is not inside the box",
                         first + i, x[0], x[1], x[2], r));
  }
}

void check_sample(const Sample& s, const auto& fail) {
  check_box(s.box_lo, s.box_hi, s.interaction_radius, fail);
  if (s.centers.size() != s.radii.size()) fail("centres and radii differ in number");
  if (s.radii.empty()) fail("the sample has no spheres");
  check_spheres(s.box_lo, s.box_hi, s.centers, s.radii, 0, fail);
}

}  // namespace

std::uint64_t fnv1a64(std::string_view bytes) { return io::fnv1a64(bytes); }

std::string format_sample_header(const Vec3& box_lo, const Vec3& box_hi, std::size_t spheres,
                                 std::uint64_t seed, double interaction_radius) {
  fmt::memory_buffer out;
  const auto line = std::back_inserter(out);
  // {} is fmt's shortest representation that reads back to the same double.
  fmt::format_to(line, "{} {}\n", kMagic, kSampleFormatVersion);
  fmt::format_to(line, "spheres {}\n", spheres);
  fmt::format_to(line, "box_lo {} {} {}\n", box_lo[0], box_lo[1], box_lo[2]);
  fmt::format_to(line, "box_hi {} {} {}\n", box_hi[0], box_hi[1], box_hi[2]);
  fmt::format_to(line, "seed {}\n", seed);
  fmt::format_to(line, "interaction_radius {}\n", interaction_radius);
  fmt::format_to(line, "{}\n", kColumns);
  return fmt::to_string(out);
}

std::string format_sphere_lines(std::span<const Vec3> centers, std::span<const double> radii) {
  fmt::memory_buffer out;
  const auto line = std::back_inserter(out);
  for (std::size_t i = 0; i < radii.size(); ++i)
    fmt::format_to(line, "{} {} {} {}\n", centers[i][0], centers[i][1], centers[i][2], radii[i]);
  return fmt::to_string(out);
}

std::string format_sample_checksum(std::uint64_t hash) {
  return fmt::format("{} {:016x}\n", kChecksumKey, hash);
}

void check_slice(const Vec3& box_lo, const Vec3& box_hi, double interaction_radius,
                 std::span<const Vec3> centers, std::span<const double> radii, std::size_t first) {
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("the sample would not load back: " + what);
  };
  check_box(box_lo, box_hi, interaction_radius, fail);
  check_spheres(box_lo, box_hi, centers, radii, first, fail);
}

std::string format_sample(const Sample& s) {
  std::string text =
      format_sample_header(s.box_lo, s.box_hi, s.radii.size(), s.seed, s.interaction_radius);
  text += format_sphere_lines(s.centers, s.radii);
  text += format_sample_checksum(fnv1a64(text));
  return text;
}

Sample parse_sample(std::string_view content, std::string_view name) {
  const Parser p(name);
  if (content.empty()) p.fail("the file is empty");

  // Magic and version first, so that a file of another kind or version says so.
  const std::size_t first_end = content.find('\n');
  const std::string_view first = content.substr(0, first_end);
  const auto magic = split_words(first);
  if (magic.empty() || magic[0] != kMagic)
    p.fail(1, fmt::format("not a satdem sample file (the first line must be '{} {}')", kMagic,
                          kSampleFormatVersion));
  if (magic.size() != 2) p.fail(1, fmt::format("the first line must be '{} <version>'", kMagic));
  std::uint64_t version = 0;
  {
    const auto [end, ec] =
        std::from_chars(magic[1].data(), magic[1].data() + magic[1].size(), version);
    if (ec != std::errc() || end != magic[1].data() + magic[1].size())
      p.fail(1, fmt::format("the version '{}' is not a number", magic[1]));
  }
  if (version != kSampleFormatVersion)
    p.fail(1, fmt::format("unsupported sample format version {} (this satdem reads version {})",
                          version, kSampleFormatVersion));

  // The checksum line closes the file and covers every byte before it.
  if (content.back() != '\n')
    p.fail("truncated: the file does not end with a complete checksum line");
  const std::size_t last_start = content.find_last_of('\n', content.size() - 2);
  if (last_start == std::string_view::npos) p.fail("truncated: no checksum line");
  const std::string_view body = content.substr(0, last_start + 1);
  const std::string_view last = content.substr(last_start + 1, content.size() - last_start - 2);
  const auto sum_words = split_words(last);
  if (sum_words.size() != 2 || sum_words[0] != kChecksumKey || sum_words[1].size() != 16)
    p.fail(fmt::format("truncated or damaged: the last line must be '{} <16 hex digits>'",
                       kChecksumKey));
  std::uint64_t stored = 0;
  // Lower-case only, so that no byte of the file can change without being noticed.
  if (sum_words[1].find_first_not_of("0123456789abcdef") != std::string_view::npos)
    p.fail(fmt::format("the checksum '{}' is not 16 lower-case hexadecimal digits", sum_words[1]));
  {
    const auto [end, ec] =
        std::from_chars(sum_words[1].data(), sum_words[1].data() + sum_words[1].size(), stored, 16);
    if (ec != std::errc() || end != sum_words[1].data() + sum_words[1].size())
      p.fail(fmt::format("the checksum '{}' is not hexadecimal", sum_words[1]));
  }
  const std::uint64_t actual = fnv1a64(body);
  if (stored != actual)
    p.fail(
        fmt::format("checksum mismatch (stored {:016x}, content gives {:016x}): the file is "
                    "corrupted or was edited",
                    stored, actual));

  std::vector<Line> lines;
  {
    std::size_t pos = 0, number = 1;
    while (pos < body.size()) {
      const std::size_t end = body.find('\n', pos);
      lines.push_back({body.substr(pos, end - pos), number++});
      pos = end + 1;
    }
  }
  constexpr std::size_t kHeader = 7;  // magic, spheres, box_lo, box_hi, seed, I_r, columns
  if (lines.size() < kHeader) p.fail("truncated: the header is incomplete");

  Sample s;
  const auto count_word = p.keyed(lines[1], "spheres", 1);
  const std::uint64_t count = p.unsigned_integer(count_word[0], lines[1].number, "spheres");
  s.box_lo = p.vec3(lines[2], "box_lo");
  s.box_hi = p.vec3(lines[3], "box_hi");
  s.seed = p.unsigned_integer(p.keyed(lines[4], "seed", 1)[0], lines[4].number, "seed");
  s.interaction_radius = p.number(p.keyed(lines[5], "interaction_radius", 1)[0], lines[5].number,
                                  "interaction_radius");
  if (lines[6].text != kColumns)
    p.fail(lines[6].number, fmt::format("expected the column line '{}'", kColumns));
  const std::size_t found = lines.size() - kHeader;
  if (count > static_cast<std::uint64_t>(std::numeric_limits<Index>::max()) || count != found)
    p.fail(lines[1].number,
           fmt::format("declares {} spheres but the file has {} sphere lines", count, found));

  s.centers.resize(found);
  s.radii.resize(found);
  for (std::size_t i = 0; i < found; ++i) {
    const Line& line = lines[kHeader + i];
    const auto w = split_words(line.text);
    if (w.size() != 4)
      p.fail(line.number,
             fmt::format("a sphere line needs 4 numbers (x y z r), found {}", w.size()));
    for (int a = 0; a < 3; ++a) s.centers[i][a] = p.number(w[a], line.number, "centre");
    s.radii[i] = p.number(w[3], line.number, "radius");
  }
  check_sample(s, [&](const std::string& what) { p.fail(what); });
  return s;
}

void save_sample(const Sample& s, const std::filesystem::path& path) {
  check_sample(s, [](const std::string& what) {
    throw std::invalid_argument("save_sample: the sample would not load back: " + what);
  });
  try {
    io::write_file_atomic(path, format_sample(s));
  } catch (const std::runtime_error& e) {
    throw InputError(e.what());
  }
}

Sample load_sample(const std::filesystem::path& path) {
  return parse_sample(io::read_regular_file(path, "sample file"), path.string());
}

}  // namespace satdem::sample
