// DDS Security for one participant: the PKI a directory holds (deploy/security/make-pki, docs/security.md) turned
// into the participant QoS properties of the DDS Security specification (dds.sec.*), with Cyclone's builtin
// authentication, access control and cryptography plugins.
#pragma once

#include <dds/dds.h>

#include <string>
#include <string_view>

#include "dds/entity.hpp"
#include "dds/qos.hpp"

namespace ev4wd::dds {

/// The files of `identity` (a role: "wheel-fl", "allocator", ...) in the PKI directory `dir`.
struct SecurityFiles {
  std::string identity_ca;     ///< ca/identity_ca.pem
  std::string permissions_ca;  ///< ca/permissions_ca.pem
  std::string governance;      ///< governance.p7s
  std::string certificate;     ///< IDENTITY/identity.pem
  std::string private_key;     ///< IDENTITY/identity.key
  std::string permissions;     ///< IDENTITY/permissions.p7s
};

/// The files of `identity` in `dir`; throws std::invalid_argument naming the first that is missing or unreadable.
SecurityFiles security_files(const std::string& dir, std::string_view identity);

/// Where Cyclone's security plugins are (libdds_security_auth.so, _ac, _crypto): $EV4WD_DDS_SECURITY_LIB_DIR if
/// set, else the directory found at build time (Debian: the libddsc0debian folder, not on the loader's path).
/// Throws std::runtime_error if a plugin is not there.
std::string security_plugin_dir();

/// Participant QoS carrying the dds.sec.* properties of `identity` in `dir` (all of them: Cyclone then ignores any
/// security section of its XML configuration for this participant).
Qos security_qos(const std::string& dir, std::string_view identity);

/// A participant on `domain_id`: plain if `dir` is empty, else secured as `identity`. Throws DdsError (with the
/// identity and directory in the message) if DDS Security refuses it: an expired or badly signed permissions
/// document, a certificate not from the identity CA (Cyclone's log says which). First refuses, with the file and
/// thread named, a $CYCLONEDDS_URI whose thread settings Cyclone would abort on (dds/thread_config.hpp); names
/// the threads the participant's creation started without a name (iceoryx's listener on shared memory).
Participant make_participant(dds_domainid_t domain_id, const std::string& dir, std::string_view identity);

}  // namespace ev4wd::dds
