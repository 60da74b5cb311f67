// The Simulation: owns the state in flat arrays and advances it by one time step.
// One step reads top to bottom in Simulation::step(); see docs/ARCHITECTURE.md.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <exception>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "core/exact_sum.hpp"
#include "core/types.hpp"
#include "model/distortion.hpp"
#include "model/link_params.hpp"
#include "model/pore_pressure.hpp"
#include "model/rate_effect.hpp"
#include "parallel/comm.hpp"
#include "state/interactions.hpp"
#include "state/particles.hpp"
#include "state/projectile.hpp"
#include "state/walls.hpp"

namespace satdem {

using model::FitEntry;

struct EngineSettings {
  /// The interaction law by its key in the law table (engine/law_table.hpp): "elastic",
  /// "saturated"; an unknown key makes the force stage throw std::invalid_argument.
  std::string law = "elastic";
  model::LinkParams params;
  double damping = 0;  ///< Cundall local non-viscous damping coefficient in [0, 1)
  double dt = 0;       ///< time step [s]
  double skin = 0;  ///< Verlet skin [m]; the contact list is rebuilt when a sphere moved > skin/2
  /// The pore water (material.water_model): Printed is eq. 26-27 inside the link law;
  /// PorePressure replaces it by a per-sphere pressure (src/model/pore_pressure.hpp).
  model::WaterModel water_model = model::WaterModel::Printed;
  model::PorePressureParams pore;
  double link_density = 0;       ///< rho_l = sum(A D0) / V of the links at the start (PorePressure)
  double sample_saturation = 0;  ///< the sample's mean S_r (Undrained)
  /// Sum what the law dissipates at each step (Simulation::dissipation; the impact test's energy
  /// balance). Off: the force loop's fastest form, without the dissipation.
  bool track_energy = false;
  /// The links' tensile strength rising with their opening rate (material.tensile_dif; impact
  /// runs): off in the printed, rate-independent law.
  model::TensileRateEffect tensile_rate;
  /// A half-skin per sphere (the impact test): at each rebuild, sphere i gets
  /// h_i = clamp(kSkinSteps |v_i| dt, skin / 2, kSkinCapFactor skin / 2), its candidates are the
  /// pairs closer than r_i + r_j + h_i + h_j, and the list is rebuilt when a sphere moved more than
  /// its own h_i. Fast spheres (fragments in flight, the spheres ahead of the nose) then force a
  /// rebuild every ~kSkinSteps steps instead of every one or two. Off: one half-skin, skin / 2.
  /// Which pairs are candidates changes no force (a candidate apart keeps no memory: the same
  /// history either way, Neighbors.AdaptiveSkinGivesTheSameRun).
  bool adaptive_skin = false;
  static constexpr double kSkinSteps = 16;
  static constexpr double kSkinCapFactor = 4;
};

/// What the interactions' law dissipated since the start, by mechanism [J] (track_energy).
struct Dissipation {
  double damage = 0;      ///< tensile damage, and what links let go when they break
  double compaction = 0;  ///< compaction (eq. 21-23)
  double slip = 0;        ///< plastic slip on the shear caps, contacts' friction and release
  double total() const { return damage + compaction + slip; }
};

/// What observers see after a force evaluation. Stresses tension positive unless named otherwise.
struct Observation {
  Mat3 stress = Mat3::Zero();   ///< Love-Weber average over links, contacts and wall contacts [Pa]
  double kinetic_energy = 0;    ///< translational + rotational [J]
  double unbalanced_force = 0;  ///< mean |net force| on free spheres / mean |interaction force|
  std::size_t intact_links = 0;
  std::size_t broken_links = 0;     ///< links broken since the start
  std::size_t active_contacts = 0;  ///< residual contacts currently touching
  std::size_t links_at_cap = 0;     ///< links sliding on their shear cap
};

/// Wall time spent in each stage of Simulation::step() [s], summed over the steps since the
/// Simulation was made (timings, not state: a checkpoint does not carry them). Five clock reads
/// per step (seven on a rebuild), about 0.1 us against hundreds for the step itself.
struct StageTimes {
  double neighbors = 0;  ///< update_neighbors(): full rebuilds and the merge of broken links' pairs
  double forces = 0;     ///< the force stage: Verlet check, links, contacts, gather, wall contacts
  double integrate = 0;  ///< integrate(): velocities, positions, spins
  double walls = 0;      ///< move_walls(): wall motion and servo
  std::int64_t steps = 0;
};

class Simulation {
 public:
  Particles particles;
  Interactions links;     ///< cohesive links, created once (eq. 2)
  Interactions contacts;  ///< residual contact candidates (Verlet list); active when touching
  Walls walls;
  Projectile projectile;    ///< the impact test's rigid projectile (off unless enabled)
  Dissipation dissipation;  ///< with settings.track_energy
  EngineSettings settings;
  double time = 0;
  std::int64_t step_count = 0;
  double reference_volume = 0;  ///< volume for the stress average when there are no walls [m^3]
  StageTimes stage_times;       ///< where step() spends its time (timing.json, bench/parts.sh)

