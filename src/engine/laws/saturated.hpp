// The law table's row "saturated": the saturated concrete law of docs/MODEL.md
// (model/saturated_law.hpp), links in the vectorised form of the force loop
// (detail::LinkForm::Saturated), residual contacts one call per entry.
#pragma once

#include <cmath>
#include <stdexcept>

#include "engine/force_loop.hpp"
#include "model/saturated_law.hpp"

namespace satdem::laws {

struct SaturatedLaw {
  static constexpr detail::LinkForm kLinks = detail::LinkForm::Saturated;
  const model::LinkParams& p;
  double tan_phi = std::tan(p.link_friction_angle());  ///< eq. 24, once per stage
  /// The per-sphere pore pressure (material.water_model = "pore_pressure"), or null: the printed
  /// water of eq. 26-27. With it the law sees S_r = 0 (dry envelope, no water term of its own).
  const double* pore_u = nullptr;
  /// With pore_u: per sphere, > 0 where its links use lambda(S_r) (Simulation::lambda_gate).
  const double* lambda_gate = nullptr;
  /// The tensile rate effect (material.tensile_dif), off in the printed law.
  model::TensileRateEffect rate{};
  /// Each sphere's distortion (Simulation::sphere_distortion) when the shear-enhanced compaction
  /// is on (link.shear_compaction > 0), or null.
  const double* distortion = nullptr;
  /// The law for one force stage of `sim` (force_stage<Law>).
  static SaturatedLaw make(const Simulation& sim) {
    SaturatedLaw law{sim.settings.params};
    law.rate = sim.settings.tensile_rate;
    if (sim.uses_sphere_distortion()) {
      if (sim.sphere_distortion().size() != sim.particles.size())
        throw std::logic_error("the distortion of every sphere is not set");
      law.distortion = sim.sphere_distortion().data();
    }
    if (sim.settings.water_model != model::WaterModel::Printed) {
      if (sim.pore_pressure().size() != sim.particles.size())
        throw std::logic_error("the pore pressure of every sphere is not set");
      law.pore_u = sim.pore_pressure().data();
      if (sim.lambda_gate().size() != sim.particles.size())
        throw std::logic_error("the lambda gate of every sphere is not set");
      law.lambda_gate = sim.lambda_gate().data();
    }
    return law;
  }
  model::InteractionGeometry skeleton(const model::InteractionGeometry& g) const {
    return pore_u == nullptr ? g : model::InteractionGeometry{g.area, g.d0, 0.0};
  }
  model::LinkResponse link(const model::InteractionGeometry& g, const model::InteractionStrain& k,
                           const model::LinkHistory& h) const {
    return model::saturated_link(p, skeleton(g), k, h);
  }
  model::LinkResponse contact(const model::InteractionGeometry& g,
                              const model::InteractionStrain& k,
                              const model::LinkHistory& h) const {
    return model::residual_contact(p, skeleton(g), k, h);
  }
};

}  // namespace satdem::laws
