#pragma once
/// DDS Security profile (opt-in; docs/security.md): authentication (builtin.PKI-DH), access control
/// (builtin.Access-Permissions: signed governance + per-identity signed permissions) and encryption
/// (builtin.AES-GCM-GMAC), all compiled into Debian's Fast DDS 2.9.
///
/// A security directory, written by `alma security init --out DIR` (GenerateSecurityDir()):
///   DIR/ca.cert.pem, DIR/ca.key.pem        the CA (identity CA and permissions CA; keep ca.key.pem off the robot)
///   DIR/governance.xml, governance.p7s     domain rules: no unauthenticated participants, everything encrypted
///   DIR/<identity>/cert.pem, key.pem       the identity (CN=<identity>,O=alma), signed by the CA
///   DIR/<identity>/permissions.xml, .p7s   what the identity may publish / subscribe, signed by the CA
#include <string>
#include <vector>

namespace alma::runtime {

/// Part of TransportConfig: security is on when `dir` is not empty. ALMA_SECURITY_DIR and ALMA_SECURITY_IDENTITY
/// in the environment set it for DefaultTransportConfig(); launch files: `transport: {security: {dir: DIR}}`.
struct SecurityConfig {
  std::string dir;       ///< security directory (see above); empty: security off
  std::string identity;  ///< identity name (a subdirectory of dir), e.g. "wbc"
  bool Enabled() const { return !dir.empty(); }
};

/// The files one participant uses (absolute paths).
struct SecurityFiles {
  std::string identity_ca, certificate, private_key, permissions_ca, governance, permissions;
};

/// Files of `config`; throws std::invalid_argument naming the missing file or an empty identity.
SecurityFiles SecurityFilesFor(const SecurityConfig& config);

/// Fast DDS property names and values ("dds.sec.*") for `config` (validated by SecurityFilesFor()).
std::vector<std::pair<std::string, std::string>> SecurityProperties(const SecurityConfig& config);

/// The permission table (one identity). Protected topics are listed in ProtectedTopics(); every identity may
/// publish and subscribe any other topic (all of them still authenticated and encrypted).
struct IdentityPermissions {
  std::string identity;
  std::vector<std::string> publish;    ///< protected topics this identity may publish
  std::vector<std::string> subscribe;  ///< protected topics it may subscribe ("*": every topic)
};

/// /alma/joint_command, /alma/joint_state, /alma/task_reference, /alma/gait_command.
const std::vector<std::string>& ProtectedTopics();
/// The stack's identities: planner, wbc, estimator, joint_driver, sim, recorder, operator (only wbc publishes
/// JointCommand, only joint_driver JointState, operator TaskReference/GaitCommand and reads everything).
const std::vector<IdentityPermissions>& DefaultPermissions();

/// Governance document (unsigned XML) for domains 0..232.
std::string GovernanceXml();
/// Permissions document (unsigned XML) of one identity, valid from `not_before` to `not_after` (ISO 8601 UTC,
/// e.g. 2026-01-01T00:00:00).
std::string PermissionsXml(const IdentityPermissions& permissions, const std::string& not_before,
                           const std::string& not_after);

struct SecurityInitOptions {
  std::string out_dir;                          ///< created if missing
  std::vector<IdentityPermissions> identities;  ///< empty: DefaultPermissions()
  int validity_days = 3650;
  bool force = false;                           ///< overwrite an existing CA in out_dir
  std::string openssl = "openssl";              ///< the openssl executable
};

/// Generates the CA, every identity, the governance and the signed permissions with openssl (prints nothing;
/// throws std::runtime_error with the failing openssl command and its output).
void GenerateSecurityDir(const SecurityInitOptions& options);

}  // namespace alma::runtime