  /// The part of a decomposed run this Simulation is (domain/local_domain.hpp, docs/PARALLEL.md):
  /// which of its spheres it owns, the others being ghosts (empty: it owns every one), and the
  /// communicator its global sums go through (null: this process alone). Every global quantity
  /// (the walls' and the projectile's forces, observe(), the energies and the dissipation)
  /// counts each owned sphere once and each interaction once over all ranks (by the owner of
  /// its first sphere, or half with each of its spheres), sums exactly (ExactSum) and adds the
  /// ranks' sums, so that it has the same bits on any number of ranks and threads. Those calls
  /// are collective: every rank makes them, in the same order.
  struct Part {
    std::vector<std::uint8_t> owned;
    const parallel::Comm* comm = nullptr;
    std::vector<std::size_t> global;  ///< each sphere's index in the whole run (empty: its own)
    /// The halo plan's lists (parallel::HaloPlan::send, receive): per peer rank, the local
    /// entries this rank sends it and the ghosts it receives from it (exchange_ghost_values()).
    std::vector<std::vector<std::size_t>> send, receive;
  };
  void set_part(Part p) { part_ = std::move(p); }
  const Part& part() const { return part_; }
  bool owns(std::size_t i) const { return part_.owned.empty() || part_.owned[i] != 0; }
  std::size_t global_index(std::size_t i) const {
    return part_.global.empty() ? i : part_.global[i];
  }
  /// Whether this is one part of a run over several ranks.
  bool decomposed() const { return part_.comm != nullptr && part_.comm->size() > 1; }
  /// The rounded sums over every rank of this part's accumulators (collective).
  template <std::size_t K>
  std::array<double, K> global_values(std::array<ExactSum, K> local) const {
    if (part_.comm) part_.comm->sum(std::span<ExactSum>(local));
    std::array<double, K> v{};
    for (std::size_t c = 0; c < K; ++c) v[c] = local[c].value();
    return v;
  }
  /// Collective on a decomposed run (nothing otherwise): every ghost's `per_sphere` values, which
  /// pack(k, out) writes for an owned entry k, take those of its owner through unpack(k, in). The
  /// per-sphere fields computed from a sphere's own pairs (the pore water, the distortion), which
  /// a ghost cannot compute without the pairs its rank does not hold.
  void exchange_ghost_values(std::size_t per_sphere,
                             const std::function<void(std::size_t, double*)>& pack,
                             const std::function<void(std::size_t, const double*)>& unpack) const;
  /// The smallest over every rank of a value (collective).
  double global_minimum(double local) const { return part_.comm ? part_.comm->min(local) : local; }
  /// The sum over every rank of an integer (collective).
  std::int64_t global_count(std::int64_t local) const {
    return part_.comm ? part_.comm->sum(local) : local;
  }

  /// Sets masses and inertias from the density (times mass_scale, density scaling) and radii.
  void set_density(double density, double mass_scale = 1.0);

  /// Creates a link between every pair with I_r (R_a + R_b) >= D0 (MODEL.md 1, eq. 2).
  /// Call once, after the particles are in place.
  void create_links(double interaction_radius);

  /// Estimate of the critical time step from each sphere's summed link, contact and wall
  /// stiffnesses, for translation and rotation (MODEL.md 9): min_i sqrt(m_i / K_i).
  double critical_time_step() const;
  /// critical_time_step() to the bit, for a caller that asks again and again while few spheres'
  /// interactions change (the time-step guard of an impact, at every list change): each sphere's
  /// spring sums are kept, and recomputed only for the spheres of links that broke or were
  /// retired since the last call (their pairs joined the contacts then); a search of the whole
  /// sample, another sphere count or forget_spring_sums() make it compute them all again. Each
  /// sphere sums its interactions in its fixed CSR order, which is the order in which
  /// critical_time_step() adds them: the same bits.
  double tracked_critical_time_step() const;
  /// Drops the sums tracked_critical_time_step() keeps (whoever replaces the lists wholesale).
  void forget_spring_sums() const { spring_.valid = false; }

