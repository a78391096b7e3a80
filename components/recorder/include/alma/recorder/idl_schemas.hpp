#pragma once
// The IDL of alma's messages, embedded at build time from idl/*.idl, flattened for MCAP Schema records
// (encoding "omgidl": one self-contained IDL text, includes resolved, each file once, in dependency order).
#include <string>
#include <vector>

namespace alma::recorder {

struct IdlFile {
  const char* name;  ///< "JointState.idl"
  const char* text;
};

/// Every idl/*.idl file as it was at build time.
const std::vector<IdlFile>& EmbeddedIdlFiles();

/// Flattened IDL defining `type_name` ("alma::msg::JointState" or "JointState"); "" when no embedded file
/// defines it. The file of type X is X.idl, else the first file with "struct X".
std::string FlattenedIdl(const std::string& type_name);

/// Resolves the #include lines of `root` against `files` (each file once, included files first).
/// Throws std::runtime_error naming the file for an include that is not in `files` or a cycle.
std::string FlattenIdl(const std::string& root, const std::vector<IdlFile>& files);

}  // namespace alma::recorder
