#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "server/auth/token.h"

using snowpile::auth::bearer_matches;
using snowpile::auth::constant_time_equal;

TEST(Token, BearerHeaderMatchesOnlyTheExactToken) {
  EXPECT_TRUE(bearer_matches("Bearer s3cret", "s3cret"));
  EXPECT_FALSE(bearer_matches("Bearer s3cre", "s3cret"));    // a prefix
  EXPECT_FALSE(bearer_matches("Bearer s3cretX", "s3cret"));  // longer
  EXPECT_FALSE(bearer_matches("s3cret", "s3cret"));          // no scheme
  EXPECT_FALSE(bearer_matches("bearer s3cret", "s3cret"));
  EXPECT_FALSE(bearer_matches("Bearer ", ""));  // an empty token never matches
  EXPECT_TRUE(constant_time_equal("abc", "abc"));
  EXPECT_FALSE(constant_time_equal("abd", "abc"));
  EXPECT_FALSE(constant_time_equal("", "abc"));
}

TEST(Token, FileGivesItsFirstLineAndAnEmptyFileIsAnError) {
  const auto dir = std::filesystem::temp_directory_path() / ("snowpile-token-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "t") << "tok-1\nignored\n";
  std::ofstream(dir / "empty");
  EXPECT_EQ(snowpile::auth::read_token_file((dir / "t").string()), "tok-1");
  EXPECT_THROW(snowpile::auth::read_token_file((dir / "empty").string()), std::runtime_error);
  EXPECT_THROW(snowpile::auth::read_token_file((dir / "missing").string()), std::runtime_error);
  std::filesystem::remove_all(dir);
}
