#include "run/state_slices.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <system_error>
#include <tuple>

#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "io/checkpoint.hpp"
#include "parallel/message.hpp"

namespace satdem {

namespace fs = std::filesystem;

namespace {

using GlobalPair = std::array<std::uint64_t, 2>;
static_assert(sizeof(std::size_t) == sizeof(std::uint64_t), "global indices are stored as u64");

/// Every rank's `error` (empty: none) agreed over the ranks (collective): on every rank, an `E`
/// with the message of the lowest rank that has one.
template <class E>
void throw_if_any(const parallel::Comm& comm, const std::string& error) {
  const std::string first = comm.first_message(error);
  if (!first.empty()) throw E(first);
}

/// Rows of an interaction list (or the pore pairs) that a slice keeps: those whose first sphere
/// `owned`; their pairs as global indices, and the other spheres they name that are not owned.
template <class Pairs>
std::vector<std::size_t> rows_of_owned(const Pairs& pair, const std::vector<std::uint8_t>& owned) {
  std::vector<std::size_t> rows;
  for (std::size_t j = 0; j < pair.size(); ++j)
    if (owned[static_cast<std::size_t>(pair[j][0])]) rows.push_back(j);
  return rows;
}

void put_global_pairs(io::ByteWriter& w, const std::vector<std::array<Index, 2>>& pair,
                      const std::vector<std::size_t>& rows, const std::vector<std::size_t>& local,
                      const std::vector<std::uint8_t>& owned, std::vector<std::size_t>& partners) {
  w.put<std::uint64_t>(rows.size());  // as put_vector() of the pairs
  for (const std::size_t j : rows) {
    const auto [a, b] = pair[j];
    w.put(GlobalPair{local[static_cast<std::size_t>(a)], local[static_cast<std::size_t>(b)]});
    if (!owned[static_cast<std::size_t>(b)]) partners.push_back(static_cast<std::size_t>(b));
  }
}

/// The pairs of a slice's rows: (a, b) global, a one of the slice's spheres, b after it and one of
/// them or a partner, ascending.
void check_pairs(io::ByteReader& r, const std::vector<GlobalPair>& pair, const StateSlice& s,
                 const char* which) {
  auto held = [](const std::vector<std::uint64_t>& v, std::uint64_t g) {
    return std::binary_search(v.begin(), v.end(), g);
  };
  for (std::size_t k = 0; k < pair.size(); ++k) {
    const auto [a, b] = pair[k];
    if (!(a < b) || !(b < s.total))
      r.fail(fmt::format(
          "damaged: {} {} joins spheres {} and {} (there are {} spheres; a < b is required)", which,
          k, a, b, s.total));
    if (k > 0 && !(pair[k - 1] < pair[k]))
      r.fail(fmt::format("damaged: {} {} is out of order (pairs must be sorted)", which, k));
    if (!held(s.global, a))
      r.fail(
          fmt::format("damaged: {} {}'s first sphere {} is not one of the slice's", which, k, a));
    if (!held(s.global, b) && !held(s.partner, b))
      r.fail(fmt::format("damaged: {} {}'s second sphere {} is neither the slice's nor a partner",
                         which, k, b));
  }
}

void check_ascending(io::ByteReader& r, const std::vector<std::uint64_t>& v, std::uint64_t total,
                     const char* what) {
  for (std::size_t k = 0; k < v.size(); ++k) {
    if (!(v[k] < total))
      r.fail(fmt::format("damaged: {} {} is sphere {} of {}", what, k, v[k], total));
    if (k > 0 && !(v[k - 1] < v[k]))
      r.fail(fmt::format("damaged: {} {} is out of order (indices must ascend)", what, k));
  }
}

bool same_bits(const Vec3& a, const Vec3& b) { return std::memcmp(&a, &b, sizeof(Vec3)) == 0; }

std::string position_text(const Vec3& v) { return fmt::format("({}, {}, {})", v[0], v[1], v[2]); }

}  // namespace

std::string encode_slice(const Decomposition& d, const Simulation& sim, std::uint64_t total) {
  const auto& local = d.plan.local;
  const auto& owned = d.plan.owned;
  const Particles& P = sim.particles;
  if (local.size() != P.size() || owned.size() != P.size())
    throw std::logic_error("encode_slice: the plan is not the part's");
  const bool impact = sim.projectile.enabled;
  if (impact && sim.projectile.shear.size() != P.size())
    throw std::logic_error("encode_slice: the projectile's springs are not the part's");
  std::vector<std::size_t> mine;
  for (std::size_t k = 0; k < P.size(); ++k)
    if (owned[k]) mine.push_back(k);
  const std::vector<std::size_t> link_rows = rows_of_owned(sim.links.pair, owned),
                                 contact_rows = rows_of_owned(sim.contacts.pair, owned);
  const Simulation::PoreWaterPairs pp = sim.pore_water_pairs();
  const std::vector<std::size_t> pore_rows = rows_of_owned(pp.pair, owned);
  // the file's size, reserved at once: the rows are written where they are, no copy of the part
  // is made, and the buffer does not grow by doubling (at most one slice's bytes besides the part)
  constexpr std::size_t kSphere = 8 + 6 * sizeof(Vec3) + 4 * sizeof(double) + 2 + sizeof(double);
  constexpr std::size_t kInteraction = sizeof(GlobalPair) + sizeof(model::InteractionGeometry) +
                                       6 * sizeof(Vec3) + sizeof(double) +
                                       sizeof(model::LinkHistory) + 3 * sizeof(float) + 1;
  std::string buffer;
  buffer.reserve(1024 + mine.size() * (kSphere + (impact ? sizeof(Vec3) : 0)) +
                 (link_rows.size() + contact_rows.size()) * kInteraction +
                 pore_rows.size() * (sizeof(GlobalPair) + 2 * sizeof(double)) +
                 (P.size() - mine.size()) * (8 + sizeof(Vec3)));
  io::CheckpointWriter cw(std::move(buffer));
  cw.begin_section("slice");
  io::ByteWriter& w = cw.data();
  w.put(total);
  w.put_rows(local, mine);  // the global indices (std::size_t: 8 bytes, as u64)
  put_particle_columns(w, P, &mine);
  w.put_rows(P.initial_links, mine);
  if (impact)
    w.put_rows(sim.projectile.shear, mine);
  else
    w.put_vector(std::vector<Vec3>());
  std::vector<std::size_t> partners;  // local entries
  put_global_pairs(w, sim.links.pair, link_rows, local, owned, partners);
  put_interaction_columns(w, sim.links, &link_rows);
  put_global_pairs(w, sim.contacts.pair, contact_rows, local, owned, partners);
  put_interaction_columns(w, sim.contacts, &contact_rows);
  put_global_pairs(w, pp.pair, pore_rows, local, owned, partners);
  w.put_rows(pp.d0, pore_rows);
  w.put_rows(pp.w, pore_rows);
  std::sort(partners.begin(), partners.end());
  partners.erase(std::unique(partners.begin(), partners.end()), partners.end());
  w.put_rows(local, partners);
  w.put_rows(P.position, partners);
  cw.end_section();
  return cw.finish();
}

StateSlice decode_slice(std::string_view bytes, const std::string& name, std::uint64_t total) {
  const auto sections = io::decode_checkpoint(bytes, name);
  io::ByteReader r = io::section_reader(sections, "slice", name);
  if (sections.size() != 1) r.fail("damaged: a slice holds one section");
  StateSlice s;
  s.total = r.get<std::uint64_t>("slice.total");
  if (s.total == 0 || s.total > static_cast<std::uint64_t>(std::numeric_limits<Index>::max()))
    r.fail(fmt::format("damaged: a slice of a run of {} spheres", s.total));
  if (total != 0 && s.total != total)
    r.fail(fmt::format("inconsistent: a slice of a run of {} spheres, the manifest says {}",
                       s.total, total));
  total = s.total;
  s.global = r.get_vector<std::uint64_t>("slice.global");
  check_ascending(r, s.global, total, "slice sphere");
  const std::size_t n = s.global.size();
  get_particle_columns(r, s.particles, n);
  s.particles.initial_links = r.get_vector<double>("particles.initial_links", n);
  s.shear = r.get_vector<Vec3>("projectile.shear");
  if (!s.shear.empty() && s.shear.size() != n)
    r.fail(
        fmt::format("inconsistent sizes: {} projectile springs for {} spheres", s.shear.size(), n));
  // the partners come last in the file, but the pairs are checked against them
  s.link_pair = r.get_vector<GlobalPair>("link.pair");
  get_interaction_columns(r, s.links, s.link_pair.size(), "link");
  s.contact_pair = r.get_vector<GlobalPair>("contact.pair");
  get_interaction_columns(r, s.contacts, s.contact_pair.size(), "contact");
  s.pore_pair = r.get_vector<GlobalPair>("pore_water.pair");
  s.pore_d0 = r.get_vector<double>("pore_water.d0", s.pore_pair.size());
  s.pore_w = r.get_vector<double>("pore_water.w", s.pore_pair.size());
  for (std::size_t k = 0; k < s.pore_pair.size(); ++k)
    if (!(s.pore_d0[k] > 0 && std::isfinite(s.pore_d0[k])) ||
        !(s.pore_w[k] > 0 && std::isfinite(s.pore_w[k])))
      r.fail(fmt::format("damaged: pore water pair {} has a non-positive D0 or weight", k));
  s.partner = r.get_vector<std::uint64_t>("slice.partner");
  check_ascending(r, s.partner, total, "partner");
  for (std::size_t k = 0; k < s.partner.size(); ++k)
    if (std::binary_search(s.global.begin(), s.global.end(), s.partner[k]))
      r.fail(fmt::format("damaged: partner {} is sphere {}, one of the slice's", k, s.partner[k]));
  s.partner_position = r.get_vector<Vec3>("slice.partner_position", s.partner.size());
  r.expect_end();
  check_pairs(r, s.link_pair, s, "link");
  check_pairs(r, s.contact_pair, s, "contact");
  check_pairs(r, s.pore_pair, s, "pore water pair");
  return s;
}

HeldState held_state_of(std::vector<StateSlice>& slices, bool impact, const std::string& name) {
  HeldState h;
  // the spheres the slices hold: (global, slice, row), ascending
  std::vector<std::array<std::uint64_t, 3>> own;
  for (std::size_t s = 0; s < slices.size(); ++s) {
    const std::size_t n = slices[s].global.size();
    if (impact ? slices[s].shear.size() != n : !slices[s].shear.empty())
      throw InputError(fmt::format("{}: damaged: a slice {} the projectile's springs", name,
                                   impact ? "lacks" : "holds"));
    for (std::size_t k = 0; k < n; ++k) own.push_back({slices[s].global[k], s, k});
  }
  std::sort(own.begin(), own.end());
  for (std::size_t k = 1; k < own.size(); ++k)
    if (own[k][0] == own[k - 1][0])
      throw InputError(fmt::format("{}: damaged: sphere {} is in two slices", name, own[k][0]));
  // the partners: (global, slice, row), ascending; one position for each, its sphere's if held
  std::vector<std::array<std::uint64_t, 3>> partners;
  for (std::size_t s = 0; s < slices.size(); ++s)
    for (std::size_t k = 0; k < slices[s].partner.size(); ++k)
      partners.push_back({slices[s].partner[k], s, k});
  std::sort(partners.begin(), partners.end());
  std::vector<std::array<std::uint64_t, 3>> kept;  // partners no slice here holds
  {
    std::size_t o = 0;
    for (std::size_t k = 0; k < partners.size(); ++k) {
      const auto [g, s, row] = partners[k];
      const Vec3& x = slices[s].partner_position[row];
      while (o < own.size() && own[o][0] < g) ++o;
      if (o < own.size() && own[o][0] == g) {
        const Vec3& at = slices[own[o][1]].particles.position[own[o][2]];
        if (!same_bits(x, at))
          throw InputError(fmt::format(
              "{}: damaged: sphere {} is at {} in its slice and at {} as another's partner", name,
              g, position_text(at), position_text(x)));
        continue;
      }
      if (k > 0 && partners[k - 1][0] == g) {
        const Vec3& first = slices[partners[k - 1][1]].partner_position[partners[k - 1][2]];
        if (!same_bits(first, x))
          throw InputError(fmt::format(
              "{}: damaged: partner sphere {} is at {} in one slice and at {} in another", name, g,
              position_text(first), position_text(x)));
        continue;
      }
      kept.push_back(partners[k]);
    }
  }
  partners = {};
  // the held spheres, ascending: the owned and the kept partners merged
  const std::size_t m = own.size() + kept.size();
  h.global.reserve(m);
  h.owned.reserve(m);
  Particles& P = h.particles;
  P.resize(m);
  if (impact) h.shear.assign(m, Vec3::Zero());
  {
    std::size_t i = 0, j = 0;
    while (i < own.size() || j < kept.size()) {
      const std::size_t k = h.global.size();
      if (j == kept.size() || (i < own.size() && own[i][0] < kept[j][0])) {
        const auto [g, s, row] = own[i++];
        h.global.push_back(g);
        h.owned.push_back(1);
        P.copy_entry(k, slices[s].particles, row);
        if (impact) h.shear[k] = slices[s].shear[row];
      } else {
        const auto [g, s, row] = kept[j++];
        h.global.push_back(g);
        h.owned.push_back(0);
        P.position[k] = slices[s].partner_position[row];
      }
    }
  }
  own = {};
  kept = {};
  for (StateSlice& s : slices) s.particles = Particles(), s.shear = {}, s.partner_position = {};
  const auto entry_of = [&](std::uint64_t g) {
    return static_cast<std::size_t>(std::lower_bound(h.global.begin(), h.global.end(), g) -
                                    h.global.begin());
  };
  // the rows of every slice in (a, b) order of the held entries; a pair twice is damaged
  auto order_of = [&](auto pairs_of, const char* which) {
    std::vector<std::array<std::size_t, 4>> order;  // a, b, slice, row
    for (std::size_t s = 0; s < slices.size(); ++s) {
      const std::vector<GlobalPair>& pair = pairs_of(slices[s]);
      for (std::size_t k = 0; k < pair.size(); ++k)
        order.push_back({entry_of(pair[k][0]), entry_of(pair[k][1]), s, k});
    }
    std::sort(order.begin(), order.end());
    for (std::size_t k = 1; k < order.size(); ++k)
      if (order[k][0] == order[k - 1][0] && order[k][1] == order[k - 1][1])
        throw InputError(fmt::format("{}: damaged: the {} of spheres {} and {} is in two slices",
                                     name, which, h.global[order[k][0]], h.global[order[k][1]]));
    return order;
  };
  auto assemble = [&](auto pairs_of, auto list_of, const char* which) {
    const auto order = order_of(pairs_of, which);
    Interactions out;
    out.resize(order.size());
    for (std::size_t k = 0; k < order.size(); ++k) {
      out.copy_entry(k, list_of(slices[order[k][2]]), order[k][3]);
      out.pair[k] = {static_cast<Index>(order[k][0]), static_cast<Index>(order[k][1])};
    }
    return out;
  };
  h.links = assemble(
      [](const StateSlice& s) -> const auto& { return s.link_pair; },
      [](const StateSlice& s) -> const auto& { return s.links; }, "link");
  for (StateSlice& s : slices) s.links = Interactions(), s.link_pair = {};
  h.contacts = assemble(
      [](const StateSlice& s) -> const auto& { return s.contact_pair; },
      [](const StateSlice& s) -> const auto& { return s.contacts; }, "contact");
  for (StateSlice& s : slices) s.contacts = Interactions(), s.contact_pair = {};
  {
    const auto order = order_of(
        [](const StateSlice& s) -> const auto& { return s.pore_pair; }, "pore water pair");
    for (const auto& [a, b, s, row] : order) {
      h.pore.pair.push_back({static_cast<Index>(a), static_cast<Index>(b)});
      h.pore.d0.push_back(slices[s].pore_d0[row]);
      h.pore.w.push_back(slices[s].pore_w[row]);
    }
  }
  return h;
}

fs::path slices_folder(const fs::path& file, int generation) {
  return fs::path(file.string() + ".slices-" + std::to_string(generation));
}

namespace {

/// The generation of slices the manifest at `file` names (0 or 1), or -1 (no readable manifest).
int generation_named(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) return -1;
  try {
    const std::string bytes = io::read_checkpoint_file(file);
    const auto sections = io::decode_checkpoint(bytes, file.string());
    for (const auto& [section, data] : sections) {
      if (section != "slices") continue;
      io::ByteReader r(data, file.string());
      (void)r.get<std::uint64_t>("slices.spheres");
      if (r.get<std::uint64_t>("slices.count") == 0) return -1;
      const std::string first = r.get_string("slices.file");
      const std::string stem = file.filename().string() + ".slices-";
      for (int g : {0, 1})
        if (first.rfind(stem + std::to_string(g) + "/", 0) == 0) return g;
    }
  } catch (const std::exception&) {
  }
  return -1;
}

/// The generation of slices a new checkpoint at `file` writes: not the one the manifest on disk
/// names. Only one folder there: the other (a manifest names no folder that is not there); both
/// (a crash left the older): the one the manifest does not name, read from it.
double new_generation(const fs::path& file) {
  std::error_code ec;
  const bool zero = fs::exists(slices_folder(file, 0), ec),
             one = fs::exists(slices_folder(file, 1), ec);
  if (zero != one) return zero ? 1 : 0;
  if (!zero) return 0;
  return generation_named(file) == 0 ? 1 : 0;
}

std::string slice_file_name(int rank) { return fmt::format("slice-{:05}.satdem-slice", rank); }

/// The FNV-1a 64 a container's header holds (the checkpoint layout: offset 24).
std::uint64_t header_checksum(std::string_view bytes) {
  std::uint64_t h = 0;
  if (bytes.size() >= io::kCheckpointHeaderSize) std::memcpy(&h, bytes.data() + 24, sizeof h);
  return h;
}

}  // namespace

