// Shared declarations of the benchmark modes compiled into satdem_bench (every bench/*.cpp is
// linked into that one executable, which has one main, in bench_engine.cpp).
#pragma once

namespace satdem::bench {

/// STREAM-like memory bandwidth (copy, scale, add, triad, and a read-only sum) on three arrays
/// of `mib` MiB each, best of `reps` repetitions, on `threads` OpenMP threads. Prints one
/// SATDEM_STREAM line; returns the process exit code.
int run_stream(double mib, int reps, int threads);
int run_exact_sum(int reps);

}  // namespace satdem::bench
