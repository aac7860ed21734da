#include "client/progress_bar.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

namespace snowpile::client {
namespace {

dem::Progress report(double fraction) {
  dem::Progress p;
  p.simulated_time_s = 0.8;
  p.fraction = fraction;
  p.particles = 23815;
  p.frozen_particles = 165;
  p.pile_mass_kg = 2.6e-3;
  p.pile_height_m = 0.0293;
  p.steps_per_s = 480;
  return p;
}

// From 0.2 to 0.4 in 20 s: the 0.6 left takes 60 s at that pace, whatever the
// steps (a resumed job's count includes steps run before its resume).
TEST(ProgressBar, TheEtaIsTheWallTimeTheFractionStillNeedsAtItsPaceSinceTheFirstReport) {
  const std::string text = ProgressBar::line(report(0.4), 20.0, 0.2);
  EXPECT_NE(text.find("ETA 60s"), std::string::npos) << text;
  EXPECT_NE(text.find(" 40.0%"), std::string::npos) << text;
  EXPECT_NE(text.find("23815 particles (165 frozen)"), std::string::npos) << text;
  EXPECT_NE(text.find("pile 2.6 g, 29.3 mm high"), std::string::npos) << text;
  EXPECT_EQ(text.find("steps  "), std::string::npos) << "no step count was reported: " << text;
  // Hours read as hours: 0.1 in an hour leaves 0.5 for five more.
  EXPECT_NE(ProgressBar::line(report(0.5), 3600.0, 0.4).find("ETA 5.0h"), std::string::npos);
  EXPECT_NE(ProgressBar::line(report(0.5), 600.0, 0.4).find("ETA 50min"), std::string::npos);
}

TEST(ProgressBar, NoEtaBeforeTheFractionMovesAndNoFrozenCountWhenNoneIsFrozen) {
  auto p = report(0.3);
  p.frozen_particles = 0;
  p.steps = 1234;
  const std::string text = ProgressBar::line(p, 0.0, 0.3);
  EXPECT_NE(text.find("ETA --"), std::string::npos) << text;
  EXPECT_NE(text.find("1234 steps"), std::string::npos) << text;
  EXPECT_EQ(text.find("frozen"), std::string::npos) << text;
  EXPECT_NE(ProgressBar::line(p, 50.0, 0.3).find("ETA --"), std::string::npos);
}

// `snowpile watch` first gets the job's state with no progress in it; the pace
// must not count from there, or a job seen at 49% reads an ETA of a few seconds.
TEST(ProgressBar, AWatchsOpeningReportWithoutProgressIsNotWhereThePaceStarts) {
  FILE* out = std::tmpfile();
  ASSERT_NE(out, nullptr);
  ProgressBar bar(out);
  bar.on_progress(dem::Progress{});
  bar.on_progress(report(0.487));
  std::fflush(out);
  std::rewind(out);
  std::string drawn(4096, '\0');
  drawn.resize(std::fread(drawn.data(), 1, drawn.size(), out));
  std::fclose(out);
  const std::string last = drawn.substr(drawn.rfind('\r'));
  EXPECT_NE(last.find("48.7%"), std::string::npos) << last;
  EXPECT_NE(last.find("ETA --"), std::string::npos) << last;
}

}  // namespace
}  // namespace snowpile::client
