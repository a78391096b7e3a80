#include "alma/recorder/idl_schemas.hpp"

#include <functional>
#include <set>
#include <sstream>
#include <stdexcept>

namespace alma::recorder {

namespace {
const IdlFile* Find(const std::vector<IdlFile>& files, const std::string& name) {
  for (const auto& f : files) {
    if (name == f.name) return &f;
  }
  return nullptr;
}
}  // namespace

std::string FlattenIdl(const std::string& root, const std::vector<IdlFile>& files) {
  std::string out;
  std::set<std::string> done, active;
  std::function<void(const std::string&, const std::string&)> add = [&](const std::string& name,
                                                                         const std::string& from) {
    if (done.count(name)) return;
    if (active.count(name)) throw std::runtime_error("IDL include cycle through '" + name + "' (from " + from + ")");
    const IdlFile* f = Find(files, name);
    if (f == nullptr) {
      throw std::runtime_error("IDL file '" + name + "' not found" + (from.empty() ? "" : " (included from " + from + ")"));
    }
    active.insert(name);
    std::istringstream in(f->text);
    std::string line, body;
    while (std::getline(in, line)) {
      const size_t first = line.find_first_not_of(" \t");
      if (first != std::string::npos && line.compare(first, 8, "#include") == 0) {
        const size_t a = line.find_first_of("\"<", first + 8);
        const size_t b = a == std::string::npos ? a : line.find_first_of("\">", a + 1);
        if (a == std::string::npos || b == std::string::npos) {
          throw std::runtime_error("malformed #include in " + name + ": " + line);
        }
        add(line.substr(a + 1, b - a - 1), name);
        continue;
      }
      body += line;
      body += '\n';
    }
    active.erase(name);
    done.insert(name);
    out += "// ---- " + name + "\n" + body;
  };
  add(root, "");
  return out;
}

std::string FlattenedIdl(const std::string& type_name) {
  std::string shortname = type_name;
  const size_t colon = shortname.rfind("::");
  if (colon != std::string::npos) shortname = shortname.substr(colon + 2);
  if (shortname.empty()) return "";
  const auto& files = EmbeddedIdlFiles();
  std::string file = shortname + ".idl";
  if (Find(files, file) == nullptr) {
    file.clear();
    for (const auto& f : files) {
      const std::string text = f.text;
      if (text.find("struct " + shortname + " ") != std::string::npos ||
          text.find("struct " + shortname + "{") != std::string::npos) {
        file = f.name;
        break;
      }
    }
    if (file.empty()) return "";
  }
  return FlattenIdl(file, files);
}

}  // namespace alma::recorder
