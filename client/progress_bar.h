#pragma once
/// A terminal progress bar for long runs: simulated time, steps, particles (and
/// how many are frozen), pile mass and ETA, redrawn in place on stderr.
#include <chrono>
#include <cstdio>
#include <optional>
#include <string>

#include "server/dem/run_control.h"

namespace snowpile::client {

/// A report in words: simulated time, steps (when counted), particles (how many
/// frozen), pile mass (when there is one) and steps a second.
std::string progress_words(const dem::Progress& p);

class ProgressBar : public dem::ProgressObserver {
 public:
  explicit ProgressBar(FILE* out) : out_(out) {}
  void on_progress(const dem::Progress& p) override;
  /// Clears the bar's line; call before printing results.
  void finish();

  /// The bar's text for report `p`, `since_first_s` of wall time after the first
  /// report, whose fraction was `first_fraction`. The ETA is the wall time the
  /// fraction still needs at the pace it has moved since then: a job resumed from a
  /// checkpoint counts the steps run before it, which this pace leaves out, and a
  /// scene's step count to its end is not known (the pile may stop growing early).
  static std::string line(const dem::Progress& p, double since_first_s, double first_fraction);

 private:
  using Clock = std::chrono::steady_clock;
  FILE* out_;
  int width_ = 0;  // of the widest line drawn since the last finish; 0: none drawn
  std::optional<std::pair<Clock::time_point, double>> first_;  // when, and at what fraction
};

}  // namespace snowpile::client
