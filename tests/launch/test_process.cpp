// Process supervision against real short processes (/bin/sh -c ...): spawned with argv, environment, output file
// and working directory; reaped with their exit status; a hung one killed; a stop that escalates to SIGKILL when
// SIGTERM is ignored; a stopped one woken to handle SIGTERM; process groups; and no child left behind, zombie or
// not. Every wait is bounded generously and nothing asserts how long anything took.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "launch/process.hpp"

namespace {

using namespace ev4wd::launch;
using namespace std::chrono_literals;

/// A bound no healthy machine reaches; a test that hits it fails, none measures against it.
constexpr std::chrono::milliseconds kGenerous{60'000};

SpawnSpec sh(const std::string& script) {
  SpawnSpec spec;
  spec.argv = {"/bin/sh", "-c", script};
  return spec;
}

std::string temp_dir(const std::string& name) {
  const auto d =
      std::filesystem::temp_directory_path() / ("ev4wd-test-launch-" + std::to_string(getpid()) + "-" + name);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d.string();
}

std::string file_text(const std::string& path) {
  std::stringstream s;
  s << std::ifstream(path).rdbuf();
  return s.str();
}

/// Waits until `path` contains `text` (a child saying it is ready); false after kGenerous.
bool wait_for_text(const std::string& path, const std::string& text) {
  const auto until = std::chrono::steady_clock::now() + kGenerous;
  while (file_text(path).find(text) == std::string::npos) {
    if (std::chrono::steady_clock::now() > until) {
      return false;
    }
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

/// No child of this test process is left: neither running nor a zombie waiting to be reaped.
bool no_children_left() {
  int st = 0;
  return waitpid(-1, &st, WNOHANG) == -1 && errno == ECHILD;
}

TEST(LaunchProcess, SpawnsAShellAndReapsItsExitCode) {
  Process p = Process::spawn(sh("exit 7"));
  ASSERT_TRUE(p.started()) << p.error();
  const auto st = p.wait_for(kGenerous);
  ASSERT_TRUE(st.has_value());
  EXPECT_TRUE(p.exited());
  EXPECT_TRUE(WIFEXITED(*st));
  EXPECT_EQ(WEXITSTATUS(*st), 7);
  EXPECT_FALSE(p.exited_cleanly());
  EXPECT_EQ(describe_wait_status(p.status()), "exit 7");
  EXPECT_FALSE(p.signal(SIGTERM)) << "a reaped child is never signalled (its PID may be another's by now)";
  EXPECT_TRUE(no_children_left());
}

TEST(LaunchProcess, ACleanExitIsExitZero) {
  Process p = Process::spawn(sh("true"));
  ASSERT_TRUE(p.started());
  p.wait();
  EXPECT_TRUE(p.exited_cleanly());
  EXPECT_EQ(describe_wait_status(p.status()), "exit 0");
}

TEST(LaunchProcess, GivesTheChildItsEnvironmentOutputFileAndWorkingDirectory) {
  const std::string dir = temp_dir("env");
  const std::string out = dir + "/out.txt";
  SpawnSpec spec = sh("echo \"$EV4WD_TEST_VALUE\"; pwd; echo to-stderr >&2");
  spec.env = {"EV4WD_TEST_VALUE=forty-two", "PATH=/usr/bin:/bin"};
  spec.output = out;
  spec.cwd = dir;
  Process p = Process::spawn(spec);
  ASSERT_TRUE(p.started()) << p.error();
  p.wait();
  EXPECT_TRUE(p.exited_cleanly());
  const std::string text = file_text(out);
  EXPECT_NE(text.find("forty-two\n"), std::string::npos) << text;
  EXPECT_NE(text.find(std::filesystem::canonical(dir).string() + "\n"), std::string::npos) << text;
  EXPECT_NE(text.find("to-stderr"), std::string::npos) << "stderr goes to the same file: " << text;

  spec = sh("echo second");
  spec.output = out;
  spec.append = true;
  Process q = Process::spawn(spec);
  q.wait();
  EXPECT_NE(file_text(out).find("forty-two"), std::string::npos) << "appended, not truncated";
  EXPECT_NE(file_text(out).find("second"), std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST(LaunchProcess, AnExecutableThatIsNotThereIsNotStartedAndSaysWhy) {
  Process p = Process::spawn(SpawnSpec{{"/nonexistent/ev4wd-no-such-program"}, {}, {}, false, {}, kSameGroup});
  EXPECT_FALSE(p.started());
  EXPECT_FALSE(p.error().empty());
  EXPECT_FALSE(Process::spawn({}).started()) << "no argv, nothing started";
  EXPECT_TRUE(no_children_left());
}

TEST(LaunchProcess, KillsAHungProcess) {
  Process p = Process::spawn(sh("exec sleep 600"));
  ASSERT_TRUE(p.started());
  EXPECT_FALSE(p.poll()) << "still running";
  EXPECT_FALSE(p.wait_for(0ms).has_value());
  p.kill();
  ASSERT_TRUE(p.exited());
  EXPECT_TRUE(WIFSIGNALED(p.status()));
  EXPECT_EQ(WTERMSIG(p.status()), SIGKILL);
  EXPECT_EQ(describe_wait_status(p.status(), SignalNames::kAbbreviation), "signal KILL");
  EXPECT_EQ(describe_wait_status(p.status()), std::string("signal ") + strsignal(SIGKILL));
  EXPECT_TRUE(no_children_left());
}

TEST(LaunchProcess, StopEndsAProcessThatHandlesSigterm) {
  Process p = Process::spawn(sh("exec sleep 600"));
  ASSERT_TRUE(p.started());
  EXPECT_TRUE(p.stop(kGenerous)) << "ended within the grace time";
  EXPECT_FALSE(p.killed_after_timeout());
  EXPECT_TRUE(WIFSIGNALED(p.status()));
  EXPECT_EQ(WTERMSIG(p.status()), SIGTERM);
  EXPECT_TRUE(no_children_left());
}

TEST(LaunchProcess, StopEscalatesToSigkillWhenSigtermIsIgnored) {
  const std::string dir = temp_dir("ignore-term");
  SpawnSpec spec = sh("trap '' TERM; echo ready; exec sleep 600");  // an ignored signal stays ignored across exec
  spec.output = dir + "/out.txt";
  Process p = Process::spawn(spec);
  ASSERT_TRUE(p.started());
  ASSERT_TRUE(wait_for_text(spec.output, "ready"));
  EXPECT_FALSE(p.stop(200ms)) << "SIGTERM is ignored: it did not end by itself";
  EXPECT_TRUE(p.killed_after_timeout());
  EXPECT_TRUE(WIFSIGNALED(p.status()));
  EXPECT_EQ(WTERMSIG(p.status()), SIGKILL);
  EXPECT_TRUE(no_children_left());
  std::filesystem::remove_all(dir);
}

TEST(LaunchProcess, StopWakesAStoppedProcessSoThatItHandlesSigterm) {
  Process p = Process::spawn(sh("exec sleep 600"));
  ASSERT_TRUE(p.started());
  ASSERT_TRUE(p.signal(SIGSTOP));
  const auto until = std::chrono::steady_clock::now() + kGenerous;
  while (process_state(p.pid()) != 'T' && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_EQ(process_state(p.pid()), 'T');
  EXPECT_TRUE(p.stop(kGenerous));
  EXPECT_EQ(WTERMSIG(p.status()), SIGTERM) << "SIGCONT let it take the SIGTERM";
}

TEST(LaunchProcess, StopAllStopsEveryOneAndEscalatesOnlyForTheStubborn) {
  const std::string dir = temp_dir("stop-all");
  SpawnSpec stubborn = sh("trap '' TERM; echo ready; exec sleep 600");
  stubborn.output = dir + "/stubborn.txt";
  Process a = Process::spawn(sh("exec sleep 600"));
  Process b = Process::spawn(stubborn);
  Process c = Process::spawn(sh("exit 3"));
  ASSERT_TRUE(a.started() && b.started() && c.started());
  ASSERT_TRUE(wait_for_text(stubborn.output, "ready"));
  ASSERT_TRUE(c.wait_for(kGenerous).has_value()) << "one that has ended already is left as it is";
  Process* all[] = {&a, &b, &c};
  const std::vector<Process*> killed = stop_all(all, 2s);  // the stubborn one takes all of it
  ASSERT_EQ(killed.size(), 1U);
  EXPECT_EQ(killed[0], &b);
  EXPECT_EQ(WTERMSIG(a.status()), SIGTERM);
  EXPECT_EQ(WTERMSIG(b.status()), SIGKILL);
  EXPECT_EQ(WEXITSTATUS(c.status()), 3);
  EXPECT_TRUE(no_children_left());
  std::filesystem::remove_all(dir);
}

TEST(LaunchProcess, AChildInItsOwnGroupLeadsItAndAnotherCanJoinIt) {
  SpawnSpec lead = sh("exec sleep 600");
  lead.process_group = kNewGroup;
  Process a = Process::spawn(lead);
  ASSERT_TRUE(a.started());
  EXPECT_EQ(getpgid(a.pid()), a.pid());
  SpawnSpec member = sh("exec sleep 600");
  member.process_group = a.pid();
  Process b = Process::spawn(member);
  ASSERT_TRUE(b.started());
  EXPECT_EQ(getpgid(b.pid()), a.pid());
  EXPECT_NE(getpgid(0), a.pid()) << "not this test's group";
  ASSERT_TRUE(a.signal_group(SIGKILL));  // both
  EXPECT_EQ(WTERMSIG(a.wait()), SIGKILL);
  EXPECT_EQ(WTERMSIG(b.wait()), SIGKILL);
  EXPECT_TRUE(no_children_left());
}

TEST(LaunchProcess, AProcessDroppedRunningIsKilledAndReapedNoZombieLeft) {
  pid_t pid = -1;
  {
    Process p = Process::spawn(sh("exec sleep 600"));
    ASSERT_TRUE(p.started());
    pid = p.pid();
    Process moved = std::move(p);  // ownership moves with it: the moved-from one does nothing
    EXPECT_FALSE(p.started());     // NOLINT(bugprone-use-after-move): the moved-from state is the point
    EXPECT_EQ(moved.pid(), pid);
  }
  EXPECT_EQ(process_state(pid), '?') << "neither running nor a zombie";
  EXPECT_FALSE(process_alive(pid));
  EXPECT_TRUE(no_children_left());
}

TEST(LaunchProcess, AReleasedProcessIsLeftToItsNewOwner) {
  pid_t pid = -1;
  {
    Process p = Process::spawn(sh("exec sleep 600"));
    ASSERT_TRUE(p.started());
    pid = p.pid();
    p.release();
  }
  EXPECT_TRUE(process_alive(pid)) << "not killed by the Process it was released from";
  ASSERT_EQ(kill(pid, SIGKILL), 0);
  int st = 0;
  ASSERT_EQ(waitpid(pid, &st, 0), pid);
  EXPECT_TRUE(no_children_left());
}

TEST(LaunchProcess, ProcessStateReadsProc) {
  EXPECT_NE(process_state(getpid()), '?');
  EXPECT_TRUE(process_alive(getpid()));
  EXPECT_EQ(process_state(-1), '?');
}

}  // namespace
