// A test's private DDS domain is its own while it runs: a domain another test process holds is never handed out.
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <string>

#include "process.hpp"

namespace ev4wd::testing {
namespace {

TEST(PrivateDomain, ADomainAnotherTestHoldsIsNeverHandedOut) {
  // Hold the domain this process would take first, as another test process running at once would.
  const int first = 1 + static_cast<int>(getpid() % 99);
  const std::string path = "/tmp/ev4wd-test-domain-" + std::to_string(first) + ".lock";
  const int fd = ::open(path.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0666);
  ASSERT_GE(fd, 0) << path;
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0) << path << " is held by another process: rerun";
  const int d = private_domain();
  EXPECT_NE(d, first);
  EXPECT_GE(d, 1);
  EXPECT_LE(d, 99);
  EXPECT_EQ(private_domain(), d);  // the same for the process's lifetime
  ::close(fd);
}

}  // namespace
}  // namespace ev4wd::testing
