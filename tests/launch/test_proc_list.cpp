// read_nul_list (launch/process.hpp): a NUL-separated /proc list in order, empty entries kept, nothing for a file
// that cannot be read; this test's own command line as /proc gives it.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "launch/process.hpp"

namespace {

using ev4wd::launch::read_nul_list;

TEST(ProcList, EntriesComeInOrderAndAnEmptyOneIsKept) {
  const std::string path =
      (std::filesystem::temp_directory_path() / ("ev4wd-nul-list-" + std::to_string(getpid()))).string();
  {
    std::ofstream f(path, std::ios::binary);
    const std::string text("ev4wd-wheel\0--wheel\0rl\0\0--mode=realtime\0", 40);
    f << text;
  }
  EXPECT_EQ(read_nul_list(path), (std::vector<std::string>{"ev4wd-wheel", "--wheel", "rl", "", "--mode=realtime"}));
  std::filesystem::remove(path);
}

TEST(ProcList, ALastEntryWithoutItsNulIsKept) {
  const std::string path =
      (std::filesystem::temp_directory_path() / ("ev4wd-nul-list-tail-" + std::to_string(getpid()))).string();
  {
    std::ofstream f(path, std::ios::binary);
    f << std::string("A=1\0B=2", 7);
  }
  EXPECT_EQ(read_nul_list(path), (std::vector<std::string>{"A=1", "B=2"}));
  std::filesystem::remove(path);
}

TEST(ProcList, AFileThatCannotBeReadIsNoList) {
  EXPECT_TRUE(read_nul_list("/proc/0/cmdline").empty());
  EXPECT_TRUE(read_nul_list("/nonexistent/ev4wd/environ").empty());
}

TEST(ProcList, ThisProcessCommandLineIsItsArgv) {
  const std::vector<std::string> argv = read_nul_list("/proc/self/cmdline");
  ASSERT_FALSE(argv.empty());
  EXPECT_NE(argv[0].find("test_launch_proc"), std::string::npos) << argv[0];
}

}  // namespace
