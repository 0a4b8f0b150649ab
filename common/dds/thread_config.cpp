#include "dds/thread_config.hpp"

#include <dirent.h>
#include <pthread.h>
#include <sched.h>
#include <strings.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <pugixml.hpp>

#include "dds/error.hpp"

namespace ev4wd::dds {

namespace {

// Cyclone matches element and attribute names without regard to case.
bool same_name(const char* a, const char* b) {
  return strcasecmp(a, b) == 0;
}

std::string trimmed(std::string_view s) {
  const auto space = [](char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; };
  while (!s.empty() && space(s.front())) {
    s.remove_prefix(1);
  }
  while (!s.empty() && space(s.back())) {
    s.remove_suffix(1);
  }
  return std::string(s);
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

pugi::xml_node element(const pugi::xml_node& parent, const char* name) {
  for (const pugi::xml_node c : parent.children()) {
    if (c.type() == pugi::node_element && same_name(c.name(), name)) {
      return c;
    }
  }
  return {};
}

std::string attribute(const pugi::xml_node& node, const char* name) {
  for (const pugi::xml_attribute a : node.attributes()) {
    if (same_name(a.name(), name)) {
      return trimmed(a.value());
    }
  }
  return {};
}

/// A Domain element applies to `id` when its Id is "any" (also when it has none) or that number.
bool domain_applies(const pugi::xml_node& domain, std::uint32_t id) {
  const std::string v = attribute(domain, "Id");
  if (v.empty() || same_name(v.c_str(), "any")) {
    return true;
  }
  char* end = nullptr;
  errno = 0;
  const unsigned long n = std::strtoul(v.c_str(), &end, 10);
  return errno == 0 && *end == '\0' && n == id;
}

void collect(const pugi::xml_node& parent, const std::string& source, std::uint32_t id,
             std::vector<CycloneThreadSetting>& out) {
  for (const pugi::xml_node c : parent.children()) {
    if (c.type() != pugi::node_element || (same_name(c.name(), "Domain") && !domain_applies(c, id))) {
      continue;
    }
    if (!same_name(c.name(), "Threads")) {
      collect(c, source, id, out);
      continue;
    }
    for (const pugi::xml_node t : c.children()) {
      if (t.type() != pugi::node_element || !same_name(t.name(), "Thread")) {
        continue;
      }
      const pugi::xml_node sched = element(t, "Scheduling");
      out.push_back({source, attribute(t, "Name"), lower(trimmed(element(sched, "Class").text().get())),
                     trimmed(element(sched, "Priority").text().get())});
    }
  }
}

/// Reads a CYCLONEDDS_URI list as Cyclone 0.10 does (ddsi_config.c): items separated by commas and white space; an
/// item that starts with '<' is XML that runs on; any other is a file name, tried as written, then without file://.
void read_list(std::string_view list, std::uint32_t id, int& inline_n, std::vector<CycloneThreadSetting>& out) {
  std::size_t pos = 0;
  const auto skip = [&] {
    while (pos < list.size() && (std::isspace(static_cast<unsigned char>(list[pos])) != 0 || list[pos] == ',')) {
      ++pos;
    }
  };
  for (skip(); pos < list.size(); skip()) {
    if (list[pos] == '<') {
      const std::string_view xml = list.substr(pos);
      pugi::xml_document doc;
      if (!doc.load_buffer(xml.data(), xml.size(), pugi::parse_default | pugi::parse_fragment)) {
        return;
      }
      collect(doc, "CYCLONEDDS_URI (inline XML " + std::to_string(++inline_n) + ")", id, out);
      // Text between or after fragments holds the list's further items.
      for (const pugi::xml_node c : doc.children()) {
        if (c.type() == pugi::node_pcdata) {
          read_list(c.value(), id, inline_n, out);
        }
      }
      return;
    }
    const std::size_t comma = list.find(',', pos);
    const std::string item(list.substr(pos, comma == std::string_view::npos ? std::string_view::npos : comma - pos));
    pos = comma == std::string_view::npos ? list.size() : comma;
    pugi::xml_document doc;
    std::string path = item;
    if (!doc.load_file(path.c_str())) {
      if (item.rfind("file://", 0) != 0) {
        continue;
      }
      path = item.substr(7);
      if (!doc.load_file(path.c_str())) {
        continue;
      }
    }
    collect(doc, path, id, out);
  }
}

void* idle(void* /*unused*/) {
  return nullptr;
}

std::string known_names() {
  std::string s;
  for (const std::string& n : configurable_cyclone_threads()) {
    s += (s.empty() ? "" : ", ") + n;
  }
  return s;
}

}  // namespace

const std::vector<std::string>& configurable_cyclone_threads() {
  static const std::vector<std::string> names{"recv",      "tev",     "gc",     "lease", "dq.builtins",
                                              "xmit.user", "dq.user", "debmon", "fsm"};
  return names;
}

std::vector<CycloneThreadSetting> cyclone_thread_settings(std::string_view uri, std::uint32_t domain_id) {
  std::vector<CycloneThreadSetting> out;
  int inline_n = 0;
  read_list(uri, domain_id, inline_n, out);
  return out;
}

bool fifo_thread_permitted(int priority) {
  pthread_attr_t attr;
  if (pthread_attr_init(&attr) != 0) {
    return false;
  }
  sched_param sp{};
  sp.sched_priority = priority;
  bool ok = pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED) == 0 &&
            pthread_attr_setschedpolicy(&attr, SCHED_FIFO) == 0 && pthread_attr_setschedparam(&attr, &sp) == 0;
  pthread_t t{};
  ok = ok && pthread_create(&t, &attr, idle, nullptr) == 0;
  if (ok) {
    pthread_join(t, nullptr);
  }
  pthread_attr_destroy(&attr);
  return ok;
}

std::vector<std::string> thread_setting_problems(const std::vector<CycloneThreadSetting>& settings,
                                                 const std::function<bool(int)>& fifo_permitted) {
  std::vector<std::string> problems;
  const int fifo_min = sched_get_priority_min(SCHED_FIFO);
  const int fifo_max = sched_get_priority_max(SCHED_FIFO);
  for (const CycloneThreadSetting& s : settings) {
    // Cyclone expands environment variables ($X, ${X}, ${X:-default}) in its configuration's values when it reads
    // them; a setting that names one is its to judge, never refused here on the unexpanded text.
    if ((s.name + s.sched_class + s.priority).find('$') != std::string::npos) {
      continue;
    }
    const std::string where = s.source + ": Threads/Thread[@Name=\"" + s.name + "\"]: ";
    const auto& names = configurable_cyclone_threads();
    if (std::find(names.begin(), names.end(), s.name) == names.end()) {
      std::string p = where + "not a thread Cyclone DDS 0.10 lets its XML configure (" + known_names() + ")";
      if (s.name.rfind("recv", 0) == 0) {
        p += "; its receive threads recvUC and recvMC take no XML settings: the services raise them themselves "
             "(--dds-rt-priority, --dds-rt-threads)";
      }
      problems.push_back(p);
      continue;
    }
    bool has_priority = false;
    long priority = 0;
    if (!s.priority.empty() && !same_name(s.priority.c_str(), "default")) {
      char* end = nullptr;
      errno = 0;
      priority = std::strtol(s.priority.c_str(), &end, 10);
      if (errno != 0 || *end != '\0') {
        problems.push_back(where + "Scheduling/Priority \"" + s.priority + "\" is neither a whole number nor default");
        continue;
      }
      has_priority = true;
    }
    const std::string cls = s.sched_class.empty() ? "default" : s.sched_class;
    if (cls == "realtime") {
      if (!has_priority) {
        problems.push_back(where + "Scheduling/Class realtime needs a Scheduling/Priority in " +
                           std::to_string(fifo_min) + ".." + std::to_string(fifo_max) +
                           " (without one Cyclone asks SCHED_FIFO at 0 and aborts)");
      } else if (priority < fifo_min || priority > fifo_max) {
        problems.push_back(where + "Scheduling/Priority " + std::to_string(priority) +
                           " is out of SCHED_FIFO's range " + std::to_string(fifo_min) + ".." +
                           std::to_string(fifo_max));
      } else if (!fifo_permitted(static_cast<int>(priority))) {
        problems.push_back(
            where + "SCHED_FIFO " + std::to_string(priority) +
            " is not permitted to this process (it needs CAP_SYS_NICE or RLIMIT_RTPRIO >= " + std::to_string(priority) +
            "): Cyclone would abort creating the thread. The services' own --rt-priority runs without "
            "the privilege and says so; an XML thread setting cannot");
      }
    } else if (cls == "timeshare" || cls == "default") {
      if (has_priority && priority != 0) {
        problems.push_back(where + "Scheduling/Priority " + std::to_string(priority) + " with Class " + cls +
                           ": Linux's SCHED_OTHER has only priority 0 (a priority needs Class realtime)");
      }
    } else {
      problems.push_back(where + "Scheduling/Class \"" + s.sched_class + "\" is none of realtime, timeshare, default");
    }
  }
  return problems;
}

std::vector<ProcessThread> process_threads() {
  std::vector<ProcessThread> out;
  DIR* d = opendir("/proc/self/task");
  if (d == nullptr) {
    return out;
  }
  while (const dirent* e = readdir(d)) {
    if (e->d_name[0] == '.') {
      continue;
    }
    ProcessThread t;
    t.tid = static_cast<pid_t>(std::atoi(e->d_name));
    std::ifstream(std::string("/proc/self/task/") + e->d_name + "/comm") >> t.name;
    out.push_back(t);
  }
  closedir(d);
  return out;
}

int name_transport_threads(const std::vector<ProcessThread>& before, const std::vector<ProcessThread>& now) {
  std::string own;
  std::ifstream("/proc/self/comm") >> own;
  const auto keep_alive =
      std::find_if(now.begin(), now.end(), [](const ProcessThread& t) { return t.name == "KeepAlive"; });
  if (keep_alive == now.end()) {
    return 0;
  }
  const ProcessThread* listener = nullptr;
  for (const ProcessThread& t : now) {
    const bool old = std::any_of(before.begin(), before.end(), [&](const ProcessThread& b) { return b.tid == t.tid; });
    if (old || t.tid == getpid() || t.tid < keep_alive->tid || t.name != own) {
      continue;
    }
    if (listener == nullptr || t.tid < listener->tid) {
      listener = &t;
    }
  }
  if (listener == nullptr) {
    return 0;
  }
  std::ofstream comm("/proc/self/task/" + std::to_string(listener->tid) + "/comm");
  comm << kIoxListenerThread;
  comm.flush();
  return comm ? 1 : 0;
}

void require_valid_thread_settings(dds_domainid_t domain_id) {
  const char* uri = std::getenv("CYCLONEDDS_URI");
  if (uri == nullptr) {
    return;
  }
  const std::vector<std::string> problems =
      thread_setting_problems(cyclone_thread_settings(uri, domain_id), fifo_thread_permitted);
  if (problems.empty()) {
    return;
  }
  std::string what = "Cyclone DDS configuration refused before creating the participant";
  for (const std::string& p : problems) {
    what += "\n  " + p;
  }
  throw DdsError(what, DDS_RETCODE_BAD_PARAMETER);
}

}  // namespace ev4wd::dds
