#include "sample/sample_cache.hpp"

#include <fmt/format.h>

#include <cstdlib>
#include <system_error>

#include "core/error.hpp"
#include "sample/sample_file.hpp"

namespace satdem::sample {

std::string sample_cache_name(const PackingSpec& spec) {
  const std::string key = fmt::format(
      "satdem {} sample-format {} size {:a} {:a} {:a} r {:a} {:a} compacity {:a} seed {} links "
      "{:a}",
      SATDEM_VERSION, kSampleFormatVersion, spec.size[0], spec.size[1], spec.size[2], spec.r_min,
      spec.r_max, spec.compacity, spec.seed, spec.target_links_per_sphere);
  return fmt::format("sample-{:016x}.satdem", fnv1a64(key));
}

Sample cached_generate_sample(const PackingSpec& spec, const std::filesystem::path& dir) {
  if (dir.empty()) return generate_sample(spec);
  const std::filesystem::path file = dir / sample_cache_name(spec);
  std::error_code ec;
  if (std::filesystem::exists(file, ec)) {
    try {
      return load_sample(file);
    } catch (const InputError&) {
      // a damaged entry: generated again and replaced below
    }
  }
  Sample s = generate_sample(spec);
  std::filesystem::create_directories(dir, ec);
  try {
    save_sample(s, file);
  } catch (const InputError&) {
    // a cache that cannot be written costs time, not results
  }
  return s;
}

std::filesystem::path sample_cache_dir_from_environment() {
  const char* dir = std::getenv("SATDEM_SAMPLE_CACHE");
  return dir ? std::filesystem::path(dir) : std::filesystem::path();
}

}  // namespace satdem::sample