  /// The stability limit of the explicit scheme itself, 2 / omega_max, with omega_max^2 the
  /// largest eigenvalue of M^-1 K: K the stiffness of every unbroken link and contact candidate
  /// linearised at its current normal (the compressive law's stiffest branch, shear, bending and
  /// twisting springs, and the coupling of the spheres' rotations and translations through the
  /// contact point's arm), every sphere touching a wall on each axis and the projectile (MODEL.md
  /// 9). By Lanczos (core/lanczos.hpp), from above (the Ritz value plus its residual). It is
  /// larger than critical_time_step(), which bounds each sphere on its own (the bound sums its
  /// springs as if its neighbours were fixed); time.step_estimate = "eigenvalue" uses it. The
  /// pore-pressure water (whose stiffness couples all of a sphere's pairs) is not in it.
  struct StabilityLimit {
    double dt = 0;        ///< 2 / sqrt(lambda_max) [s]
    double lambda = 0;    ///< the upper estimate of lambda_max [1/s^2]
    int iterations = 0;   ///< Lanczos steps (each one product with K)
    double residual = 0;  ///< of the Ritz value, relative to it
  };
  /// On a decomposed run (`over_ranks`, collective) the limit of the whole sample, with the
  /// same bits on any number of ranks: each product reads the ghosts' entries from their owners
  /// and the dot products sum the owned spheres' entries exactly over the ranks. Without
  /// `over_ranks`, this rank's part alone (its ghosts as spheres with only the interactions it
  /// holds): a local estimate, the time-step guard's on its own schedule.
  StabilityLimit stability_limit(bool over_ranks = true) const;

  /// Called between the force evaluation and the integration: it sees positions, walls and the
  /// forces of one instant. It must not change the state.
  using Observer = std::function<void(const Simulation&)>;

  /// Advances by one time step: neighbours, forces, observer, integration, walls.
  void step(const Observer* observer = nullptr);

  /// Evaluates every interaction at the current positions and half-step velocities and gathers
  /// forces and torques on the particles and the walls, as the next step() would, without
  /// changing anything else: the stored state of the interactions (normals, shear and bending
  /// vectors, the law's history, flags) and the broken-link counters are kept, so calling it
  /// twice gives the same forces and leaves the same state.
  void compute_forces();
  /// The force stage of step() on its own: compute_forces(), then the interactions keep their
  /// new state (this step's shear and bending increments, the law's history, broken links), as
  /// step() does before it integrates; the particles do not move. Tests that drive the spheres
  /// kinematically, and the benchmark of the force stage, call it once per step.
  void advance_interactions();

  Observation observe() const;

  /// The pore pressure u of each sphere at the last force evaluation [Pa] (PorePressure; empty
  /// with the printed water).
  const std::vector<double>& pore_pressure() const { return pore_u_; }
  /// Per sphere, > 0 where its links use lambda(S_r) of eq. 28 (the pore water's
  /// material.water_lambda_gate): its pore pressure, or 1 where its compaction is past the closure.
  const std::vector<double>& lambda_gate() const {
    return settings.pore.lambda_on_compaction &&
                   settings.water_model == model::WaterModel::PorePressure
               ? pore_past_closure_
               : pore_u_;
  }
  /// WaterModel::Undrained: the sample's one pressure u [Pa], set by the lab test from its walls
  /// after each step; every sphere's entry, so that the law uses lambda(S_r) where u > 0.
  void set_uniform_pore_pressure(double u) { pore_u_.assign(particles.size(), u); }
  /// Computes the pore pressure of every sphere from the current positions (PorePressure): the
  /// compaction of its intact links and touching contacts, `pore.smoothing` neighbour averages,
  /// eq. 27 beyond the closure. Called by the force stage; public for the tests.
  void update_pore_pressure();
  /// link.shear_compaction > 0 with the saturated law: each sphere's distortion, the equivalent
  /// deviatoric strain sqrt(2/3 dev E : dev E) of the best-fit deformation gradient F of its
  /// intact links (E = (F^T F - I) / 2, F fitted from the initial to the current pair vectors,
  /// weights A D0), 0 where fewer than three independent links are left
  void update_sphere_distortion();
  bool uses_sphere_distortion() const {
    return settings.law == "saturated" && settings.params.shear_compaction > 0;
  }
  const std::vector<double>& sphere_distortion() const { return sphere_distortion_; }
  /// PorePairs::Initial: adds the water's pair forces (of the potential, update_pore_pressure())
  /// to the spheres' forces.
  void add_pore_pair_forces();
  /// The pore water's own pairs (water_pairs = "initial" or "deformation"): the links as they
  /// were at the first force evaluation, broken or not since, with their D0 and weight A D0, in
  /// pair order (empty before the first evaluation and with another water). A checkpoint and a
  /// decomposed run carry them (the links themselves drop their broken ones).
  struct PoreWaterPairs {
    std::vector<std::array<Index, 2>> pair;
    std::vector<double> d0, w;
  };
  PoreWaterPairs pore_water_pairs() const { return {pore_pairs_, pore_d0_, pore_w_}; }
  void set_pore_water_pairs(PoreWaterPairs p) {
    pore_pairs_ = std::move(p.pair);
    pore_d0_ = std::move(p.d0);
    pore_w_ = std::move(p.w);
    pore_csr_.valid = false;
  }
  /// The saturated law with material.water_model = "pore_pressure".
  bool uses_pore_pressure() const {
    return settings.law == "saturated" && settings.water_model == model::WaterModel::PorePressure;
  }
  /// ... and its water's forces on the interactions themselves (water_pairs = "intact").
  bool pore_pressure_on_interactions() const {
    return uses_pore_pressure() && settings.pore.pairs == model::PorePairs::Intact;
  }