void save_state_by_slices(const fs::path& file, const ScenarioSource& source,
                          const Decomposition& d, const Simulation& sim, const LabTest::State& test,
                          const RunState& st, const parallel::Comm& comm) {
  std::uint64_t mine = 0;
  for (const std::uint8_t o : d.plan.owned) mine += o;
  const auto total = static_cast<std::uint64_t>(comm.sum(static_cast<std::int64_t>(mine)));
  // the counts of the whole run (collective), as gather_simulation() gives them
  Simulation::NeighborState ns = neighbor_state_to_store(sim, comm);
  // the generation the manifest on disk does not name; its folder emptied by rank 0
  const int generation = static_cast<int>(comm.max(comm.rank() == 0 ? new_generation(file) : 0));
  const fs::path folder = slices_folder(file, generation);
  std::string error;
  if (comm.rank() == 0) try {
      fs::remove_all(folder);
      fs::create_directories(folder);
    } catch (const std::exception& e) {
      error = fmt::format("{}: cannot make the folder of the checkpoint's slices: {}",
                          folder.string(), e.what());
    }
  throw_if_any<std::runtime_error>(comm, error);
  std::string slice = encode_slice(d, sim, total);
  try {
    io::write_file_atomic(folder / slice_file_name(comm.rank()), slice);
  } catch (const std::exception& e) {
    error = e.what();
  }
  throw_if_any<std::runtime_error>(comm, error);
  // rank 0 learns every slice's size, checksum and sphere count
  std::vector<std::vector<std::byte>> out(static_cast<std::size_t>(comm.size()));
  {
    parallel::Writer w(out[0]);
    w.put(static_cast<std::uint64_t>(slice.size()));
    w.put(header_checksum(slice));
    w.put(mine);
  }
  slice = {};
  const auto in = comm.exchange_bytes(out);
  if (comm.rank() == 0) try {
      SliceList list;
      list.spheres = total;
      const std::string prefix =
          file.filename().string() + ".slices-" + std::to_string(generation) + "/";
      for (std::size_t q = 0; q < in.size(); ++q) {
        parallel::Reader r(in[q]);
        SliceEntry e;
        e.file = prefix + slice_file_name(static_cast<int>(q));
        e.bytes = r.get<std::uint64_t>();
        e.checksum = r.get<std::uint64_t>();
        e.spheres = r.get<std::uint64_t>();
        list.slices.push_back(std::move(e));
      }
      // the manifest: the run's state without its spheres (what every rank holds whole)
      Simulation g;
      copy_global_objects(sim, g);
      g.projectile.shear.clear();
      g.set_neighbor_state(std::move(ns));
      io::write_file_atomic(file, encode_state(source, g, test, st, {}, &list));
      // the older slices are no checkpoint's now
      std::error_code ec;
      fs::remove_all(slices_folder(file, 1 - generation), ec);
    } catch (const std::exception& e) {
      error = e.what();
    }
  throw_if_any<std::runtime_error>(comm, error);
}

