#include "client/progress_bar.h"

#include <algorithm>
#include <string>

namespace snowpile::client {

void ProgressBar::on_progress(const dem::Progress& p) {
  constexpr int kWidth = 28;
  const double f = std::clamp(p.fraction, 0.0, 1.0);
  const int filled = static_cast<int>(f * kWidth);
  std::string bar(filled, '#');
  bar.resize(kWidth, '.');
  char eta[32] = "--";
  if (f > 0.0 && p.steps_per_s > 0.0) {
    const double elapsed = static_cast<double>(p.steps) / p.steps_per_s;
    const double remaining = elapsed * (1.0 - f) / f;
    std::snprintf(eta, sizeof eta, "%.0fs", remaining);
  }
  std::fprintf(out_, "\r[%s] %5.1f%%  t=%.4g s  %llu steps  %u particles", bar.c_str(), 100.0 * f,
               p.simulated_time_s, static_cast<unsigned long long>(p.steps), p.particles);
  if (p.pile_mass_kg > 0.0) std::fprintf(out_, "  pile %.3g g", p.pile_mass_kg * 1e3);
  std::fprintf(out_, "  %.3g steps/s  ETA %s  ", p.steps_per_s, eta);
  std::fflush(out_);
  drawn_ = true;
}

void ProgressBar::finish() {
  if (!drawn_) return;
  std::fprintf(out_, "\r%*s\r", 110, "");
  std::fflush(out_);
  drawn_ = false;
}

}  // namespace snowpile::client
