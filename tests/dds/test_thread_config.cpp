// Cyclone's thread settings (Domain/Threads/Thread) read from a CYCLONEDDS_URI list and checked before a participant
// is created: what Cyclone 0.10 would abort on is refused with the file and the thread named.
#include "dds/thread_config.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <pthread.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "dds/error.hpp"
#include "dds/security.hpp"
#include "test_domain.hpp"

namespace ev4wd::dds {
namespace {

namespace fs = std::filesystem;

class ThreadConfig : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ev4wd-thread-config-" + std::to_string(getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& xml) const {
    const fs::path p = dir_ / name;
    std::ofstream(p) << xml;
    return p.string();
  }

  fs::path dir_;
};

std::string thread_xml(const std::string& name, const std::string& cls, const std::string& priority) {
  return "<Thread Name=\"" + name + "\"><Scheduling><Class>" + cls + "</Class><Priority>" + priority +
         "</Priority></Scheduling></Thread>";
}

bool always(int /*priority*/) {
  return true;
}

TEST_F(ThreadConfig, SettingsAreReadFromFilesAndInlineXmlForTheDomainTheyApplyTo) {
  const std::string file = write("a.xml",
                                 "<?xml version=\"1.0\"?><CycloneDDS xmlns=\"https://cdds.io/config\">"
                                 "<Domain Id=\"any\"><Threads>" +
                                     thread_xml("dq.user", "Realtime", " 40 ") + thread_xml("tev", "", "default") +
                                     "</Threads></Domain><Domain Id=\"7\"><Threads>" +
                                     thread_xml("gc", "realtime", "9") + "</Threads></Domain></CycloneDDS>");
  const std::string uri = "file://" + file + ",<Threads>" + thread_xml("recv", "realtime", "30") + "</Threads>";

  const std::vector<CycloneThreadSetting> on3 = cyclone_thread_settings(uri, 3);
  ASSERT_EQ(on3.size(), 3U);
  EXPECT_EQ(on3[0].source, file);
  EXPECT_EQ(on3[0].name, "dq.user");
  EXPECT_EQ(on3[0].sched_class, "realtime");  // Cyclone's keywords are case-insensitive
  EXPECT_EQ(on3[0].priority, "40");
  EXPECT_EQ(on3[1].name, "tev");
  EXPECT_EQ(on3[1].sched_class, "");
  EXPECT_EQ(on3[1].priority, "default");
  EXPECT_EQ(on3[2].source, "CYCLONEDDS_URI (inline XML 1)");
  EXPECT_EQ(on3[2].name, "recv");

  // Domain 7's own settings join those for any domain.
  const std::vector<CycloneThreadSetting> on7 = cyclone_thread_settings(uri, 7);
  ASSERT_EQ(on7.size(), 4U);
  EXPECT_EQ(on7[2].name, "gc");

  // A file name without file://, as Cyclone also takes it; a missing file is left to Cyclone to report.
  EXPECT_EQ(cyclone_thread_settings(file, 3).size(), 2U);
  EXPECT_TRUE(cyclone_thread_settings("file://" + (dir_ / "missing.xml").string(), 3).empty());
}

TEST_F(ThreadConfig, EverySettingCycloneWouldAbortOnIsNamedWithItsSource) {
  const std::string file =
      write("b.xml", "<CycloneDDS><Domain><Threads>" + thread_xml("bogus", "realtime", "10") +
                         thread_xml("recvUC", "realtime", "10") + thread_xml("dq.user", "realtime", "default") +
                         thread_xml("recv", "realtime", "500") + thread_xml("tev", "timeshare", "5") +
                         thread_xml("gc", "default", "x") + thread_xml("lease", "fifo", "10") +
                         "</Threads></Domain></CycloneDDS>");
  const std::vector<std::string> p = thread_setting_problems(cyclone_thread_settings("file://" + file, 0), always);
  ASSERT_EQ(p.size(), 7U);
  for (const std::string& line : p) {
    EXPECT_EQ(line.rfind(file + ": Threads/Thread[@Name=\"", 0), 0U) << line;
  }
  EXPECT_NE(p[0].find("\"bogus\"]: not a thread Cyclone DDS 0.10 lets its XML configure"), std::string::npos) << p[0];
  EXPECT_NE(p[1].find("--dds-rt-threads"), std::string::npos) << p[1];
  EXPECT_NE(p[2].find("needs a Scheduling/Priority in 1..99"), std::string::npos) << p[2];
  EXPECT_NE(p[3].find("500 is out of SCHED_FIFO's range 1..99"), std::string::npos) << p[3];
  EXPECT_NE(p[4].find("SCHED_OTHER has only priority 0"), std::string::npos) << p[4];
  EXPECT_NE(p[5].find("\"x\" is neither a whole number nor default"), std::string::npos) << p[5];
  EXPECT_NE(p[6].find("\"fifo\" is none of realtime, timeshare, default"), std::string::npos) << p[6];
}

