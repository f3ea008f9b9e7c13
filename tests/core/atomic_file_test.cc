#include "pickplace/core/atomic_file.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "pickplace/core/error.h"

namespace pickplace {
namespace {

namespace fs = std::filesystem;

class AtomicFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        fs::temp_directory_path() /
        ("pickplace_atomic_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
         "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(AtomicFileTest, WritesAndReplacesWithoutLeavingTemporaries) {
  const fs::path file = dir_ / "out.txt";
  WriteFileAtomically(file, std::string_view("first"));
  WriteFileAtomically(file, std::string_view("second version"));
  EXPECT_EQ(ReadFileToString(file), "second version");
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir_)) ++entries;
  EXPECT_EQ(entries, 1);
}

TEST_F(AtomicFileTest, MissingDirectoryIsAnErrorNamingThePath) {
  const fs::path file = dir_ / "no_such_dir" / "out.txt";
  try {
    WriteFileAtomically(file, std::string_view("x"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos);
  }
  EXPECT_FALSE(fs::exists(file));
}

int Entries(const fs::path& dir) {
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++entries;
  return entries;
}

TEST_F(AtomicFileTest, ATransactionWritesAllOrNone) {
  const fs::path a = dir_ / "a.yaml";
  const fs::path b = dir_ / "b.json";
  WriteFileAtomically(a, std::string_view("old a"));
  {
    OutputTransaction out;
    out.Stage(a, std::string_view("new a"));
    // The second output's folder is missing: the stage fails and the first is not replaced.
    EXPECT_THROW(out.Stage(dir_ / "nodir" / "r.json", std::string_view("x")), Error);
  }
  EXPECT_EQ(ReadFileToString(a), "old a");
  EXPECT_EQ(Entries(dir_), 1);  // no temporary left
  {
    OutputTransaction out;
    out.Stage(a, std::string_view("new a"));
    out.Stage(b, std::string_view("new b"));
    EXPECT_EQ(ReadFileToString(a), "old a");  // nothing replaced before the commit
    out.Commit();
  }
  EXPECT_EQ(ReadFileToString(a), "new a");
  EXPECT_EQ(ReadFileToString(b), "new b");
  EXPECT_EQ(Entries(dir_), 2);
}

TEST_F(AtomicFileTest, OneFileNamedTwiceOrADirectoryIsRefused) {
  OutputTransaction out;
  out.Stage(dir_ / "x.txt", std::string_view("1"));
  EXPECT_THROW(out.Stage(dir_ / "." / "x.txt", std::string_view("2")), Error);
  EXPECT_THROW(out.Stage(dir_, std::string_view("2")), Error);
  EXPECT_THROW(out.Stage("", std::string_view("2")), Error);
}

TEST_F(AtomicFileTest, NamesNearTheFileSystemLimitWork) {
  const fs::path file = dir_ / std::string(250, 'n');
  WriteFileAtomically(file, std::string_view("long"));
  EXPECT_EQ(ReadFileToString(file), "long");
}

TEST_F(AtomicFileTest, ReadingMissingFileOrDirectoryFails) {
  EXPECT_THROW(ReadFileToString(dir_ / "absent"), Error);
  EXPECT_THROW(ReadFileToString(dir_), Error);
}

}  // namespace
}  // namespace pickplace
