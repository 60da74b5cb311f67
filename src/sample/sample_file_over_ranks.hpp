// A sample file read over MPI ranks, no rank holding it whole (docs/SAMPLE_FORMAT.md, "Reading
// by slices"): rank 0 checks the header and the checksum line and streams the whole file once
// for the checksum, in constant memory; each rank parses the sphere lines that start in its
// share of the file's bytes. Implemented in sample_file.cpp, with the whole-file reader's checks.
#pragma once

#include <filesystem>

#include "parallel/comm.hpp"
#include "sample/packing_over_ranks.hpp"

namespace satdem::sample {

/// Reads the sample file at `path` over the ranks of `comm` (collective): each rank ends with a
/// slice (its spheres, numbered from `first`; the slices contiguous in rank order, some perhaps
/// empty), the header's box, seed and I_r, and the total. The spheres and every InputError are
/// load_sample()'s: the same defect gives the same message, on every rank (the first defect in
/// load_sample()'s order of checks; among the sphere lines, the first line's).
SampleSlice read_sample_over_ranks(const std::filesystem::path& path, const parallel::Comm& comm);

}  // namespace satdem::sample
