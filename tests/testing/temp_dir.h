// A fresh, empty directory per test: <TempDir>/<prefix><test name>.
#ifndef RMARL_TESTS_TESTING_TEMP_DIR_H_
#define RMARL_TESTS_TESTING_TEMP_DIR_H_

#include <filesystem>
#include <string>

#include "gtest/gtest.h"

namespace rmarl::testing {

inline std::string FreshTestDir(const std::string& prefix) {
  const std::string dir = ::testing::TempDir() + prefix +
                          ::testing::UnitTest::GetInstance()->current_test_info()->name();
  std::filesystem::remove_all(dir);
  return dir;
}

}  // namespace rmarl::testing

#endif  // RMARL_TESTS_TESTING_TEMP_DIR_H_