namespace {

void check_spheres_against_summary(const DecodedState& d, std::uint64_t spheres,
                                   const fs::path& file) {
  if (spheres != d.st.summary.value("spheres", std::uint64_t{0}))
    throw InputError(fmt::format("{}: damaged: the state has {} spheres, its summary says {}",
                                 file.string(), spheres,
                                 d.st.summary.value("spheres", std::uint64_t{0})));
}

/// Slice k of the manifest `d` read from `file`'s folder, checked against its entry.
StateSlice read_slice(const fs::path& file, const DecodedState& d, std::size_t k) {
  const SliceEntry& e = d.slices->slices[k];
  const fs::path path = file.parent_path() / e.file;
  std::error_code ec;
  if (!fs::exists(path, ec))
    throw InputError(
        fmt::format("{}: missing: a slice the checkpoint {} names (a checkpoint by "
                    "slices is its manifest and the folder beside it)",
                    path.string(), file.string()));
  const std::string bytes = io::read_checkpoint_file(path);
  const std::string name = path.string();
  if (bytes.size() != e.bytes || header_checksum(bytes) != e.checksum)
    throw InputError(fmt::format(
        "{}: not the slice the checkpoint {} names ({} bytes with checksum {:016x}, the manifest "
        "says {} with {:016x}): a slice of another checkpoint, or a damaged one",
        name, file.string(), bytes.size(), header_checksum(bytes), e.bytes, e.checksum));
  StateSlice s = decode_slice(bytes, name, d.slices->spheres);
  if (s.global.size() != e.spheres)
    throw InputError(fmt::format("{}: inconsistent: {} spheres, the manifest says {}", name,
                                 s.global.size(), e.spheres));
  return s;
}

/// The held state into the decoded one's simulation.
void take_held(DecodedState& d, HeldState&& h) {
  d.sim.particles = std::move(h.particles);
  if (d.sim.projectile.enabled) d.sim.projectile.shear = std::move(h.shear);
  d.sim.links = std::move(h.links);
  d.sim.contacts = std::move(h.contacts);
  d.sim.set_pore_water_pairs(std::move(h.pore));
  d.held_global = std::move(h.global);
  d.held_owned = std::move(h.owned);
}

/// Every sphere of the run held by exactly one rank (collective): each rank sends the indices it
/// owns to the rank of their block (8 bytes per sphere), which counts them. Returns the first
/// defect found on this rank (empty: none).
std::string check_each_sphere_once(const std::vector<std::size_t>& global,
                                   const std::vector<std::uint8_t>& owned, std::uint64_t total,
                                   const parallel::Comm& comm, const fs::path& file) {
  const auto ranks = static_cast<std::uint64_t>(comm.size());
  const auto block_of = [&](std::uint64_t g) {
    return static_cast<std::size_t>(g * ranks / total);
  };
  std::vector<std::vector<std::byte>> out(static_cast<std::size_t>(ranks));
  for (std::size_t k = 0; k < global.size(); ++k)
    if (owned[k])
      parallel::Writer(out[block_of(global[k])]).put(static_cast<std::uint64_t>(global[k]));
  const auto in = comm.exchange_bytes(out);
  out = {};
  const auto q = static_cast<std::uint64_t>(comm.rank());
  const std::uint64_t lo = (q * total + ranks - 1) / ranks,
                      hi = ((q + 1) * total + ranks - 1) / ranks;
  std::vector<std::uint8_t> seen(static_cast<std::size_t>(hi - lo), 0);
  std::string defect;
  for (const auto& message : in) {
    parallel::Reader r(message);
    while (!r.done()) {
      const auto g = r.get<std::uint64_t>();
      if (g < lo || g >= hi)
        throw std::logic_error("check_each_sphere_once: a sphere off its block");
      if (seen[g - lo]++ && defect.empty())
        defect = fmt::format("{}: damaged: sphere {} is in two slices", file.string(), g);
    }
  }
  for (std::uint64_t g = lo; g < hi && defect.empty(); ++g)
    if (!seen[g - lo])
      defect = fmt::format("{}: damaged: sphere {} is in no slice", file.string(), g);
  return defect;
}

}  // namespace