TEST_F(ThreadConfig, ARealtimeThreadThisProcessMayNotCreateIsRefusedAndAPermittedOneIsNot) {
  const std::string file = write("c.xml", "<CycloneDDS><Domain><Threads>" + thread_xml("dq.user", "realtime", "20") +
                                              thread_xml("tev", "default", "0") + "</Threads></Domain></CycloneDDS>");
  const auto settings = cyclone_thread_settings(file, 0);
  EXPECT_TRUE(thread_setting_problems(settings, always).empty());
  int asked = 0;
  const std::vector<std::string> p = thread_setting_problems(settings, [&](int priority) {
    asked = priority;
    return false;
  });
  EXPECT_EQ(asked, 20);
  ASSERT_EQ(p.size(), 1U);
  EXPECT_NE(p[0].find("SCHED_FIFO 20 is not permitted to this process"), std::string::npos) << p[0];
}

// Cyclone expands environment variables in its configuration's values: a priority given as ${X} is valid XML whose
// value only Cyclone knows, never refused on its unexpanded text.
TEST_F(ThreadConfig, ASettingNamingAnEnvironmentVariableIsLeftToCyclone) {
  const std::string file =
      write("e.xml", "<CycloneDDS><Domain><Threads>" + thread_xml("dq.user", "realtime", "${EV4WD_TEST_DQ_PRIORITY}") +
                         thread_xml("${EV4WD_TEST_THREAD}", "realtime", "20") +
                         thread_xml("tev", "$EV4WD_TEST_CLASS", "5") + "</Threads></Domain></CycloneDDS>");
  const auto settings = cyclone_thread_settings(file, 0);
  ASSERT_EQ(settings.size(), 3U);
  EXPECT_TRUE(thread_setting_problems(settings, always).empty());
}

std::string name_of(pid_t tid) {
  for (const ProcessThread& t : process_threads()) {
    if (t.tid == tid) {
      return t.name;
    }
  }
  return {};
}

// iceoryx's listener, the first thread after iceoryx's KeepAlive that bears the process's own name, is named
// iox.listener; a thread that was there before, one with a name of its own, and a later one that has not named
// itself yet (as Cyclone's threads before they first run) keep their names. Without iceoryx nothing is named.
TEST(TransportThreads, OnlyTheFirstUnnamedThreadAfterIceoryxsKeepAliveIsNamed) {
  std::atomic<bool> stop{false};
  const auto park = [&stop](std::atomic<pid_t>& tid, const char* name) {
    if (name != nullptr) {
      pthread_setname_np(pthread_self(), name);
    }
    tid = gettid();
    while (!stop) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  };
  std::vector<std::thread> threads;
  // Starts one thread and waits until it runs (and bears `name`, if given): tids then follow creation order.
  const auto start = [&](std::atomic<pid_t>& tid, const char* name) {
    threads.emplace_back(park, std::ref(tid), name);
    while (tid == 0 || (name != nullptr && name_of(tid) != name)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  };
  std::atomic<pid_t> old_tid{0};
  start(old_tid, nullptr);
  const std::vector<ProcessThread> before = process_threads();
  std::atomic<pid_t> unnamed_tid{0};
  start(unnamed_tid, nullptr);  // before KeepAlive: not iceoryx's
  EXPECT_EQ(name_transport_threads(before, process_threads()), 0) << "no iceoryx runtime, nothing is named";

  std::atomic<pid_t> keep_alive_tid{0};
  std::atomic<pid_t> listener_tid{0};
  std::atomic<pid_t> own_tid{0};
  std::atomic<pid_t> later_tid{0};
  start(keep_alive_tid, "KeepAlive");
  start(own_tid, "own-name");
  start(listener_tid, nullptr);
  start(later_tid, nullptr);
  const std::string process_name = name_of(getpid());

  EXPECT_EQ(name_transport_threads(before, process_threads()), 1);
  EXPECT_EQ(name_of(listener_tid), kIoxListenerThread);
  EXPECT_EQ(name_of(later_tid), process_name);
  EXPECT_EQ(name_of(unnamed_tid), process_name);
  EXPECT_EQ(name_of(old_tid), process_name);
  EXPECT_EQ(name_of(own_tid), "own-name");
  EXPECT_EQ(name_of(getpid()), process_name);
  stop = true;
  for (std::thread& t : threads) {
    t.join();
  }
}

// The premise, and the fix: Cyclone itself aborts the process on a priority out of range; make_participant refuses
// the same configuration with an error that names the file and the thread, and the process goes on.
TEST_F(ThreadConfig, APriorityOutOfRangeAbortsCycloneButMakeParticipantRefusesItByName) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const std::string file =
      write("d.xml", "<CycloneDDS><Domain Id=\"any\"><Threads>" + thread_xml("dq.user", "realtime", "500") +
                         "</Threads></Domain></CycloneDDS>");
  ASSERT_EQ(setenv("CYCLONEDDS_URI", ("file://" + file).c_str(), 1), 0);
  const dds_domainid_t domain = testing::private_domain();
  EXPECT_DEATH(dds_create_participant(domain, nullptr, nullptr), "dq.user");
  try {
    (void)make_participant(domain, "", "test");
    ADD_FAILURE() << "make_participant accepted a priority out of range";
  } catch (const DdsError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(file + ": Threads/Thread[@Name=\"dq.user\"]: Scheduling/Priority 500"), std::string::npos)
        << what;
  }
  unsetenv("CYCLONEDDS_URI");
}

}  // namespace
}  // namespace ev4wd::dds
