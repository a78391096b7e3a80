// Declarative parameter schema and YAML validation with messages naming file, line, key and expectation.
#include "alma/runtime/params.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

namespace alma::runtime {

const char* ParamTypeName(ParamType type) {
  switch (type) {
    case ParamType::kBool: return "bool";
    case ParamType::kInt: return "int";
    case ParamType::kDouble: return "double";
    case ParamType::kString: return "string";
    case ParamType::kIntList: return "int list";
    case ParamType::kDoubleList: return "double list";
    case ParamType::kStringList: return "string list";
  }
  return "?";
}

namespace {
std::string JoinProblems(const std::string& source, const std::vector<std::string>& problems) {
  std::ostringstream out;
  out << "invalid parameters in " << source << ":";
  for (const auto& p : problems) out << "\n  " << p;
  return out.str();
}

std::string Number(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

std::string Where(const std::string& source, const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  if (mark.line < 0) return source;
  return source + ":" + std::to_string(mark.line + 1);
}

std::string DescribeNode(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Null: return "nothing (null)";
    case YAML::NodeType::Scalar: return "'" + node.Scalar() + "'";
    case YAML::NodeType::Sequence: return "a list of " + std::to_string(node.size()) + " elements";
    case YAML::NodeType::Map: return "a map";
    default: return "an undefined value";
  }
}

// The value of the dotted key parts[i..] under `node`: nested maps ({door: {enabled: true}}), a flat dotted key
// ({door.enabled: true}, which the validation accepts too) or a mix of both.
YAML::Node Lookup(const YAML::Node& node, const std::vector<std::string>& parts, size_t i) {
  if (i == parts.size()) return node;
  if (!node.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
  std::string key;
  for (size_t j = i; j < parts.size(); ++j) {
    key += (j > i ? "." : "") + parts[j];
    const YAML::Node child = node[key];
    if (!child.IsDefined()) continue;
    const YAML::Node found = Lookup(child, parts, j + 1);
    if (found.IsDefined()) return found;
  }
  return YAML::Node(YAML::NodeType::Undefined);
}

bool ParseBool(const YAML::Node& node, bool& out) {
  if (!node.IsScalar()) return false;
  const std::string& s = node.Scalar();
  if (s == "true" || s == "True" || s == "TRUE") return out = true, true;
  if (s == "false" || s == "False" || s == "FALSE") return out = false, true;
  return false;
}

bool ParseInt(const YAML::Node& node, int64_t& out) {
  if (!node.IsScalar()) return false;
  const std::string& s = node.Scalar();
  if (s.empty()) return false;
  size_t used = 0;
  try {
    long long v = std::stoll(s, &used, 10);
    if (used != s.size()) return false;
    out = v;
    return true;
  } catch (...) {
    return false;
  }
}

bool ParseDouble(const YAML::Node& node, double& out) {
  if (!node.IsScalar()) return false;
  const std::string& s = node.Scalar();
  if (s.empty()) return false;
  if (s == ".inf" || s == "+.inf") return out = std::numeric_limits<double>::infinity(), true;
  if (s == "-.inf") return out = -std::numeric_limits<double>::infinity(), true;
  size_t used = 0;
  try {
    double v = std::stod(s, &used);
    if (used != s.size() || std::isnan(v)) return false;
    out = v;
    return true;
  } catch (...) {
    return false;
  }
}
}  // namespace

ParamError::ParamError(const std::string& source, std::vector<std::string> problems)
    : std::runtime_error(JoinProblems(source, problems)), problems_(std::move(problems)) {}

ParamSchema::Entry& ParamSchema::Entry::Required() {
  required = true;
  return *this;
}
ParamSchema::Entry& ParamSchema::Entry::Default(const ParamValue& value) {
  // Integer literals are accepted as defaults of double keys.
  if (type == ParamType::kDouble && std::holds_alternative<int64_t>(value)) {
    default_value = static_cast<double>(std::get<int64_t>(value));
  } else if (type == ParamType::kInt && std::holds_alternative<double>(value)) {
    default_value = static_cast<int64_t>(std::get<double>(value));
  } else {
    default_value = value;
  }
  has_default = true;
  return *this;
}
ParamSchema::Entry& ParamSchema::Entry::Range(double l, double h) {
  lo = l, hi = h, has_lo = has_hi = true;
  return *this;
}
ParamSchema::Entry& ParamSchema::Entry::Min(double l) {
  lo = l, has_lo = true;
  return *this;
}
ParamSchema::Entry& ParamSchema::Entry::Max(double h) {
  hi = h, has_hi = true;
  return *this;
}
ParamSchema::Entry& ParamSchema::Entry::Size(size_t n) {
  size = n, has_size = true;
  return *this;
}
ParamSchema::Entry& ParamSchema::Entry::OneOf(std::vector<std::string> c) {
  choices = std::move(c);
  return *this;
}
ParamSchema::Entry& ParamSchema::Entry::Doc(std::string text) {
  doc = std::move(text);
  return *this;
}

std::string ParamSchema::Entry::Expectation() const {
  std::ostringstream out;
  auto range = [&]() {
    if (has_lo && has_hi) return " in [" + Number(lo) + ", " + Number(hi) + "]";
    if (has_lo) return " >= " + Number(lo);
    if (has_hi) return " <= " + Number(hi);
    return std::string();
  };
  switch (type) {
    case ParamType::kBool: out << "a bool (true/false)"; break;
    case ParamType::kInt: out << "an integer" << range(); break;
    case ParamType::kDouble: out << "a number" << range(); break;
    case ParamType::kString:
      if (choices.empty()) {
        out << "a string";
      } else {
        out << "one of ";
        for (size_t i = 0; i < choices.size(); ++i) out << (i ? ", " : "") << choices[i];
      }
      break;
    case ParamType::kIntList:
    case ParamType::kDoubleList:
    case ParamType::kStringList: {
      out << "a list of " << (has_size ? std::to_string(size) + " " : "");
      out << (type == ParamType::kIntList ? "integers" : type == ParamType::kDoubleList ? "numbers" : "strings");
      const std::string r = range();
      if (!r.empty()) out << ", each" << r;
      break;
    }
  }
  return out.str();
}

ParamSchema::Entry& ParamSchema::Add(const std::string& key, ParamType type) {
  for (const auto& e : entries_) {
    if (e.key == key) throw std::logic_error("parameter '" + key + "' declared twice");
  }
  Entry entry;
  entry.key = key;
  entry.type = type;
  entries_.push_back(entry);
  return entries_.back();
}

namespace {
// Checks a scalar number against the entry's bounds.
bool InRange(const ParamSchema::Entry& e, double v) { return !(e.has_lo && v < e.lo) && !(e.has_hi && v > e.hi); }

// Converts `node` for `entry`; on failure appends a problem and returns false.
bool Convert(const ParamSchema::Entry& e, const YAML::Node& node, const std::string& where, const std::string& key,
             ParamValue& out, std::vector<std::string>& problems) {
  auto fail = [&](const std::string& got) {
    problems.push_back(where + ": key '" + key + "': expected " + e.Expectation() + ", got " + got);
    return false;
  };
  switch (e.type) {
    case ParamType::kBool: {
      bool b = false;
      if (!ParseBool(node, b)) return fail(DescribeNode(node));
      out = b;
      return true;
    }
    case ParamType::kInt: {
      int64_t i = 0;
      if (!ParseInt(node, i)) return fail(DescribeNode(node));
      if (!InRange(e, static_cast<double>(i))) return fail(std::to_string(i) + " (out of range)");
      out = i;
      return true;
    }
    case ParamType::kDouble: {
      double d = 0;
      if (!ParseDouble(node, d)) return fail(DescribeNode(node));
      if (!InRange(e, d)) return fail(node.Scalar() + " (out of range)");
      out = d;
      return true;
    }
    case ParamType::kString: {
      if (!node.IsScalar()) return fail(DescribeNode(node));
      const std::string s = node.Scalar();
      if (!e.choices.empty() && std::find(e.choices.begin(), e.choices.end(), s) == e.choices.end()) {
        return fail("'" + s + "'");
      }
      out = s;
      return true;
    }
    case ParamType::kIntList:
    case ParamType::kDoubleList:
    case ParamType::kStringList: {
      if (!node.IsSequence()) return fail(DescribeNode(node));
      if (e.has_size && node.size() != e.size) return fail("a list of " + std::to_string(node.size()) + " elements");
      std::vector<int64_t> ints;
      std::vector<double> doubles;
      std::vector<std::string> strings;
      for (size_t i = 0; i < node.size(); ++i) {
        const YAML::Node element = node[i];
        const std::string element_key = key + "[" + std::to_string(i) + "]";
        if (e.type == ParamType::kIntList) {
          int64_t v = 0;
          if (!ParseInt(element, v)) return fail(DescribeNode(element) + " at " + element_key);
          if (!InRange(e, static_cast<double>(v))) return fail(std::to_string(v) + " (out of range) at " + element_key);
          ints.push_back(v);
        } else if (e.type == ParamType::kDoubleList) {
          double v = 0;
          if (!ParseDouble(element, v)) return fail(DescribeNode(element) + " at " + element_key);
          if (!InRange(e, v)) return fail(element.Scalar() + " (out of range) at " + element_key);
          doubles.push_back(v);
        } else {
          if (!element.IsScalar()) return fail(DescribeNode(element) + " at " + element_key);
          strings.push_back(element.Scalar());
        }
      }
      if (e.type == ParamType::kIntList) out = ints;
      else if (e.type == ParamType::kDoubleList) out = doubles;
      else out = strings;
      return true;
    }
  }
  return false;
}
}  // namespace

void ParamSchema::ValidateMap(const YAML::Node& map, const std::string& path, const std::string& source,
                              const std::string& key_prefix, std::vector<std::string>& problems) const {
  for (auto it = map.begin(); it != map.end(); ++it) {
    const std::string key = it->first.as<std::string>();
    const std::string full = path.empty() ? key : path + "." + key;
    bool is_leaf = false, is_group = false;
    for (const auto& e : entries_) {
      if (e.key == full) is_leaf = true;
      if (e.key.rfind(full + ".", 0) == 0) is_group = true;
    }
    if (is_leaf) continue;  // converted below
    if (is_group) {
      if (!it->second.IsMap()) {
        problems.push_back(Where(source, it->second) + ": key '" + key_prefix + full + "': expected a map, got " +
                           DescribeNode(it->second));
      } else {
        ValidateMap(it->second, full, source, key_prefix, problems);
      }
      continue;
    }
    // Unknown: list the keys that are allowed at this level.
    std::set<std::string> known;
    for (const auto& e : entries_) {
      if (!path.empty() && e.key.rfind(path + ".", 0) != 0) continue;
      const std::string rest = path.empty() ? e.key : e.key.substr(path.size() + 1);
      known.insert(rest.substr(0, rest.find('.')));
    }
    std::string list;
    for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
    problems.push_back(Where(source, it->first) + ": unknown key '" + key_prefix + full + "' (expected one of: " +
                       (list.empty() ? "no keys" : list) + ")");
  }
}

Params ParamSchema::Validate(const YAML::Node& node, const std::string& source, const std::string& key_prefix) const {
  std::vector<std::string> problems;
  Params params;
  params.source_ = source;
  const bool empty = !node.IsDefined() || node.IsNull();
  if (!empty && !node.IsMap()) {
    std::string where = key_prefix.empty() ? "top level" : "key '" + key_prefix.substr(0, key_prefix.size() - 1) + "'";
    throw ParamError(source, {Where(source, node) + ": " + where + ": expected a map of parameters, got " +
                                  DescribeNode(node)});
  }
  if (!empty) ValidateMap(node, "", source, key_prefix, problems);
  for (const auto& e : entries_) {
    // Walk the dotted path (no Node assignment: that would write into the tree and lose the marks).
    std::vector<std::string> parts;
    {
      std::stringstream split(e.key);
      std::string part;
      while (std::getline(split, part, '.')) parts.push_back(part);
    }
    const YAML::Node value = empty ? YAML::Node() : Lookup(node, parts, 0);
    const bool found = value.IsDefined();
    if (!found || value.IsNull()) {
      if (e.required) {
        problems.push_back(source + ": missing required key '" + key_prefix + e.key + "' (" + e.Expectation() + ")");
      } else if (e.has_default) {
        params.values_[e.key] = e.default_value;
      }
      continue;
    }
    ParamValue converted;
    if (Convert(e, value, Where(source, value), key_prefix + e.key, converted, problems)) {
      params.values_[e.key] = std::move(converted);
    }
  }
  if (!problems.empty()) throw ParamError(source, problems);
  return params;
}

Params ParamSchema::LoadFile(const std::string& path) const {
  std::ifstream in(path);
  if (!in) throw ParamError(path, {path + ": cannot open the file"});
  YAML::Node node;
  try {
    node = YAML::Load(in);
  } catch (const YAML::Exception& e) {
    throw ParamError(path, {path + ":" + std::to_string(e.mark.line + 1) + ": malformed YAML: " + e.msg});
  }
  return Validate(node, path);
}

std::string ParamSchema::Describe() const {
  std::ostringstream out;
  for (const auto& e : entries_) {
    out << "  " << e.key << ": " << e.Expectation();
    if (e.required) out << ", required";
    if (e.has_default) {
      out << ", default ";
      std::visit(
          [&](const auto& v) {
            using V = std::decay_t<decltype(v)>;
            if constexpr (std::is_same_v<V, bool>) out << (v ? "true" : "false");
            else if constexpr (std::is_same_v<V, std::string>) out << "'" << v << "'";
            else if constexpr (std::is_arithmetic_v<V>) out << v;
            else {
              out << "[";
              for (size_t i = 0; i < v.size(); ++i) out << (i ? ", " : "") << v[i];
              out << "]";
            }
          },
          e.default_value);
    }
    if (!e.doc.empty()) out << " -- " << e.doc;
    out << "\n";
  }
  return out.str();
}

namespace {
template <class T>
const T& GetAs(const std::map<std::string, ParamValue>& values, const std::string& key, const char* type) {
  auto it = values.find(key);
  if (it == values.end()) throw std::logic_error("parameter '" + key + "' has no value (not declared, or absent)");
  const T* v = std::get_if<T>(&it->second);
  if (v == nullptr) throw std::logic_error(std::string("parameter '") + key + "' is not of type " + type);
  return *v;
}
}  // namespace

template <>
bool Params::Get<bool>(const std::string& key) const { return GetAs<bool>(values_, key, "bool"); }
template <>
int64_t Params::Get<int64_t>(const std::string& key) const { return GetAs<int64_t>(values_, key, "int"); }
template <>
int Params::Get<int>(const std::string& key) const { return static_cast<int>(GetAs<int64_t>(values_, key, "int")); }
template <>
double Params::Get<double>(const std::string& key) const { return GetAs<double>(values_, key, "double"); }
template <>
std::string Params::Get<std::string>(const std::string& key) const {
  return GetAs<std::string>(values_, key, "string");
}
template <>
std::vector<int64_t> Params::Get<std::vector<int64_t>>(const std::string& key) const {
  return GetAs<std::vector<int64_t>>(values_, key, "int list");
}
template <>
std::vector<double> Params::Get<std::vector<double>>(const std::string& key) const {
  return GetAs<std::vector<double>>(values_, key, "double list");
}
template <>
std::vector<std::string> Params::Get<std::vector<std::string>>(const std::string& key) const {
  return GetAs<std::vector<std::string>>(values_, key, "string list");
}

}  // namespace alma::runtime
