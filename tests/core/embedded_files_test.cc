#include "pickplace/core/embedded_files.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "pickplace/core/atomic_file.h"
#include "pickplace/core/error.h"

namespace pickplace {
namespace {

// Every config/*.yaml in the source tree is built in, byte for byte.
TEST(EmbeddedFilesTest, MatchesSourceTree) {
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(
           std::filesystem::path(PICKPLACE_SOURCE_DIR) / "config")) {
    if (entry.path().extension() != ".yaml") continue;
    ++files;
    const auto text = FindBuiltinConfig(entry.path().filename().string());
    ASSERT_TRUE(text.has_value()) << entry.path();
    EXPECT_EQ(*text, ReadFileToString(entry.path())) << entry.path();
  }
  EXPECT_EQ(files, static_cast<int>(BuiltinConfigNames().size()));
}

TEST(EmbeddedFilesTest, UnknownBuiltinAndMissingUserFile) {
  EXPECT_FALSE(FindBuiltinConfig("no_such.yaml").has_value());
  EXPECT_THROW(LoadConfigText("", "no_such.yaml"), Error);
  EXPECT_THROW(LoadConfigText("/nonexistent/file.yaml", "rbe3001.yaml"), Error);
}

}  // namespace
}  // namespace pickplace