  /// Stored elastic energy of the links and contacts evaluated as linear elastic springs
  /// (exact for the "elastic" law) plus the wall springs [J].
  double elastic_energy() const;
  /// The energy the links and contacts store at the current positions with their stored state,
  /// by their law: elastic_energy() for "elastic" (walls included), model/link_energy.hpp for
  /// "saturated" [J]. The printed water only (not the pore-pressure prototype's).
  double stored_energy() const;

  /// Each sphere's pushes from the six walls at the last evaluation (low and high wall of each
  /// axis) [N]: what observe() and the wall springs' energy read. A decomposed run's migration
  /// (domain/local_domain.hpp) carries them with the spheres.
  const std::vector<std::array<double, 6>>& wall_pushes() const { return wall_force_of_particle_; }
  void set_wall_pushes(std::vector<std::array<double, 6>> p) {
    wall_force_of_particle_ = std::move(p);
  }

  /// Forces a rebuild of the contact list at the next step.
  void invalidate_neighbors() { neighbors_valid_ = false; }
  /// Times the contact candidate list changed: full rebuilds, and additions of the pairs of links
  /// that broke while the list still held.
  std::size_t neighbor_rebuilds() const { return rebuilds_; }
  /// How many of those were searches of the whole sample (the others only added broken links'
  /// pairs); a diagnostic of this object's life, not carried by checkpoints.
  std::size_t neighbor_searches() const { return searches_; }
  std::size_t total_broken_links() const { return broken_total_; }
  double wall_stiffness(Index i) const;
  /// The projectile's normal contact stiffness with sphere i (model::projectile_normal_stiffness).
  double projectile_stiffness(Index i) const;

  /// The neighbour-list state a checkpoint carries: positions at the last rebuild, validity,
  /// counters. The per-particle adjacency is not part of it: it is rebuilt from the links and
  /// contacts, in their order, at the next step, which gives the same gather order.
  struct NeighborState {
    bool valid = false;
    std::vector<Vec3> position_at_rebuild;
    std::size_t rebuilds = 0;
    std::size_t broken_total = 0;
    bool links_broke = false;
    std::vector<double> half_skin;  ///< per sphere at the last rebuild (adaptive_skin), or empty
  };
  NeighborState neighbor_state() const {
    return {neighbors_valid_, position_at_rebuild_, rebuilds_,
            broken_total_,    links_broke_,         half_skin_};
  }
  void set_neighbor_state(NeighborState s) {
    neighbors_valid_ = s.valid;
    position_at_rebuild_ = std::move(s.position_at_rebuild);
    rebuilds_ = s.rebuilds;
    broken_total_ = s.broken_total;
    links_broke_ = s.links_broke;
    half_skin_ = std::move(s.half_skin);
    adjacency_valid_ = false;
    link_adjacency_valid_ = false;
    spring_.valid = false;
  }

