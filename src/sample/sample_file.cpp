#include "sample/sample_file.hpp"
#include "sample/sample_file_over_ranks.hpp"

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
#include "parallel/message.hpp"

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

namespace {

/// The header's seven lines and the checksum line of a sample file, checked as parse_sample()
/// checks them, from its first bytes (`head`) and its last (`tail`, ending the file of `size`
/// bytes); `body_start` the offset of the first sphere line, `body_end` of the checksum line.
struct Header {
  Sample s;  ///< box, seed, I_r; no spheres
  std::uint64_t count = 0, stored = 0;
  std::uint64_t body_start = 0, body_end = 0;
};

/// parse_sample()'s checks up to the checksum value (magic, version, the checksum line) and the
/// header's lines (after the checksum is compared: `after_checksum`).
Header read_header(std::string_view head, std::string_view tail, std::uint64_t size,
                   const Parser& p) {
  Header h;
  if (size == 0) p.fail("the file is empty");
  const std::size_t first_end = head.find('\n');
  const auto magic = split_words(head.substr(0, first_end));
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
  if (tail.back() != '\n') p.fail("truncated: the file does not end with a complete checksum line");
  const std::size_t last_start = tail.find_last_of('\n', tail.size() - 2);
  if (last_start == std::string_view::npos && tail.size() == size)
    p.fail("truncated: no checksum line");
  if (last_start == std::string_view::npos)
    p.fail(fmt::format("truncated or damaged: the last line must be '{} <16 hex digits>'",
                       kChecksumKey));
  h.body_end = size - tail.size() + last_start + 1;
  const std::string_view last = tail.substr(last_start + 1, tail.size() - last_start - 2);
  const auto sum_words = split_words(last);
  if (sum_words.size() != 2 || sum_words[0] != kChecksumKey || sum_words[1].size() != 16)
    p.fail(fmt::format("truncated or damaged: the last line must be '{} <16 hex digits>'",
                       kChecksumKey));
  if (sum_words[1].find_first_not_of("0123456789abcdef") != std::string_view::npos)
    p.fail(fmt::format("the checksum '{}' is not 16 lower-case hexadecimal digits", sum_words[1]));
  {
    const auto [end, ec] = std::from_chars(sum_words[1].data(),
                                           sum_words[1].data() + sum_words[1].size(), h.stored, 16);
    if (ec != std::errc() || end != sum_words[1].data() + sum_words[1].size())
      p.fail(fmt::format("the checksum '{}' is not hexadecimal", sum_words[1]));
  }
  return h;
}

constexpr std::size_t kHeaderLines = 7;  // magic, spheres, box_lo, box_hi, seed, I_r, columns

/// The header's keys (after the checksum matched), from `head` cut at body_end.
void read_header_keys(std::string_view head, Header& h, const Parser& p) {
  std::vector<Line> lines;
  std::size_t pos = 0, number = 1;
  while (pos < head.size() && lines.size() < kHeaderLines) {
    const std::size_t end = head.find('\n', pos);
    if (end == std::string_view::npos) break;
    lines.push_back({head.substr(pos, end - pos), number++});
    pos = end + 1;
  }
  if (lines.size() < kHeaderLines || pos > h.body_end)
    p.fail("truncated: the header is incomplete");
  h.body_start = pos;
  const auto count_word = p.keyed(lines[1], "spheres", 1);
  h.count = p.unsigned_integer(count_word[0], lines[1].number, "spheres");
  h.s.box_lo = p.vec3(lines[2], "box_lo");
  h.s.box_hi = p.vec3(lines[3], "box_hi");
  h.s.seed = p.unsigned_integer(p.keyed(lines[4], "seed", 1)[0], lines[4].number, "seed");
  h.s.interaction_radius = p.number(p.keyed(lines[5], "interaction_radius", 1)[0], lines[5].number,
                                    "interaction_radius");
  if (lines[6].text != kColumns)
    p.fail(lines[6].number, fmt::format("expected the column line '{}'", kColumns));
}

/// `count` bytes of `f` from `offset`.
std::string read_bytes(std::ifstream& f, std::uint64_t offset, std::uint64_t count) {
  std::string b(static_cast<std::size_t>(count), '\0');
  f.clear();
  f.seekg(static_cast<std::streamoff>(offset));
  f.read(b.data(), static_cast<std::streamsize>(count));
  b.resize(static_cast<std::size_t>(f.gcount()));
  return b;
}

}  // namespace

