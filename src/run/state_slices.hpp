// Checkpoints by slices (docs/CHECKPOINTS.md, "On several ranks"): each rank of a decomposed run
// writes its own spheres, and the interactions whose first sphere it owns, into a slice file of
// its own; rank 0 then writes the manifest (the run's state without spheres, and the list of the
// slices with their sizes and checksums) over the checkpoint's name. No rank holds more than its
// part, when writing or reading. A checkpoint written by N ranks resumes on M: each of the M
// ranks reads some of the slices and the migration of the decomposed run (redistribute()) sends
// each sphere to its new holders; on one rank the slices are put together into the whole state,
// the one a checkpoint of one rank holds.
//
// The slice files of one checkpoint are in a folder beside the manifest,
// `<name>.slices-0/` or `<name>.slices-1/`: a new checkpoint writes into the folder the manifest
// on disk does not name, then replaces the manifest (atomically), then removes the other folder,
// so a crash at any point leaves a complete checkpoint, the old one or the new.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "domain/local_domain.hpp"
#include "parallel/comm.hpp"
#include "run/memory_check.hpp"
#include "run/state_codec.hpp"

namespace satdem {

/// One slice as read (decode_slice): spheres by their global indices with every field a
/// checkpoint holds of them, the interactions whose first sphere is one of them (pairs as global
/// indices), the pore water's pairs likewise, and the position of every other sphere those name
/// (its partners: a ghost of the writing rank).
struct StateSlice {
  std::uint64_t total = 0;            ///< spheres of the whole run
  std::vector<std::uint64_t> global;  ///< ascending
  Particles particles;                ///< entry k is sphere global[k]
  std::vector<Vec3> shear;            ///< the projectile's spring with each (impact), or empty
  std::vector<std::array<std::uint64_t, 2>> link_pair, contact_pair, pore_pair;
  Interactions links, contacts;  ///< their local pairs unset
  std::vector<double> pore_d0, pore_w;
  std::vector<std::uint64_t> partner;  ///< ascending, none of `global`
  std::vector<Vec3> partner_position;
};

/// A rank's slice of its decomposed run `sim` (its owned spheres) as a checkpoint container with
/// one section, "slice"; `total` is the run's sphere count.
std::string encode_slice(const Decomposition& d, const Simulation& sim, std::uint64_t total);
/// Reads and checks a slice (InputError naming `name`): every index below `total`, the spheres
/// and partners ascending and apart, every interaction's first sphere one of the slice's and its
/// second one of them or a partner, the rows' values as a checkpoint's. `total` 0: the slice's
/// own count (the fuzzer's).
StateSlice decode_slice(std::string_view bytes, const std::string& name, std::uint64_t total);

/// The spheres of some slices together (a rank's share of a checkpoint): those the slices hold
/// (owned) and their partners that no slice here holds, by ascending global index, with the
/// interactions and pore pairs in (a, b) order of local entries. `impact`: the slices carry the
/// projectile's springs. InputError naming `name` for a sphere in two slices, or a partner's
/// position that differs from another slice's or from its own sphere's.
struct HeldState {
  std::vector<std::size_t> global;
  std::vector<std::uint8_t> owned;
  Particles particles;
  std::vector<Vec3> shear;
  Interactions links, contacts;
  Simulation::PoreWaterPairs pore;
};
HeldState held_state_of(std::vector<StateSlice>& slices, bool impact, const std::string& name);

/// The folder of one generation (0 or 1) of the slices of the checkpoint `file`.
std::filesystem::path slices_folder(const std::filesystem::path& file, int generation);

/// Writes the checkpoint of a decomposed run at `file` by slices (collective): every rank its
/// slice, then rank 0 the manifest. `sim` is this rank's part, `d` its plan. Throws
/// std::runtime_error on every rank, with the first failing rank's message, if a file cannot be
/// written (the checkpoint on disk before stays whole).
void save_state_by_slices(const std::filesystem::path& file, const ScenarioSource& source,
                          const Decomposition& d, const Simulation& sim, const LabTest::State& test,
                          const RunState& st, const parallel::Comm& comm);

/// A checkpoint read whole by this process (one file, or a manifest and all its slices put
/// together), its sphere count checked against its summary's. InputError naming the file.
DecodedState read_state(const std::filesystem::path& file);

/// Reads and checks the checkpoint `file` without putting it together (`satdem resume --check`):
/// one file decoded; a manifest, then each slice in turn (its size and checksum against the
/// manifest, every field), each sphere of the run in exactly one slice (one bit per sphere). One
/// slice in memory at a time; the partners' positions are checked against their spheres only
/// when a run reads the slices. Returns the step it was written at; InputError naming the file.
std::int64_t validate_checkpoint_file(const std::filesystem::path& file);

/// A checkpoint read over the ranks (collective). A manifest: every rank reads its share of the
/// slices and holds their spheres and partners (DecodedState::held_global, held_owned), checked
/// to hold every sphere once over the ranks; one file: rank 0 reads it whole and the others get
/// what they need besides their part (encode_globals()). In both, the count of broken links is
/// rank 0's. A file any rank cannot read stops every rank with that rank's message.
DecodedState read_state_over_ranks(const std::filesystem::path& file, const parallel::Comm& comm);

/// The bytes of the checkpoint `file` on disk: the file's, and its slice folders' (both
/// generations, when a crash left the older: an upper bound), for the memory check.
struct CheckpointBytes {
  double file = 0;
  SliceBytes slices;
};
CheckpointBytes checkpoint_bytes(const std::filesystem::path& file);

/// Removes the checkpoint `file` and its slice folders (a run started again with --force).
void remove_checkpoint(const std::filesystem::path& file);
/// Removes the slice folders of `file` (once a checkpoint in one file has replaced a manifest
/// there); errors are ignored (the folders are no checkpoint's).
void remove_slices(const std::filesystem::path& file);

}  // namespace satdem
