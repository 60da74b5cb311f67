#include "parallel/comm.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#ifdef SATDEM_HAVE_MPI
#include <mpi.h>
#endif

namespace satdem::parallel {

#ifdef SATDEM_HAVE_MPI

namespace {
bool mpi_running() {
  int initialised = 0, finalised = 0;
  MPI_Initialized(&initialised);
  MPI_Finalized(&finalised);
  return initialised && !finalised;
}
}  // namespace

Environment::Environment(int* argc, char*** argv) {
  if (mpi_running()) return;
  int provided = 0;
  MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
  started_ = true;
}
Environment::~Environment() {
  if (started_ && mpi_running()) MPI_Finalize();
}
bool built_with_mpi() { return true; }

Comm Comm::world() {
  if (!mpi_running()) return Comm(0, 1, false);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  return Comm(rank, size, true);
}

ExactSum Comm::sum(const ExactSum& local) const {
  if (!mpi_) return local;
  const ExactSum::Words mine = local.words();
  ExactSum::Words all{};
  MPI_Allreduce(mine.data(), all.data(), ExactSum::kWords, MPI_INT64_T, MPI_SUM, MPI_COMM_WORLD);
  return ExactSum::from_words(all);
}
void Comm::sum(std::span<ExactSum> accumulators) const {
  if (!mpi_ || accumulators.empty()) return;
  const std::size_t n = accumulators.size(), w = ExactSum::kWords;
  std::vector<std::int64_t> mine(n * w), all(n * w);
  for (std::size_t k = 0; k < n; ++k) {
    const ExactSum::Words words = accumulators[k].words();
    std::copy(words.begin(), words.end(), mine.begin() + static_cast<std::ptrdiff_t>(k * w));
  }
  MPI_Allreduce(mine.data(), all.data(), static_cast<int>(n * w), MPI_INT64_T, MPI_SUM,
                MPI_COMM_WORLD);
  for (std::size_t k = 0; k < n; ++k) {
    ExactSum::Words words{};
    std::copy_n(all.begin() + static_cast<std::ptrdiff_t>(k * w), w, words.begin());
    accumulators[k] = ExactSum::from_words(words);
  }
}
namespace {
/// An MPI_Allreduce of `values` in place, entry by entry.
template <class T>
void allreduce_in_place(std::span<T> values, MPI_Datatype type, MPI_Op op) {
  if (values.empty()) return;
  std::vector<T> all(values.size());
  MPI_Allreduce(values.data(), all.data(), static_cast<int>(values.size()), type, op,
                MPI_COMM_WORLD);
  std::copy(all.begin(), all.end(), values.begin());
}
}  // namespace

void Comm::sum(std::span<std::int64_t> values) const {
  if (mpi_) allreduce_in_place(values, MPI_INT64_T, MPI_SUM);
}
std::int64_t Comm::sum(std::int64_t local) const {
  if (!mpi_) return local;
  std::int64_t all = 0;
  MPI_Allreduce(&local, &all, 1, MPI_INT64_T, MPI_SUM, MPI_COMM_WORLD);
  return all;
}
double Comm::max(double local) const {
  if (!mpi_) return local;
  double all = 0;
  MPI_Allreduce(&local, &all, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  return all;
}
double Comm::min(double local) const {
  if (!mpi_) return local;
  double all = 0;
  MPI_Allreduce(&local, &all, 1, MPI_DOUBLE, MPI_MIN, MPI_COMM_WORLD);
  return all;
}
void Comm::max(std::span<double> values) const {
  if (mpi_) allreduce_in_place(values, MPI_DOUBLE, MPI_MAX);
}
void Comm::min(std::span<double> values) const {
  if (mpi_) allreduce_in_place(values, MPI_DOUBLE, MPI_MIN);
}
bool Comm::same_on_every_rank(double value) const {
  if (!mpi_) return true;
  std::uint64_t bits = 0;
  std::memcpy(&bits, &value, sizeof bits);
  std::uint64_t lo = 0, hi = 0;
  MPI_Allreduce(&bits, &lo, 1, MPI_UINT64_T, MPI_MIN, MPI_COMM_WORLD);
  MPI_Allreduce(&bits, &hi, 1, MPI_UINT64_T, MPI_MAX, MPI_COMM_WORLD);
  return lo == hi;
}
void Comm::barrier() const {
  if (mpi_) MPI_Barrier(MPI_COMM_WORLD);
}

int Comm::ranks_on_this_node() const {
  if (!mpi_) return 1;
  MPI_Comm node;
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &node);
  int n = 1;
  MPI_Comm_size(node, &n);
  MPI_Comm_free(&node);
  return n;
}
void Comm::or_on_this_node(std::span<std::uint64_t> words) const {
  if (!mpi_ || words.empty()) return;
  MPI_Comm node;
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &node);
  MPI_Allreduce(MPI_IN_PLACE, words.data(), static_cast<int>(words.size()), MPI_UINT64_T, MPI_BOR,
                node);
  MPI_Comm_free(&node);
}