DecodedState read_state(const fs::path& file) {
  DecodedState d = decode_state(io::read_checkpoint_file(file), file.string());
  if (!d.slices) {
    check_spheres_against_summary(d, d.sim.particles.size(), file);
    return d;
  }
  check_spheres_against_summary(d, d.slices->spheres, file);
  std::vector<StateSlice> slices;
  for (std::size_t k = 0; k < d.slices->slices.size(); ++k)
    slices.push_back(read_slice(file, d, k));
  HeldState h = held_state_of(slices, d.sim.projectile.enabled, file.string());
  slices = {};
  for (std::size_t k = 0; k < h.global.size(); ++k)
    if (h.global[k] != k || !h.owned[k])
      throw InputError(fmt::format("{}: damaged: sphere {} is in no slice", file.string(),
                                   std::min<std::size_t>(k, h.global[k])));
  if (h.global.size() != d.slices->spheres)
    throw InputError(
        fmt::format("{}: damaged: sphere {} is in no slice", file.string(), h.global.size()));
  take_held(d, std::move(h));
  d.held_global.clear();  // the whole state: entry k is sphere k
  d.held_owned.clear();
  return d;
}

std::int64_t validate_checkpoint_file(const fs::path& file) {
  DecodedState d = decode_state(io::read_checkpoint_file(file), file.string());
  if (!d.slices) {
    check_spheres_against_summary(d, d.sim.particles.size(), file);
    return d.st.steps;
  }
  check_spheres_against_summary(d, d.slices->spheres, file);
  std::vector<std::uint8_t> seen(static_cast<std::size_t>(d.slices->spheres), 0);
  for (std::size_t k = 0; k < d.slices->slices.size(); ++k) {
    const StateSlice s = read_slice(file, d, k);
    if (d.sim.projectile.enabled ? s.shear.size() != s.global.size() : !s.shear.empty())
      throw InputError(fmt::format("{}: damaged: a slice {} the projectile's springs",
                                   file.string(), d.sim.projectile.enabled ? "lacks" : "holds"));
    for (const std::uint64_t g : s.global)
      if (seen[static_cast<std::size_t>(g)]++)
        throw InputError(fmt::format("{}: damaged: sphere {} is in two slices", file.string(), g));
  }
  const auto missing = std::find(seen.begin(), seen.end(), 0);
  if (missing != seen.end())
    throw InputError(fmt::format("{}: damaged: sphere {} is in no slice", file.string(),
                                 missing - seen.begin()));
  return d.st.steps;
}