 private:
  /// An interaction's normal spring at the compressive law's stiffest branch, max(1, k_h) E A /
  /// D0 (MODEL.md 5), and its shear spring G A / D0 [N/m]: what both time-step estimates count.
  struct Springs {
    double normal = 0, shear = 0;
  };
  Springs springs_of(const model::InteractionGeometry& g) const {
    const auto& p = settings.params;
    return {std::max(1.0, p.k_h) * p.E * g.area / g.d0, p.G * g.area / g.d0};
  }
  void update_neighbors();
  /// Adds pairs (sorted, none of them a candidate yet) to the contact candidates, in order.
  void add_contact_candidates(const std::vector<std::array<Index, 2>>& pairs);
  /// Marks every broken link retired (kRetired), the newly retired ones' pairs into *newly in link
  /// order (if given); returns how many links are retired in all.
  std::size_t retire_broken_links(std::vector<std::array<Index, 2>>* newly);
  /// drop_broken_links() once `retired` is more than 1/32 of the links.
  void drop_retired_links_if_many(std::size_t retired);
  /// Removes every broken link (retired or not) from the link arrays, the others kept in order,
  /// and marks the links' adjacency for a rebuild; nothing if none is broken.
  void drop_broken_links();
  /// The CSRs below, from the links and contacts (a cache: const, for observe()).
  void build_adjacency() const;
  /// The exact sum of value(k) over the active entries of `inter` whose first sphere this part
  /// owns (not yet over the ranks).
  template <class F>
  ExactSum interaction_sum(const Interactions& inter, F&& value) const;
  template <class Law, bool IsContact>
  void evaluate(Interactions& inter, const Law& law, bool& any_broken);
  /// The parallel region of the force stage for one law (engine/force_loop.hpp): the neighbour
  /// check, links, contacts, then the spheres. Returns whether a sphere moved more than half the
  /// skin (then nothing was computed).
  template <class Law>
  bool force_region(const Law& law, bool check_neighbors, bool& links_broken);
  template <class Law>
  friend bool force_stage(Simulation& sim, bool check_neighbors, bool& links_broken);
  void count_broken_links();
  /// compute_forces(); with check_neighbors, first checks that no sphere moved more than half
  /// the skin since the last rebuild, in the same parallel region, and returns false without
  /// computing anything if one did.
  bool forces(bool check_neighbors);
  void gather_and_walls();
  /// The projectile's contacts with the spheres (after the interactions' forces are gathered):
  /// their forces on the spheres and the projectile, the shear springs, the energies.
  void add_projectile_forces();
  void integrate();
  void move_walls();
  void move_projectile();