void Comm::exchange(const std::vector<std::vector<double>>& out,
                    std::vector<std::vector<double>>& in) const {
  if (!mpi_) return;
  std::vector<MPI_Request> requests;
  requests.reserve(2 * static_cast<std::size_t>(size_));
  constexpr int kTag = 0x5a7d;
  for (int q = 0; q < size_; ++q) {
    auto& buffer = in[static_cast<std::size_t>(q)];
    if (q == rank_ || buffer.empty()) continue;
    requests.emplace_back();
    MPI_Irecv(buffer.data(), static_cast<int>(buffer.size()), MPI_DOUBLE, q, kTag, MPI_COMM_WORLD,
              &requests.back());
  }
  for (int q = 0; q < size_; ++q) {
    const auto& buffer = out[static_cast<std::size_t>(q)];
    if (q == rank_ || buffer.empty()) continue;
    requests.emplace_back();
    MPI_Isend(buffer.data(), static_cast<int>(buffer.size()), MPI_DOUBLE, q, kTag, MPI_COMM_WORLD,
              &requests.back());
  }
  MPI_Waitall(static_cast<int>(requests.size()), requests.data(), MPI_STATUSES_IGNORE);
}

std::vector<double> Comm::all_gather(std::span<const double> local) const {
  if (!mpi_) return std::vector<double>(local.begin(), local.end());
  const int mine = static_cast<int>(local.size());
  std::vector<int> counts(static_cast<std::size_t>(size_)), offsets(counts.size() + 1, 0);
  MPI_Allgather(&mine, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
  for (std::size_t q = 0; q < counts.size(); ++q) offsets[q + 1] = offsets[q] + counts[q];
  std::vector<double> all(static_cast<std::size_t>(offsets.back()));
  MPI_Allgatherv(local.data(), mine, MPI_DOUBLE, all.data(), counts.data(), offsets.data(),
                 MPI_DOUBLE, MPI_COMM_WORLD);
  return all;
}

std::vector<std::vector<std::byte>> Comm::exchange_bytes(
    const std::vector<std::vector<std::byte>>& out) const {
  return exchange_bytes_impl(out, nullptr);
}

std::vector<std::vector<std::byte>> Comm::exchange_bytes(
    std::vector<std::vector<std::byte>>&& out) const {
  auto& self = out.at(static_cast<std::size_t>(rank_));
  return exchange_bytes_impl(out, &self);
}

std::vector<std::vector<std::byte>> Comm::exchange_bytes_impl(
    const std::vector<std::vector<std::byte>>& out, std::vector<std::byte>* movable_self) const {
  const auto n = static_cast<std::size_t>(size_);
  std::vector<std::vector<std::byte>> in(n);
  if (!mpi_) {
    in[0] = movable_self ? std::move(*movable_self) : out[0];
    return in;
  }
  std::vector<std::uint64_t> send_sizes(n), receive_sizes(n);
  for (std::size_t q = 0; q < n; ++q) send_sizes[q] = out[q].size();
  MPI_Alltoall(send_sizes.data(), 1, MPI_UINT64_T, receive_sizes.data(), 1, MPI_UINT64_T,
               MPI_COMM_WORLD);
  std::vector<MPI_Request> requests;
  constexpr int kTag = 0x5a7e;
  const auto self = static_cast<std::size_t>(rank_);
  for (std::size_t q = 0; q < n; ++q) {
    if (q == self) continue;
    in[q].resize(static_cast<std::size_t>(receive_sizes[q]));
    if (in[q].empty()) continue;
    requests.emplace_back();
    MPI_Irecv(in[q].data(), static_cast<int>(in[q].size()), MPI_BYTE, static_cast<int>(q), kTag,
              MPI_COMM_WORLD, &requests.back());
  }
  for (std::size_t q = 0; q < n; ++q) {
    if (q == self || out[q].empty()) continue;
    requests.emplace_back();
    MPI_Isend(out[q].data(), static_cast<int>(out[q].size()), MPI_BYTE, static_cast<int>(q), kTag,
              MPI_COMM_WORLD, &requests.back());
  }
  in[self] = movable_self ? std::move(*movable_self) : out[self];
  MPI_Waitall(static_cast<int>(requests.size()), requests.data(), MPI_STATUSES_IGNORE);
  return in;
}

#else  // one rank

Environment::Environment(int*, char***) {}
Environment::~Environment() = default;
bool built_with_mpi() { return false; }
Comm Comm::world() { return Comm(0, 1, false); }
ExactSum Comm::sum(const ExactSum& local) const { return local; }
void Comm::sum(std::span<ExactSum>) const {}
std::int64_t Comm::sum(std::int64_t local) const { return local; }
void Comm::sum(std::span<std::int64_t>) const {}
double Comm::max(double local) const { return local; }
double Comm::min(double local) const { return local; }
void Comm::max(std::span<double>) const {}
void Comm::min(std::span<double>) const {}
bool Comm::same_on_every_rank(double) const { return true; }
void Comm::barrier() const {}
int Comm::ranks_on_this_node() const { return 1; }
void Comm::or_on_this_node(std::span<std::uint64_t>) const {}
std::vector<double> Comm::all_gather(std::span<const double> local) const {
  return std::vector<double>(local.begin(), local.end());
}
std::vector<std::vector<std::byte>> Comm::exchange_bytes(
    const std::vector<std::vector<std::byte>>& out) const {
  return {out.at(0)};
}
std::vector<std::vector<std::byte>> Comm::exchange_bytes(
    std::vector<std::vector<std::byte>>&& out) const {
  std::vector<std::vector<std::byte>> in(1);
  in[0] = std::move(out.at(0));
  return in;
}
void Comm::exchange(const std::vector<std::vector<double>>&,
                    std::vector<std::vector<double>>&) const {}

#endif

int launched_rank_count() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "SLURM_STEP_NUM_TASKS"}) {
    const char* v = std::getenv(name);
    if (v == nullptr) continue;
    char* end = nullptr;
    const long n = std::strtol(v, &end, 10);
    if (end != v && *end == '\0' && n >= 1) return static_cast<int>(n);
  }
  return 1;
}

std::string Comm::first_message(const std::string& mine) const {
  if (size_ == 1) return mine;
  const double first = min(mine.empty() ? double(size_) : double(rank_));
  if (!(first < size_)) return {};
  const int from = static_cast<int>(first);
  std::vector<std::vector<std::byte>> out(static_cast<std::size_t>(size_));
  if (rank_ == from) {
    const auto* b = reinterpret_cast<const std::byte*>(mine.data());
    for (std::size_t q = 0; q < out.size(); ++q)
      if (static_cast<int>(q) != from) out[q].assign(b, b + mine.size());
  }
  const auto in = exchange_bytes(std::move(out));
  if (rank_ == from) return mine;
  const auto& m = in[static_cast<std::size_t>(from)];
  return std::string(reinterpret_cast<const char*>(m.data()), m.size());
}

double Comm::sum(std::span<const double> local_terms) const {
  ExactSum s;
  for (double x : local_terms) s.add(x);
  return sum(s).value();
}

}  // namespace satdem::parallel
