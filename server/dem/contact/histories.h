#pragma once
/// Where contact histories are stored: the per-contact state and the rolling
/// springs' moment in parallel arrays (pair_model.h says why), for the neighbor
/// list's pairs and the sphere-wall contacts. Storage only; the laws that advance
/// a history are in pair_model.h.
#include <cstddef>
#include <vector>

#include "server/dem/contact/pair_model.h"

namespace snowpile::dem::contact {

/// Contact histories in two parallel arrays: states[k] and the rolling springs'
/// moment rolling_moments_n_m[k] (zero under a law that keeps none), so that a
/// contact's loop reads the moment only where its law needs it.
struct ContactHistories {
  std::vector<ContactState> states;
  std::vector<Vec3> rolling_moments_n_m;

  size_t size() const { return states.size(); }
  /// New histories are empty; kept ones keep their place.
  void resize(size_t n) {
    states.resize(n);
    rolling_moments_n_m.resize(n, Vec3::Zero());
  }
  void clear() {
    states.clear();
    rolling_moments_n_m.clear();
  }
  void push_back(const ContactHistories& from, size_t k) {
    states.push_back(from.states[k]);
    rolling_moments_n_m.push_back(from.rolling_moments_n_m[k]);
  }
  void push_back_empty() {
    states.emplace_back();
    rolling_moments_n_m.emplace_back(Vec3::Zero());
  }
  /// History k from `from`'s history k_from.
  void set(size_t k, const ContactHistories& from, size_t k_from) {
    states[k] = from.states[k_from];
    rolling_moments_n_m[k] = from.rolling_moments_n_m[k_from];
  }
  void set_empty(size_t k) {
    states[k] = ContactState{};
    rolling_moments_n_m[k] = Vec3::Zero();
  }
  /// History k from `from`'s k_from seen from the pair's other body: the springs
  /// are the first body's displacement and moment relative to the second, so they
  /// change sign; the rest is the pair's. Needed when renumbering makes the
  /// second body the pair's first.
  void set_seen_from_other_body(size_t k, const ContactHistories& from, size_t k_from) {
    set(k, from, k_from);
    states[k].tangential_spring_m = -states[k].tangential_spring_m;
    rolling_moments_n_m[k] = -rolling_moments_n_m[k];
  }
  void swap(ContactHistories& other) {
    states.swap(other.states);
    rolling_moments_n_m.swap(other.rolling_moments_n_m);
  }
};

}  // namespace snowpile::dem::contact