Sample parse_sample(std::string_view content, std::string_view name) {
  const Parser p(name);
  // magic and version first (a file of another kind or version says so), then the checksum line,
  // which closes the file and covers every byte before it; then the header's keys
  Header h = read_header(content, content, content.size(), p);
  const std::string_view body = content.substr(0, static_cast<std::size_t>(h.body_end));
  const std::uint64_t actual = fnv1a64(body);
  if (h.stored != actual)
    p.fail(
        fmt::format("checksum mismatch (stored {:016x}, content gives {:016x}): the file is "
                    "corrupted or was edited",
                    h.stored, actual));
  read_header_keys(body, h, p);
  std::vector<std::string_view> lines;  // the sphere lines
  for (std::size_t pos = static_cast<std::size_t>(h.body_start); pos < body.size();) {
    const std::size_t end = body.find('\n', pos);
    lines.push_back(body.substr(pos, end - pos));
    pos = end + 1;
  }
  const std::size_t found = lines.size();
  if (h.count > static_cast<std::uint64_t>(std::numeric_limits<Index>::max()) || h.count != found)
    p.fail(2, fmt::format("declares {} spheres but the file has {} sphere lines", h.count, found));
  Sample s = std::move(h.s);
  s.centers.resize(found);
  s.radii.resize(found);
  for (std::size_t i = 0; i < found; ++i) {
    const std::size_t number = kHeaderLines + i + 1;
    const auto w = split_words(lines[i]);
    if (w.size() != 4)
      p.fail(number, fmt::format("a sphere line needs 4 numbers (x y z r), found {}", w.size()));
    for (int a = 0; a < 3; ++a) s.centers[i][a] = p.number(w[a], number, "centre");
    s.radii[i] = p.number(w[3], number, "radius");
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

SampleSlice read_sample_over_ranks(const std::filesystem::path& path, const parallel::Comm& comm) {
  const std::string name = path.string();
  const Parser p(name);
  std::ifstream f(path, std::ios::binary);
  std::error_code ec;
  const bool regular = std::filesystem::is_regular_file(path, ec);
  const std::uint64_t size = regular ? std::filesystem::file_size(path, ec) : 0;
  // 1. rank 0: the header and the checksum line, then the checksum of every byte before it,
  // streamed (what parse_sample() checks first, in its order)
  Header h;
  std::string error;
  if (comm.rank() == 0) try {
      if (!regular || !f) throw InputError(fmt::format("{}: cannot open the sample file", name));
      const std::string head = read_bytes(f, 0, std::min<std::uint64_t>(size, 1 << 16));
      const std::string tail = read_bytes(f, size - std::min<std::uint64_t>(size, 256), 256);
      h = read_header(head, tail, size, p);
      std::uint64_t hash = 14695981039346656037ull;
      std::string chunk;
      for (std::uint64_t at = 0; at < h.body_end; at += chunk.size()) {
        chunk = read_bytes(f, at, std::min<std::uint64_t>(h.body_end - at, 1 << 22));
        if (chunk.empty()) p.fail("cannot read the sample file");
        hash = io::fnv1a64_continue(hash, chunk);
      }
      if (h.stored != hash)
        p.fail(fmt::format(
            "checksum mismatch (stored {:016x}, content gives {:016x}): the file is corrupted or "
            "was edited",
            h.stored, hash));
      read_header_keys(
          std::string_view(head).substr(0, std::min<std::uint64_t>(head.size(), h.body_end)), h, p);
    } catch (const InputError& e) {
      error = e.what();
    }
  if (comm.rank() != 0 && (!regular || !f))
    error = fmt::format(
        "{}: cannot open the sample file on rank {} (the ranks read it where rank 0 "
        "does: it must be on a file system every rank sees)",
        name, comm.rank());
  error = comm.first_message(error);
  if (!error.empty()) throw InputError(error);
  // 2. the header on every rank
  {
    std::vector<std::vector<std::byte>> out(static_cast<std::size_t>(comm.size()));
    if (comm.rank() == 0)
      for (std::size_t q = 1; q < out.size(); ++q) {
        parallel::Writer w(out[q]);
        w.put(h.count);
        w.put(h.body_start);
        w.put(h.body_end);
        w.put(h.s.seed);
        w.put_vec(h.s.box_lo);
        w.put_vec(h.s.box_hi);
        w.put(h.s.interaction_radius);
      }
    const auto in = comm.exchange_bytes(std::move(out));
    if (comm.rank() != 0) {
      parallel::Reader r(in[0]);
      h.count = r.get<std::uint64_t>();
      h.body_start = r.get<std::uint64_t>();
      h.body_end = r.get<std::uint64_t>();
      h.s.seed = r.get<std::uint64_t>();
      h.s.box_lo = r.get_vec();
      h.s.box_hi = r.get_vec();
      h.s.interaction_radius = r.get<double>();
    }
  }
  // 3. this rank's sphere lines: those that start in its share of [body_start, body_end)
  const auto ranks = static_cast<std::uint64_t>(comm.size()),
             q = static_cast<std::uint64_t>(comm.rank());
  const std::uint64_t length = h.body_end - h.body_start;
  const std::uint64_t a = h.body_start + q * length / ranks,
                      b = h.body_start + (q + 1) * length / ranks;
  std::string text;  // from a - 1 (a's line start told by the byte before), to the end of b's line
  const std::uint64_t from = a > h.body_start ? a - 1 : a;
  if (b > a) {
    text = read_bytes(f, from, b - from);
    while (from + text.size() < h.body_end && text.back() != '\n') {
      const std::string more = read_bytes(
          f, from + text.size(), std::min<std::uint64_t>(h.body_end - from - text.size(), 1 << 16));
      if (more.empty()) break;
      const std::size_t nl = more.find('\n');
      text.append(more, 0, nl == std::string::npos ? more.size() : nl + 1);
      if (nl != std::string::npos) break;
    }
  }
  std::vector<std::string_view> lines;
  {
    // a line starts at a if a is the body's start or the byte before it ends a line
    std::size_t pos = 0;
    if (from < a) {
      const std::size_t nl = text.find('\n');
      pos = nl == std::string::npos ? text.size() : nl + 1;
    }
    while (pos < text.size() && from + pos < b) {
      std::size_t end = text.find('\n', pos);
      if (end == std::string::npos) end = text.size();
      lines.push_back(std::string_view(text).substr(pos, end - pos));
      pos = end + 1;
    }
  }
  // 4. numbered over the ranks: the counts in rank order
  const double mine = double(lines.size());
  const std::vector<double> counts = comm.all_gather(std::span<const double>(&mine, 1));
  std::uint64_t first = 0, total = 0;
  for (std::size_t r = 0; r < counts.size(); ++r) {
    if (r < q) first += static_cast<std::uint64_t>(counts[r]);
    total += static_cast<std::uint64_t>(counts[r]);
  }
  if (h.count > static_cast<std::uint64_t>(std::numeric_limits<Index>::max()) || h.count != total)
    p.fail(2, fmt::format("declares {} spheres but the file has {} sphere lines", h.count, total));
  SampleSlice slice;
  slice.box_lo = h.s.box_lo;
  slice.box_hi = h.s.box_hi;
  slice.seed = h.s.seed;
  slice.interaction_radius = h.s.interaction_radius;
  slice.first = static_cast<std::size_t>(first);
  slice.total = static_cast<std::size_t>(total);
  slice.centers.resize(lines.size());
  slice.radii.resize(lines.size());
  try {
    for (std::size_t i = 0; i < lines.size(); ++i) {
      const std::size_t number = kHeaderLines + static_cast<std::size_t>(first) + i + 1;
      const auto w = split_words(lines[i]);
      if (w.size() != 4)
        p.fail(number, fmt::format("a sphere line needs 4 numbers (x y z r), found {}", w.size()));
      for (int c = 0; c < 3; ++c) slice.centers[i][c] = p.number(w[c], number, "centre");
      slice.radii[i] = p.number(w[3], number, "radius");
    }
  } catch (const InputError& e) {
    error = e.what();
  }
  error = comm.first_message(error);
  if (!error.empty()) throw InputError(error);
  // 5. check_sample()'s checks: the box, a sample with spheres, each sphere inside the box
  const auto fail = [&](const std::string& what) { p.fail(what); };
  check_box(slice.box_lo, slice.box_hi, slice.interaction_radius, fail);
  if (total == 0) p.fail("the sample has no spheres");
  try {
    check_spheres(slice.box_lo, slice.box_hi, slice.centers, slice.radii, slice.first, fail);
  } catch (const InputError& e) {
    error = e.what();
  }
  error = comm.first_message(error);
  if (!error.empty()) throw InputError(error);
  return slice;
}

}  // namespace satdem::sample
