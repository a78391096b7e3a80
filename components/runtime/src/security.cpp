// DDS Security profile: file layout, Fast DDS properties, governance/permissions documents, `alma security init`.
#include "alma/runtime/security.hpp"

#include <array>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace fs = std::filesystem;

namespace alma::runtime {
namespace {

constexpr const char* kOrganization = "alma";

std::string Absolute(const fs::path& p) { return fs::absolute(p).lexically_normal().string(); }

std::string RequireFile(const fs::path& p, const std::string& what) {
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) {
    throw std::invalid_argument("security: " + what + " '" + p.string() +
                                "' does not exist (generate the directory with `alma security init --out DIR`)");
  }
  return Absolute(p);
}

std::string Topics(const std::vector<std::string>& topics, const char* indent) {
  std::string out;
  for (const auto& t : topics) out += std::string(indent) + "<topic>" + t + "</topic>\n";
  return out;
}

const char* kDomains =
    "        <domains><id_range><min>0</min><max>232</max></id_range></domains>\n";

std::string Rule(const char* kind, const std::vector<std::string>& publish, const std::vector<std::string>& subscribe) {
  std::string out = std::string("      <") + kind + ">\n" + kDomains;
  if (!publish.empty()) out += "        <publish><topics>\n" + Topics(publish, "          ") + "        </topics></publish>\n";
  if (!subscribe.empty())
    out += "        <subscribe><topics>\n" + Topics(subscribe, "          ") + "        </topics></subscribe>\n";
  return out + "      </" + kind + ">\n";
}

std::string Quote(const std::string& s) {
  if (s.find('\'') != std::string::npos) throw std::invalid_argument("security: path with a quote: " + s);
  return "'" + s + "'";
}

// Runs a shell command, throws with its output when it fails.
void Run(const std::string& command) {
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) throw std::runtime_error("security init: cannot run: " + command);
  std::string output;
  std::array<char, 512> buffer{};
  while (std::fgets(buffer.data(), buffer.size(), pipe) != nullptr) output += buffer.data();
  const int status = ::pclose(pipe);
  if (status != 0) throw std::runtime_error("security init: command failed: " + command + "\n" + output);
}

std::string UtcTime(std::time_t t) {
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%S", &tm);
  return buf;
}

void Write(const fs::path& p, const std::string& text) {
  std::ofstream out(p);
  out << text;
  if (!out) throw std::runtime_error("security init: cannot write '" + p.string() + "'");
}

}  // namespace

SecurityFiles SecurityFilesFor(const SecurityConfig& config) {
  if (config.identity.empty()) {
    throw std::invalid_argument("security: directory '" + config.dir +
                                "' given but no identity (ALMA_SECURITY_IDENTITY, or the launch process name)");
  }
  const fs::path dir(config.dir);
  const fs::path id = dir / config.identity;
  std::error_code ec;
  if (!fs::is_directory(id, ec)) {
    throw std::invalid_argument("security: no identity '" + config.identity + "' in '" + config.dir +
                                "' (expected the directory " + id.string() + ")");
  }
  SecurityFiles f;
  f.identity_ca = RequireFile(dir / "ca.cert.pem", "CA certificate");
  f.permissions_ca = f.identity_ca;
  f.governance = RequireFile(dir / "governance.p7s", "signed governance");
  f.certificate = RequireFile(id / "cert.pem", "identity certificate");
  f.private_key = RequireFile(id / "key.pem", "identity private key");
  f.permissions = RequireFile(id / "permissions.p7s", "signed permissions");
  return f;
}

std::vector<std::pair<std::string, std::string>> SecurityProperties(const SecurityConfig& config) {
  const SecurityFiles f = SecurityFilesFor(config);
  const std::string pki = "dds.sec.auth.builtin.PKI-DH.";
  const std::string ac = "dds.sec.access.builtin.Access-Permissions.";
  return {
      {"dds.sec.auth.plugin", "builtin.PKI-DH"},
      {pki + "identity_ca", "file://" + f.identity_ca},
      {pki + "identity_certificate", "file://" + f.certificate},
      {pki + "private_key", "file://" + f.private_key},
      {"dds.sec.access.plugin", "builtin.Access-Permissions"},
      {ac + "permissions_ca", "file://" + f.permissions_ca},
      {ac + "governance", "file://" + f.governance},
      {ac + "permissions", "file://" + f.permissions},
      {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"},
  };
}

const std::vector<std::string>& ProtectedTopics() {
  static const std::vector<std::string> topics = {"/alma/joint_command", "/alma/joint_state", "/alma/task_reference",
                                                  "/alma/gait_command"};
  return topics;
}

const std::vector<IdentityPermissions>& DefaultPermissions() {
  static const std::vector<IdentityPermissions> table = {
      {"planner", {}, {"/alma/task_reference", "/alma/gait_command", "/alma/joint_state"}},
      {"wbc", {"/alma/joint_command"}, {"/alma/joint_state", "/alma/task_reference", "/alma/gait_command"}},
      {"estimator", {}, {"/alma/joint_state", "/alma/joint_command"}},
      {"joint_driver", {"/alma/joint_state"}, {"/alma/joint_command"}},
      {"sim", {}, {}},
      {"recorder", {}, {"*"}},
      {"operator", {"/alma/task_reference", "/alma/gait_command"}, {"*"}},
  };
  return table;
}

std::string GovernanceXml() {
  return R"(<?xml version="1.0" encoding="UTF-8"?>
<!-- alma governance (generated by `alma security init`, docs/security.md): every participant must authenticate
     (PKI-DH) and hold signed permissions; discovery, liveliness, metadata and data are encrypted (AES-GCM-GMAC). -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
)";
}