  Part part_;
  bool neighbors_valid_ = false;
  mutable bool adjacency_valid_ = false;
  std::exception_ptr law_error_;  ///< an exception a law threw inside the force stage's region
  std::vector<Vec3> position_at_rebuild_;
  std::size_t searches_ = 0;
  std::vector<double> half_skin_;  ///< per sphere, with settings.adaptive_skin (else empty)
  /// Whether a sphere moved farther than its half-skin since the last rebuild.
  bool moved_past_skin(std::size_t i) const {
    const double h = half_skin_.empty() ? 0.5 * settings.skin : half_skin_[i];
    return (particles.position[i] - position_at_rebuild_[i]).squaredNorm() > h * h;
  }
  // Per particle, the interactions it takes part in, in a fixed order: its links in link order,
  // then its contacts in contact order, as two CSRs (entry = 2 k + side) so that a change of the
  // contact list (links breaking, at almost every step of an impact) rebuilds only the contacts'
  // rows; the links' are rebuilt when the links change (drop_broken_links(): once the retired
  // links are more than 1/32 of the list).
  mutable std::vector<std::int64_t> link_adjacency_offset_, link_adjacency_;
  mutable std::vector<std::int64_t> contact_adjacency_offset_, contact_adjacency_;
  mutable bool link_adjacency_valid_ = false;
  std::vector<std::array<double, 6>> wall_force_of_particle_;
  /// The projectile's contact per sphere at the last evaluation: whether it touches, and its
  /// force on the projectile (3), friction work and stored energy (add_projectile_forces()).
  std::vector<std::uint8_t> projectile_touch_;
  std::vector<std::array<double, 5>> projectile_part_;
  std::vector<std::array<Index, 2>> pore_pairs_;  ///< the links at the start (PorePairs::Initial)
  std::vector<double> pore_d0_, pore_w_;          ///< their D0 and weight A D0
  std::vector<double> pore_u_;                    ///< pore pressure per sphere [Pa]
  std::vector<double> sphere_distortion_;         ///< update_sphere_distortion()
  /// update_sphere_distortion()'s fit of each sphere's intact links (F_i = A_i M_i^-1): its
  /// entries (the other sphere, w dX), M_i^-1 and whether M_i spans three dimensions, kept while
  /// the link list (its CSR's generation) and the count of broken links stay the same
  struct DistortionFit {
    std::vector<std::int64_t> offset;  ///< per sphere, its intact links' entries
    std::vector<FitEntry> entries;
    std::vector<Mat3> minv;
    std::vector<std::uint8_t> spans;
    std::uint64_t generation = ~std::uint64_t{0};
    std::uint64_t breaks = ~std::uint64_t{0};  ///< link_break_events_ when built
  };
  DistortionFit distortion_fit_;
  /// Force stages in which a link held here broke (count_broken_links()): with the link CSR's
  /// generation, what tells the distortion's cache that its intact links changed.
  std::uint64_t link_break_events_ = 0;
  mutable std::uint64_t link_generation_ = 0;  ///< bumped when the link CSR is rebuilt
  /// The pore water's pairs per sphere (build_pore_csr()): fixed once the pairs are, with what
  /// does not change, W_i and (the deformation measure) ln det M_i of the initial pairs
  struct PoreCsr {
    std::vector<std::int64_t> offset, entries;  ///< entries 2 k + side, in pair order
    std::vector<double> weight;
    std::vector<double> log_det_m;
    std::vector<std::uint8_t> spans;
    std::vector<FitEntry> fit;  ///< per entry, the other sphere and w dX (the same order)
    std::size_t spheres = 0;
    bool valid = false;
  };
  PoreCsr pore_csr_;
  void build_pore_csr();
  mutable std::vector<std::vector<double>> ghost_out_, ghost_in_;  ///< exchange_ghost_values()
  /// Whether any sphere of the run has S_r > 0 (-1: not known yet; the saturations are fixed)
  int pore_any_wet_ = -1;
  std::vector<double> pore_eta_;           ///< the water's compression eta per sphere
  std::vector<double> pore_past_closure_;  ///< 1 where the compaction is past the closure, else 0
  std::vector<double> pore_scratch_;       ///< compaction sums and averages
  /// The last, partial block of the links [0] and of the contacts [1], padded to a full one
  /// (Simulation::evaluate)
  Interactions tail_block_[2];
  /// per link and per contact: what the last evaluation dissipated (3 each; track_energy)
  std::vector<double> link_dissipation_, contact_dissipation_;
  void add_dissipation();             ///< after a step's force stage: the sums into `dissipation`
  double wall_spring_energy() const;  ///< the wall contacts' springs at the last evaluation [J]
  std::size_t rebuilds_ = 0;
  std::size_t broken_total_ = 0;
  bool links_broke_ = false;
  /// tracked_critical_time_step()'s per-sphere spring sums (translation, rotation), for the
  /// search count and sphere count they were made with; `changed`: spheres whose links broke
  /// (count_broken_links()) or were retired (update_neighbors()) since
  struct SpringSums {
    std::vector<double> k_trans, k_rot;
    std::vector<Index> changed;
    std::size_t searches = 0, spheres = 0;
    bool valid = false;
  };
  mutable SpringSums spring_;
  /// What one unbroken interaction adds to each of its spheres in critical_time_step(): the
  /// stiffer of its normal and shear springs on the translation, its moment springs and the
  /// shear spring at the contact point's arm on the rotation
  struct SpringTerms {
    double trans = 0, rot = 0;
  };
  SpringTerms spring_terms(const model::InteractionGeometry& g, bool with_moments) const;
  /// the pore water's undrained stiffness on an interaction (water_in_time_step() only), with
  /// water_tangent(), the EOS tangent at the design pressure
  double water_spring(const model::InteractionGeometry& g, double tangent) const;
  double water_tangent() const;
  bool water_in_time_step() const;
  /// One sphere's spring sums over its interactions in CSR order (the CSRs valid)
  void sphere_spring_sums(std::size_t i, double& k_trans, double& k_rot) const;
  /// min sqrt(m / K) over the spheres from their spring sums, with the walls and the projectile
  double time_step_from_sums(const std::vector<double>& k_trans,
                             const std::vector<double>& k_rot) const;
};

}  // namespace satdem
