// A temporary directory that exists for the lifetime of the object and is removed with
// everything in it afterwards (kept when BASINTWIN_KEEP_TEST_DIRS is set, for debugging).
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace basintwin::testing {

class TempDir {
 public:
  explicit TempDir(const std::string& prefix = "basintwin-test");
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// gtest fixture owning a fresh TempDir per test.
class TempDirTest : public ::testing::Test {
 protected:
  const std::filesystem::path& temp_path() const { return dir_.path(); }

 private:
  TempDir dir_;
};

}  // namespace basintwin::testing
