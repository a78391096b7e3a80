#pragma once
// Parameters from YAML with a small declarative schema. Every component declares its keys:
//
//   void DeclareParams(ParamSchema& s) override {
//     s.Double("rate_hz").Default(1000).Range(1, 5000).Doc("loop rate");
//     s.String("topic").Default("/alma/joint_state");
//     s.DoubleList("kp").Size(18).Range(0, 2000).Required();
//     s.String("backend").OneOf({"sim", "can"});
//     s.Int("gains.window").Default(10).Min(1);            // nested map: gains: {window: 10}
//   }
//
// Validate() rejects, with one message per problem naming the file, line, key path and the expectation:
// an unknown key, a missing required key, a wrong type, an out-of-range value, a wrong list size.
#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

namespace alma::runtime {

enum class ParamType { kBool, kInt, kDouble, kString, kIntList, kDoubleList, kStringList };
const char* ParamTypeName(ParamType type);

using ParamValue =
    std::variant<bool, int64_t, double, std::string, std::vector<int64_t>, std::vector<double>, std::vector<std::string>>;

/// Thrown for invalid parameters; what() lists every problem, one per line.
class ParamError : public std::runtime_error {
 public:
  ParamError(const std::string& source, std::vector<std::string> problems);
  const std::vector<std::string>& Problems() const { return problems_; }

 private:
  std::vector<std::string> problems_;
};

/// Validated parameter values (defaults filled in).
class Params {
 public:
  bool Has(const std::string& key) const { return values_.count(key) != 0; }
  /// T is bool, int, int64_t, double, std::string, std::vector<int64_t>, std::vector<double> or
  /// std::vector<std::string>. Asking for an undeclared key or the wrong type is a programming error
  /// (std::logic_error); an optional key without default that is absent also throws: check Has() first.
  template <class T>
  T Get(const std::string& key) const;
  const std::string& Source() const { return source_; }
  const std::map<std::string, ParamValue>& Values() const { return values_; }

 private:
  friend class ParamSchema;
  std::string source_;
  std::map<std::string, ParamValue> values_;
};

template <> bool Params::Get<bool>(const std::string&) const;
template <> int Params::Get<int>(const std::string&) const;
template <> int64_t Params::Get<int64_t>(const std::string&) const;
template <> double Params::Get<double>(const std::string&) const;
template <> std::string Params::Get<std::string>(const std::string&) const;
template <> std::vector<int64_t> Params::Get<std::vector<int64_t>>(const std::string&) const;
template <> std::vector<double> Params::Get<std::vector<double>>(const std::string&) const;
template <> std::vector<std::string> Params::Get<std::vector<std::string>>(const std::string&) const;

class ParamSchema {
 public:
  class Entry {
   public:
    Entry& Required();
    Entry& Default(const ParamValue& value);
    Entry& Default(bool value) { return Default(ParamValue(value)); }
    Entry& Default(int value) { return Default(ParamValue(static_cast<int64_t>(value))); }
    Entry& Default(double value) { return Default(ParamValue(value)); }
    Entry& Default(const char* value) { return Default(ParamValue(std::string(value))); }
    Entry& Range(double lo, double hi);  ///< inclusive, for numbers and number lists (each element)
    Entry& Min(double lo);
    Entry& Max(double hi);
    Entry& Size(size_t n);               ///< exact list size
    Entry& OneOf(std::vector<std::string> choices);  ///< allowed values of a string
    Entry& Doc(std::string text);

    // Read access (for Describe and validation).
    std::string key;
    ParamType type = ParamType::kDouble;
    bool required = false;
    bool has_default = false;
    ParamValue default_value;
    double lo = 0.0, hi = 0.0;
    bool has_lo = false, has_hi = false;
    size_t size = 0;
    bool has_size = false;
    std::vector<std::string> choices;
    std::string doc;
    /// "a number in [1, 5000]", "a list of 18 numbers", "one of sim, can", ...
    std::string Expectation() const;
  };

  Entry& Bool(const std::string& key) { return Add(key, ParamType::kBool); }
  Entry& Int(const std::string& key) { return Add(key, ParamType::kInt); }
  Entry& Double(const std::string& key) { return Add(key, ParamType::kDouble); }
  Entry& String(const std::string& key) { return Add(key, ParamType::kString); }
  Entry& IntList(const std::string& key) { return Add(key, ParamType::kIntList); }
  Entry& DoubleList(const std::string& key) { return Add(key, ParamType::kDoubleList); }
  Entry& StringList(const std::string& key) { return Add(key, ParamType::kStringList); }

  /// Validates `node` (a map, or null/absent for "no parameters"). `source` names the file in messages and
  /// `key_prefix` is prepended to key paths (e.g. "processes[0].components[1].params.").
  /// Throws ParamError listing every problem.
  Params Validate(const YAML::Node& node, const std::string& source, const std::string& key_prefix = "") const;
  /// Reads and validates a YAML file; an unreadable or malformed file is a ParamError naming it.
  Params LoadFile(const std::string& path) const;
  /// One line per key: "key (type, default ...): doc".
  std::string Describe() const;
  const std::vector<Entry>& Entries() const { return entries_; }

 private:
  Entry& Add(const std::string& key, ParamType type);
  void ValidateMap(const YAML::Node& map, const std::string& path, const std::string& source,
                   const std::string& key_prefix, std::vector<std::string>& problems) const;
  std::vector<Entry> entries_;
};

}  // namespace alma::runtime
