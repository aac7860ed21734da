#include "client/progress_bar.h"

#include <algorithm>
#include <string>

namespace snowpile::client {

namespace {

std::string duration_text(double s) {
  char text[32];
  if (s < 120.0) std::snprintf(text, sizeof text, "%.0fs", s);
  else if (s < 7200.0) std::snprintf(text, sizeof text, "%.0fmin", s / 60.0);
  else std::snprintf(text, sizeof text, "%.1fh", s / 3600.0);
  return text;
}

}  // namespace

std::string progress_words(const dem::Progress& p) {
  char text[64];
  std::snprintf(text, sizeof text, "t=%.4g s", p.simulated_time_s);
  std::string out = text;
  if (p.steps > 0) out += "  " + std::to_string(p.steps) + " steps";
  out += "  " + std::to_string(p.particles) + " particles";
  if (p.frozen_particles > 0) out += " (" + std::to_string(p.frozen_particles) + " frozen)";
  if (p.pile_mass_kg > 0.0) {
    std::snprintf(text, sizeof text, "  pile %.3g g", p.pile_mass_kg * 1e3);
    out += text;
    if (p.pile_height_m > 0.0) {
      std::snprintf(text, sizeof text, ", %.3g mm high", p.pile_height_m * 1e3);
      out += text;
    }
  }
  std::snprintf(text, sizeof text, "  %.3g steps/s", p.steps_per_s);
  return out + text;
}

std::string ProgressBar::line(const dem::Progress& p, double since_first_s, double first_fraction) {
  constexpr int kWidth = 28;
  const double f = std::clamp(p.fraction, 0.0, 1.0);
  const int filled = static_cast<int>(f * kWidth);
  std::string bar(filled, '#');
  bar.resize(kWidth, '.');
  const double moved = f - std::clamp(first_fraction, 0.0, 1.0);
  const std::string eta = moved > 0.0 && since_first_s > 0.0 ? duration_text(since_first_s * (1.0 - f) / moved) : "--";
  char text[64];
  std::snprintf(text, sizeof text, "[%s] %5.1f%%  ", bar.c_str(), 100.0 * f);
  return text + progress_words(p) + "  ETA " + eta;
}

void ProgressBar::on_progress(const dem::Progress& p) {
  const auto now = Clock::now();
  // A watch opens with the job's state before any progress (t = 0, fraction 0):
  // the pace counts from the first report that says how far the job is.
  if (!first_ && (p.simulated_time_s > 0.0 || p.fraction > 0.0)) first_.emplace(now, p.fraction);
  const double since_first_s = first_ ? std::chrono::duration<double>(now - first_->first).count() : 0.0;
  const std::string text = line(p, since_first_s, first_ ? first_->second : p.fraction);
  // Padded to the widest line drawn, so that a shorter one leaves nothing behind.
  width_ = std::max(width_, static_cast<int>(text.size()));
  std::fprintf(out_, "\r%-*s", width_, text.c_str());
  std::fflush(out_);
}

void ProgressBar::finish() {
  if (width_ == 0) return;
  std::fprintf(out_, "\r%*s\r", width_, "");
  std::fflush(out_);
  width_ = 0;
}

}  // namespace snowpile::client
