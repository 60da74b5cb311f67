// The law table's row "saturated": the saturated concrete law of docs/MODEL.md
// (model/saturated_law.hpp), links in the vectorised form of the force loop
// (detail::LinkForm::Saturated), residual contacts one call per entry.
#pragma once

#include <cmath>

#include "engine/force_loop.hpp"
#include "model/saturated_law.hpp"

namespace satdem::laws {

struct SaturatedLaw {
  static constexpr detail::LinkForm kLinks = detail::LinkForm::Saturated;
  const model::LinkParams& p;
  double tan_phi = std::tan(p.link_friction_angle());  ///< eq. 24, once per stage
  model::LinkResponse link(const model::InteractionGeometry& g, const model::InteractionStrain& k,
                           const model::LinkHistory& h) const {
    return model::saturated_link(p, g, k, h);
  }
  model::LinkResponse contact(const model::InteractionGeometry& g,
                              const model::InteractionStrain& k,
                              const model::LinkHistory& h) const {
    return model::residual_contact(p, g, k, h);
  }
};

}  // namespace satdem::laws
