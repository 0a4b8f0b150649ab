#include "dds/security.hpp"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <stdexcept>

#include "dds/thread_config.hpp"

namespace ev4wd::dds {

namespace fs = std::filesystem;

namespace {

std::string readable(const fs::path& p, std::string_view what) {
  if (!fs::is_regular_file(p) || access(p.c_str(), R_OK) != 0) {
    throw std::invalid_argument("DDS Security: " + std::string(what) + " " + p.string() +
                                " is missing or unreadable (make the PKI with deploy/security/make-pki DIR)");
  }
  return fs::absolute(p).string();
}

}  // namespace

SecurityFiles security_files(const std::string& dir, std::string_view identity) {
  const fs::path d(dir);
  if (!fs::is_directory(d)) {
    throw std::invalid_argument("DDS Security: " + dir + " is not a directory (make it with deploy/security/make-pki)");
  }
  if (identity.empty() || identity.find('/') != std::string_view::npos) {
    throw std::invalid_argument("DDS Security: bad identity '" + std::string(identity) + "'");
  }
  const fs::path id = d / std::string(identity);
  SecurityFiles f;
  f.identity_ca = readable(d / "ca" / "identity_ca.pem", "identity CA");
  f.permissions_ca = readable(d / "ca" / "permissions_ca.pem", "permissions CA");
  f.governance = readable(d / "governance.p7s", "governance document");
  f.certificate = readable(id / "identity.pem", "identity certificate of " + std::string(identity) + ",");
  f.private_key = readable(id / "identity.key", "private key of " + std::string(identity) + ",");
  f.permissions = readable(id / "permissions.p7s", "permissions document of " + std::string(identity) + ",");
  return f;
}

std::string security_plugin_dir() {
  const char* env = std::getenv("EV4WD_DDS_SECURITY_LIB_DIR");
  const std::string dir = env != nullptr && *env != '\0' ? std::string(env) : std::string(EV4WD_DDS_SECURITY_LIB_DIR);
  for (const char* lib : {"libdds_security_auth.so", "libdds_security_ac.so", "libdds_security_crypto.so"}) {
    if (!fs::exists(fs::path(dir) / lib)) {
      throw std::runtime_error("DDS Security: plugin " + (fs::path(dir) / lib).string() +
                               " not found (Debian package libddsc0debian; or set EV4WD_DDS_SECURITY_LIB_DIR)");
    }
  }
  return dir;
}

Qos security_qos(const std::string& dir, std::string_view identity) {
  const SecurityFiles f = security_files(dir, identity);
  const std::string lib = security_plugin_dir();
  Qos q;
  auto prop = [&q](const char* name, const std::string& value) { dds_qset_prop(q.get(), name, value.c_str()); };
  prop("dds.sec.auth.library.path", lib + "/libdds_security_auth.so");
  prop("dds.sec.auth.library.init", "init_authentication");
  prop("dds.sec.auth.library.finalize", "finalize_authentication");
  prop("dds.sec.access.library.path", lib + "/libdds_security_ac.so");
  prop("dds.sec.access.library.init", "init_access_control");
  prop("dds.sec.access.library.finalize", "finalize_access_control");
  prop("dds.sec.crypto.library.path", lib + "/libdds_security_crypto.so");
  prop("dds.sec.crypto.library.init", "init_crypto");
  prop("dds.sec.crypto.library.finalize", "finalize_crypto");
  prop("dds.sec.auth.identity_ca", "file:" + f.identity_ca);
  prop("dds.sec.auth.identity_certificate", "file:" + f.certificate);
  prop("dds.sec.auth.private_key", "file:" + f.private_key);
  prop("dds.sec.access.permissions_ca", "file:" + f.permissions_ca);
  prop("dds.sec.access.governance", "file:" + f.governance);
  prop("dds.sec.access.permissions", "file:" + f.permissions);
  return q;
}

Participant make_participant(dds_domainid_t domain_id, const std::string& dir, std::string_view identity) {
  require_valid_thread_settings(domain_id);
  const std::vector<ProcessThread> before = process_threads();
  const auto named = [&before](Participant p) {
    name_transport_threads(before, process_threads());
    return p;
  };
  if (dir.empty()) {
    return named(Participant(domain_id));
  }
  const Qos q = security_qos(dir, identity);
  try {
    return named(Participant(domain_id, q.get()));
  } catch (const DdsError& e) {
    throw DdsError("dds_create_participant: DDS Security refused identity " + std::string(identity) + " of " + dir +
                       " (Cyclone's log says why: expired permissions, a certificate of another CA, a bad signature)",
                   e.code());
  }
}

}  // namespace ev4wd::dds
