// The saturated concrete link law (MODEL.md 3-8, paper eq. 11-28) and the residual contact law,
// with the signature of the elastic laws in elastic_law.hpp. Both are pure: parameters, the
// interaction's geometry, this step's kinematics and the stored history go in; stresses, moments,
// the updated history and the dissipated energy come out. No allocation, no exception except for
// truly invalid states (the water EOS pole, excluded by validate()).
#pragma once

#include "model/interaction.hpp"
#include "model/link_params.hpp"

namespace satdem::model {

/// A cohesive link: tensile damage and breakage (eq. 19-20), three-phase compression with
/// unloading/reloading (eq. 21-23, 25), pore water (eq. 26-27), the shear cap with radial return
/// (eq. 24, 28) and elastic bending and twisting (eq. 15-18). Once kappa >= eps_f the response is
/// broken with zero forces, now and for any later call with that history.
LinkResponse saturated_link(const LinkParams& p, const InteractionGeometry& g,
                            const InteractionStrain& k, const LinkHistory& h);

/// A residual contact (MODEL.md 8), g.d0 = R_a + R_b: the compressive law of the link (with the
/// pair's S_r, water included) and no tension, Coulomb friction |sigma_s| <= tan(Phi_c) s with s
/// the skeleton's compressive stress, no cohesion, no moments. Separated (eps_n >= 0): no force,
/// the shear strain is forgotten.
LinkResponse residual_contact(const LinkParams& p, const InteractionGeometry& g,
                              const InteractionStrain& k, const LinkHistory& h);

}  // namespace satdem::model