DecodedState read_state_over_ranks(const fs::path& file, const parallel::Comm& comm) {
  DecodedState d;
  std::string shared, refused;
  double sliced = 0;
  if (comm.rank() == 0) try {
      std::string bytes = io::read_checkpoint_file(file);
      d = decode_state(bytes, file.string());
      if (d.slices) {
        check_spheres_against_summary(d, d.slices->spheres, file);
        shared = std::move(bytes);  // the manifest: every rank decodes it
        sliced = 1;
      } else {
        bytes = {};
        check_spheres_against_summary(d, d.sim.particles.size(), file);
        shared = encode_globals(d);
      }
    } catch (const InputError& e) {
      refused = e.what();
    }
  throw_if_any<InputError>(comm, refused);
  sliced = comm.max(sliced);
  std::vector<std::vector<std::byte>> out(static_cast<std::size_t>(comm.size()));
  if (comm.rank() == 0) {
    const auto* b = reinterpret_cast<const std::byte*>(shared.data());
    for (std::size_t q = 1; q < out.size(); ++q) out[q].assign(b, b + shared.size());
  }
  shared = {};
  {
    const std::vector<std::vector<std::byte>> in = comm.exchange_bytes(out);
    out = {};
    if (comm.rank() != 0) {
      const std::string bytes(reinterpret_cast<const char*>(in[0].data()), in[0].size());
      d = decode_state(bytes, file.string(), true);
    }
  }
  if (!(sliced > 0)) return d;
  // by slices: this rank's share of them, a contiguous run
  auto ns = d.sim.neighbor_state();
  if (comm.rank() != 0) ns.broken_total = 0;  // the global count is the sum of the ranks'
  d.sim.set_neighbor_state(std::move(ns));
  const std::size_t count = d.slices->slices.size();
  const auto ranks = static_cast<std::size_t>(comm.size()),
             q = static_cast<std::size_t>(comm.rank());
  std::vector<StateSlice> slices;
  try {
    for (std::size_t k = q * count / ranks; k < (q + 1) * count / ranks; ++k)
      slices.push_back(read_slice(file, d, k));
  } catch (const InputError& e) {
    refused = e.what();
  }
  throw_if_any<InputError>(comm, refused);
  HeldState h;
  try {
    h = held_state_of(slices, d.sim.projectile.enabled, file.string());
  } catch (const InputError& e) {
    refused = e.what();
  }
  slices = {};
  throw_if_any<InputError>(comm, refused);
  refused = check_each_sphere_once(h.global, h.owned, d.slices->spheres, comm, file);
  throw_if_any<InputError>(comm, refused);
  take_held(d, std::move(h));
  return d;
}

CheckpointBytes checkpoint_bytes(const fs::path& file) {
  CheckpointBytes b;
  std::error_code ec;
  const auto size = fs::file_size(file, ec);
  if (!ec) b.file = double(size);
  for (int g : {0, 1}) {
    const fs::path folder = slices_folder(file, g);
    if (!fs::is_directory(folder, ec)) continue;
    std::size_t count = 0;
    for (const auto& entry : fs::directory_iterator(folder, ec)) {
      const auto s = entry.file_size(ec);
      if (ec) continue;
      b.slices.total += double(s);
      b.slices.largest = std::max(b.slices.largest, double(s));
      ++count;
    }
    b.slices.count = std::max(b.slices.count, count);
  }
  return b;
}

void remove_slices(const fs::path& file) {
  std::error_code ec;
  for (int g : {0, 1}) fs::remove_all(slices_folder(file, g), ec);
}

void remove_checkpoint(const fs::path& file) {
  fs::remove(file);
  for (int g : {0, 1}) fs::remove_all(slices_folder(file, g));
}

}  // namespace satdem
