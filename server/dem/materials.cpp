#include "server/dem/materials.h"

#include "server/dem/contact/effective.h"

namespace snowpile::dem {

InteractionTable::InteractionTable(std::vector<MaterialProps> materials)
    : materials_(std::move(materials)), n_(materials_.size()), table_(n_ * n_) {
  for (size_t a = 0; a < n_; ++a) {
    for (size_t b = 0; b < n_; ++b) set(a, b, PairInput{});
  }
}

void InteractionTable::set(size_t a, size_t b, const PairInput& input) {
  const auto& ma = materials_[a];
  const auto& mb = materials_[b];
  contact::PairParams p;
  p.e_eff_pa = contact::effective_youngs_modulus(ma.youngs_modulus_pa, ma.poisson_ratio, mb.youngs_modulus_pa,
                                                 mb.poisson_ratio);
  p.g_eff_pa = contact::effective_shear_modulus(ma.youngs_modulus_pa, ma.poisson_ratio, mb.youngs_modulus_pa,
                                                mb.poisson_ratio);
  p.work_of_adhesion_j_m2 = input.work_of_adhesion_j_m2;
  p.sliding_friction = input.sliding_friction;
  p.rolling_friction = input.rolling_friction;
  p.restitution = input.restitution;
  table_[a * n_ + b] = p;
  table_[b * n_ + a] = p;
}

}  // namespace snowpile::dem
