// The law table's row "elastic": plain elasticity, links never break (model/elastic_law.hpp).
// Its links take the vectorised form of the force loop (detail::LinkForm::Elastic).
#pragma once

#include "engine/force_loop.hpp"
#include "model/elastic_law.hpp"

namespace satdem::laws {

struct ElasticLaw {
  static constexpr detail::LinkForm kLinks = detail::LinkForm::Elastic;
  const model::LinkParams& p;
  /// The law for one force stage of `sim` (force_stage<Law>).
  static ElasticLaw make(const Simulation& sim) { return {sim.settings.params}; }
  model::LinkResponse link(const model::InteractionGeometry& g, const model::InteractionStrain& k,
                           const model::LinkHistory& h) const {
    return model::elastic_link(p, g, k, h);
  }
  model::LinkResponse contact(const model::InteractionGeometry& g,
                              const model::InteractionStrain& k,
                              const model::LinkHistory& h) const {
    return model::elastic_contact(p, g, k, h);
  }
};

}  // namespace satdem::laws
