// A cache of generated samples, keyed by everything the generator reads (docs/SAMPLE_FORMAT.md,
// "Sample cache"). Generating the default sample is most of the cost of a short run; a parameter
// study or a test suite that runs many scenarios on the same packing generates it once.
#pragma once

#include <filesystem>
#include <string>

#include "sample/generator.hpp"
#include "sample/sample.hpp"

namespace satdem::sample {

/// The cache file name for `spec`: "sample-<16 hex digits>.satdem", the FNV-1a hash of the
/// satdem version, the sample format version and every field of `spec` (as hex floats, exact).
std::string sample_cache_name(const PackingSpec& spec);

/// generate_sample(spec), through the cache in `dir`: a file there for `spec` that loads is used
/// as it is (a sample file round-trips exactly), otherwise the sample is generated and written
/// there atomically (two processes that miss at once both generate the same sample, and one of
/// the two identical files wins). An empty `dir` means no cache. A cache that cannot be written is
/// not an error: the generated sample is returned all the same.
Sample cached_generate_sample(const PackingSpec& spec, const std::filesystem::path& dir);

/// The folder named by the environment variable SATDEM_SAMPLE_CACHE, or an empty path (no cache).
std::filesystem::path sample_cache_dir_from_environment();

}  // namespace satdem::sample
