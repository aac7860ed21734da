#pragma once
/// Materials and the per-pair parameter table resolved once before a run, so the
/// inner loop indexes a flat array and never looks up a name.
#include <string>
#include <vector>

#include "server/dem/contact/pair_model.h"

namespace snowpile::dem {

struct MaterialProps {
  std::string name;
  double youngs_modulus_pa = 9.7e9;  // ice, thesis table 3.2
  double poisson_ratio = 0.31;
  double density_kg_m3 = 920.0;
};

/// User-facing pair parameters (thesis table 4.1); E* and G* are derived.
struct PairInput {
  double work_of_adhesion_j_m2 = 0.0;
  double sliding_friction = 0.0;
  double rolling_friction = 0.0;
  double restitution = 1.0;
};

class InteractionTable {
 public:
  explicit InteractionTable(std::vector<MaterialProps> materials);

  /// Sets the pair (a, b) and (b, a); derives E* (eq. 2.13) and G* (Mindlin).
  void set(size_t a, size_t b, const PairInput& input);

  const contact::PairParams& pair(size_t a, size_t b) const { return table_[a * n_ + b]; }
  const std::vector<MaterialProps>& materials() const { return materials_; }
  size_t size() const { return n_; }

 private:
  std::vector<MaterialProps> materials_;
  size_t n_;
  std::vector<contact::PairParams> table_;
};

}  // namespace snowpile::dem
