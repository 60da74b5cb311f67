// Recorders: what a Run writes as it goes, each a piece the Run calls after a step. The history
// file (history.csv flushed every 30 s of wall time, and at the end), the VTK series for
// ParaView, and the progress line on a terminal. None of them changes the state.
#pragma once

#include <chrono>
#include <filesystem>
#include <span>

#include "engine/simulation.hpp"
#include "loading/lab_test.hpp"
#include "parallel/comm.hpp"
#include "run/run_state.hpp"
#include "scenario/scenario.hpp"

namespace satdem {

using RunClock = std::chrono::steady_clock;

/// A rank's share of the VTK files of a run decomposed over MPI ranks (docs/PARALLEL.md).
struct VtkPieces {
  const parallel::Comm* comm = nullptr;  ///< null or one rank: one file per step
  /// the global index of each local sphere (empty: the local index is the global one)
  std::span<const std::size_t> global;
};

/// Writes spheres_<step>.vtp (and links_<step>.vtp with `with_links`) into series.dir and
/// updates spheres.pvd and links.pvd. The damage fields read each sphere's initial links
/// (Particles::initial_links). On several ranks
/// (collective): each rank writes its owned spheres as spheres_<step>_<rank>.vtp and the links
/// whose first sphere it owns as links_<step>_<rank>.vtp, and rank 0 the spheres_<step>.pvtp and
/// links_<step>.pvtp that join them, named in the .pvd series, once every piece is written.
void write_vtk(VtkSeries& series, const Simulation& sim, bool with_links,
               const VtkPieces& pieces = {});

/// The series' file names, relative to the folder `from`, made relative to the folder `to`;
/// a file no longer there is left out. Nothing changes when the two folders are the same. A
/// checkpoint stores the names relative to its own folder (Run::checkpoint()), so a run resumed
/// into another folder names the earlier segments' files where they are.
void rebase_vtk_names(VtkSeries& series, const std::filesystem::path& from,
                      const std::filesystem::path& to);

/// spheres.pvd and links.pvd in series.dir, for the files the series names so far.
void write_vtk_collections(const VtkSeries& series);

/// history.csv in the output directory: rewritten whole (atomically) at most every 30 s.
class HistoryFileRecorder {
 public:
  explicit HistoryFileRecorder(std::filesystem::path file) : file_(std::move(file)) {}
  void maybe_flush(const History& h, RunClock::time_point now);
  void flush(const History& h);

 private:
  std::filesystem::path file_;
  RunClock::time_point last_ = RunClock::now();
};

/// The "[phase] step N  axial strain ...  ETA" line on stderr, at most twice a second, when it
/// is a terminal and neither the options nor the scenario turn it off.
class ProgressLine {
 public:
  ProgressLine(bool enabled, RunClock::time_point loop_start)
      : enabled_(enabled), loop_start_(loop_start) {}
  bool enabled() const { return enabled_; }
  void update(const Scenario& s, const Simulation& sim, const LabTest& test, const Measures& m,
              std::int64_t steps_before, RunClock::time_point now);
  /// Ends the line (before a message or at the end of the run).
  void finish() const;

 private:
  bool enabled_;
  RunClock::time_point loop_start_;
  RunClock::time_point last_ = RunClock::now();
};

}  // namespace satdem
