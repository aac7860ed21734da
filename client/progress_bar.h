#pragma once
/// A terminal progress bar for long runs: simulated time, steps, particles, pile
/// mass and ETA, redrawn in place on stderr.
#include <cstdio>

#include "server/dem/run_control.h"

namespace snowpile::client {

class ProgressBar : public dem::ProgressObserver {
 public:
  explicit ProgressBar(FILE* out) : out_(out) {}
  void on_progress(const dem::Progress& p) override;
  /// Clears the bar's line; call before printing results.
  void finish();

 private:
  FILE* out_;
  bool drawn_ = false;
};

}  // namespace snowpile::client
