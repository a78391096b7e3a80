#include "alma/recorder/flatten.hpp"

#include <nlohmann/json.hpp>

#include <functional>
#include <stdexcept>

namespace alma::recorder {

std::vector<std::pair<std::string, std::string>> FlattenJson(const std::string& text) {
  nlohmann::ordered_json doc = nlohmann::ordered_json::parse(text, nullptr, false);
  if (doc.is_discarded()) throw std::invalid_argument("not a JSON document");
  std::vector<std::pair<std::string, std::string>> out;
  std::function<void(const nlohmann::ordered_json&, const std::string&)> walk = [&](const nlohmann::ordered_json& j,
                                                                                      const std::string& prefix) {
    if (j.is_object()) {
      for (auto it = j.begin(); it != j.end(); ++it) walk(it.value(), prefix.empty() ? it.key() : prefix + "." + it.key());
    } else if (j.is_array()) {
      for (size_t i = 0; i < j.size(); ++i) walk(j[i], prefix + "[" + std::to_string(i) + "]");
    } else if (j.is_string()) {
      out.emplace_back(prefix, j.get<std::string>());
    } else if (j.is_boolean()) {
      out.emplace_back(prefix, j.get<bool>() ? "1" : "0");
    } else {
      out.emplace_back(prefix, j.dump());
    }
  };
  walk(doc, "");
  return out;
}

std::string CsvField(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

}  // namespace alma::recorder