std::string PermissionsXml(const IdentityPermissions& p, const std::string& not_before, const std::string& not_after) {
  // Fast DDS takes the first rule whose topic list matches: own protected topics, then the other protected topics
  // denied, then every remaining topic allowed; anything else is denied by default.
  std::string out = R"(<?xml version="1.0" encoding="UTF-8"?>
<!-- alma permissions of ')" + p.identity + R"(' (generated by `alma security init`, docs/security.md) -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="alma_)" + p.identity + R"(">
      <subject_name>CN=)" + p.identity + ",O=" + kOrganization + R"(</subject_name>
      <validity><not_before>)" + not_before + "</not_before><not_after>" + not_after + R"(</not_after></validity>
)";
  if (!p.publish.empty() || !p.subscribe.empty()) out += Rule("allow_rule", p.publish, p.subscribe);
  out += Rule("deny_rule", ProtectedTopics(), ProtectedTopics());
  out += Rule("allow_rule", {"*"}, {"*"});
  out += R"(      <default>DENY</default>
    </grant>
  </permissions>
</dds>
)";
  return out;
}

void GenerateSecurityDir(const SecurityInitOptions& options) {
  if (options.out_dir.empty()) throw std::invalid_argument("security init: no output directory");
  if (options.validity_days < 1) throw std::invalid_argument("security init: validity_days must be >= 1");
  const fs::path dir = fs::absolute(options.out_dir);
  fs::create_directories(dir);
  const fs::path ca_key = dir / "ca.key.pem", ca_cert = dir / "ca.cert.pem";
  if (fs::exists(ca_cert) && !options.force) {
    throw std::runtime_error("security init: '" + ca_cert.string() +
                             "' exists (use --force to replace the CA and every identity)");
  }
  const std::string ssl = options.openssl;
  const std::string days = std::to_string(options.validity_days);
  Run(ssl + " ecparam -name prime256v1 -genkey -noout -out " + Quote(ca_key.string()));
  Run(ssl + " req -x509 -new -key " + Quote(ca_key.string()) + " -sha256 -days " + days +
      " -subj '/O=alma/CN=alma CA' -out " + Quote(ca_cert.string()));
  fs::permissions(ca_key, fs::perms::owner_read | fs::perms::owner_write);

  const auto sign = [&](const fs::path& in, const fs::path& out) {
    Run(ssl + " smime -sign -in " + Quote(in.string()) + " -text -out " + Quote(out.string()) + " -signer " +
        Quote(ca_cert.string()) + " -inkey " + Quote(ca_key.string()));
  };
  Write(dir / "governance.xml", GovernanceXml());
  sign(dir / "governance.xml", dir / "governance.p7s");

  const std::time_t now = std::time(nullptr);
  const std::string not_before = UtcTime(now - 24 * 3600);
  const std::string not_after = UtcTime(now + static_cast<std::time_t>(options.validity_days) * 24 * 3600);
  const auto& identities = options.identities.empty() ? DefaultPermissions() : options.identities;
  int serial = 1;
  for (const auto& id : identities) {
    if (id.identity.empty() || id.identity.find_first_of("/,=' ") != std::string::npos) {
      throw std::invalid_argument("security init: invalid identity name '" + id.identity + "'");
    }
    const fs::path d = dir / id.identity;
    fs::create_directories(d);
    const fs::path key = d / "key.pem", csr = d / "cert.csr", cert = d / "cert.pem";
    Run(ssl + " ecparam -name prime256v1 -genkey -noout -out " + Quote(key.string()));
    fs::permissions(key, fs::perms::owner_read | fs::perms::owner_write);
    Run(ssl + " req -new -key " + Quote(key.string()) + " -subj '/O=alma/CN=" + id.identity + "' -out " +
        Quote(csr.string()));
    Run(ssl + " x509 -req -in " + Quote(csr.string()) + " -CA " + Quote(ca_cert.string()) + " -CAkey " +
        Quote(ca_key.string()) + " -set_serial " + std::to_string(now % 1000000 * 100 + ++serial) + " -sha256 -days " +
        days + " -out " + Quote(cert.string()));
    fs::remove(csr);
    Write(d / "permissions.xml", PermissionsXml(id, not_before, not_after));
    sign(d / "permissions.xml", d / "permissions.p7s");
  }
}

}  // namespace alma::runtime
