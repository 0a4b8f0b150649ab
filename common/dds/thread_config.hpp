// Cyclone DDS's own threads as a deployment configuration names them (Domain/Threads/Thread), checked before a
// participant is created. Cyclone 0.10 aborts the whole process (SIGABRT, "create_thread: NAME: ddsrt_thread_create
// failed") when it cannot create a thread with the scheduling the XML asks for: a priority out of the class's range,
// a real-time class without a priority, or one this process has no privilege for. A thread name it does not know
// fails the participant with only "dds_create_participant failed". This check refuses all of them at start, with
// the configuration's source and the thread named (docs/dds.md, "Cyclone's own threads").
#pragma once

#include <dds/dds.h>

#include <sys/types.h>

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace ev4wd::dds {

/// One Domain/Threads/Thread element of a Cyclone configuration, as written.
struct CycloneThreadSetting {
  std::string source;       ///< the file, or "CYCLONEDDS_URI (inline XML N)" for the Nth inline fragment
  std::string name;         ///< Thread[@Name]
  std::string sched_class;  ///< Scheduling/Class, lower case (empty: not given, Cyclone's "default")
  std::string priority;     ///< Scheduling/Priority as written, trimmed (empty: not given, Cyclone's "default")
};

/// The thread names Cyclone 0.10's XML accepts (its check_thread_properties, built without network channels). The
/// receive threads recvUC and recvMC are not among them: the services raise those themselves (--dds-rt-threads).
const std::vector<std::string>& configurable_cyclone_threads();

/// The Thread settings of a CYCLONEDDS_URI value (a comma-separated list of files, file:// URIs and inline XML, read
/// in Cyclone's order) that apply to `domain_id` (inside a Domain whose Id is "any" or that id, or outside any
/// Domain). A source that cannot be read or parsed is passed over: Cyclone reports it itself.
std::vector<CycloneThreadSetting> cyclone_thread_settings(std::string_view uri, std::uint32_t domain_id);

/// Whether this process may create a thread with SCHED_FIFO at `priority`, as Cyclone creates its threads
/// (explicit scheduling attributes at pthread_create). Creates and joins one idle thread.
bool fifo_thread_permitted(int priority);

/// One line per setting Cyclone 0.10 would refuse or abort on, each naming the source and the thread:
/// an unknown name; a priority that is not a whole number; "default" or "timeshare" with a priority other than 0
/// (Linux's SCHED_OTHER has only 0); "realtime" without a priority, out of SCHED_FIFO's range, or not permitted.
/// A setting whose name, class or priority names an environment variable ($) is left to Cyclone, which expands it.
std::vector<std::string> thread_setting_problems(const std::vector<CycloneThreadSetting>& settings,
                                                 const std::function<bool(int)>& fifo_permitted);

/// A thread of this process: its id and its name (/proc/self/task/TID/comm).
struct ProcessThread {
  pid_t tid = 0;
  std::string name;
};
std::vector<ProcessThread> process_threads();

/// The name given to iceoryx's listener thread: on shared memory Cyclone 0.10 receives every sample through an
/// iceoryx listener, a thread iceoryx starts under the process's own name while the participant is created.
/// make_participant names it, so that it can be raised and reported like Cyclone's own threads.
inline constexpr const char* kIoxListenerThread = "iox.listener";

/// Names kIoxListenerThread the listener among the threads of `now` that are not in `before`: when iceoryx's
/// runtime runs in this process (its thread "KeepAlive" exists), the first new thread after KeepAlive, in creation
/// (tid) order, that bears the process's own name. Cyclone 0.10.2 creates the iceoryx runtime, then the listener,
/// then its own threads (dds_domain.c); those name themselves once they first run, so a later thread may still
/// bear the process's name and is left alone. Returns how many it named (0 or 1).
int name_transport_threads(const std::vector<ProcessThread>& before, const std::vector<ProcessThread>& now);

/// Throws DdsError listing every problem of the configuration in $CYCLONEDDS_URI for `domain_id` (nothing when the
/// variable is unset or names no thread).
void require_valid_thread_settings(dds_domainid_t domain_id);

}  // namespace ev4wd::dds
