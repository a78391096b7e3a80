// Parameter validation: every bad-input case gives an error naming the file, the key and the expectation.
#include "alma/runtime/params.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

using alma::runtime::ParamError;
using alma::runtime::ParamSchema;
using alma::runtime::Params;

namespace {

ParamSchema Schema() {
  ParamSchema s;
  s.Double("rate_hz").Default(1000.0).Range(1, 5000);
  s.String("backend").Required().OneOf({"sim", "can"});
  s.Int("window").Default(10).Min(1);
  s.Bool("verbose").Default(false);
  s.DoubleList("kp").Size(3).Range(0, 100).Default(alma::runtime::ParamValue(std::vector<double>{1, 2, 3}));
  s.Double("gains.kd").Default(2.0).Min(0);
  s.StringList("topics");
  return s;
}

std::string WriteFile(const std::string& name, const std::string& text) {
  const std::string path = std::string(::testing::TempDir()) + name;
  std::ofstream(path) << text;
  return path;
}

// Validates `text` from a file and returns the error message ("" when valid).
std::string ErrorOf(const std::string& text) {
  const std::string path = WriteFile("params_test.yaml", text);
  try {
    Schema().LoadFile(path);
  } catch (const ParamError& e) {
    return e.what();
  }
  return "";
}

void ExpectContains(const std::string& text, const std::string& part) {
  EXPECT_NE(text.find(part), std::string::npos) << "'" << part << "' not in:\n" << text;
}

}  // namespace

TEST(Params, ValidFileWithDefaults) {
  const std::string path = WriteFile("ok.yaml", "backend: sim\nrate_hz: 400\ngains:\n  kd: 0.5\ntopics: [/a, /b]\n");
  const Params p = Schema().LoadFile(path);
  EXPECT_EQ(p.Get<std::string>("backend"), "sim");
  EXPECT_DOUBLE_EQ(p.Get<double>("rate_hz"), 400.0);
  EXPECT_EQ(p.Get<int>("window"), 10);
  EXPECT_FALSE(p.Get<bool>("verbose"));
  EXPECT_EQ(p.Get<std::vector<double>>("kp"), (std::vector<double>{1, 2, 3}));
  EXPECT_DOUBLE_EQ(p.Get<double>("gains.kd"), 0.5);
  EXPECT_EQ(p.Get<std::vector<std::string>>("topics"), (std::vector<std::string>{"/a", "/b"}));
  EXPECT_EQ(p.Source(), path);
}

// A flat dotted key is the same parameter as the nested form (the validation accepted it, but its value used to be
// ignored in favour of the default: the scenario runner's estimator door parameters were silently dropped).
TEST(Params, FlatDottedKeyIsTheNestedParameter) {
  const Params p = Schema().LoadFile(WriteFile("flat.yaml", "backend: sim\ngains.kd: 0.25\n"));
  EXPECT_DOUBLE_EQ(p.Get<double>("gains.kd"), 0.25);
  EXPECT_NE(ErrorOf("backend: sim\ngains.kd: -1\n"), "");  // validated like the nested form
}

TEST(Params, IntegerLiteralIsANumber) {
  EXPECT_EQ(ErrorOf("backend: can\nrate_hz: 5000\n"), "");
}

TEST(Params, UnknownKeyNamesFileLineKeyAndChoices) {
  const std::string e = ErrorOf("backend: sim\nrate_hzz: 100\n");
  ExpectContains(e, "params_test.yaml:2");
  ExpectContains(e, "unknown key 'rate_hzz'");
  ExpectContains(e, "rate_hz");
  ExpectContains(e, "backend");
}

TEST(Params, UnknownNestedKey) {
  const std::string e = ErrorOf("backend: sim\ngains:\n  kp: 1\n");
  ExpectContains(e, "params_test.yaml:3");
  ExpectContains(e, "unknown key 'gains.kp'");
  ExpectContains(e, "expected one of: kd");
}

TEST(Params, MissingRequiredKey) {
  const std::string e = ErrorOf("rate_hz: 100\n");
  ExpectContains(e, "params_test.yaml");
  ExpectContains(e, "missing required key 'backend'");
  ExpectContains(e, "one of sim, can");
}

TEST(Params, EmptyFileMissesRequiredKey) {
  ExpectContains(ErrorOf(""), "missing required key 'backend'");
}

TEST(Params, WrongTypes) {
  {
    const std::string e = ErrorOf("backend: sim\nrate_hz: fast\n");
    ExpectContains(e, "params_test.yaml:2");
    ExpectContains(e, "key 'rate_hz': expected a number in [1, 5000], got 'fast'");
  }
  {
    const std::string e = ErrorOf("backend: sim\nwindow: 2.5\n");
    ExpectContains(e, "key 'window': expected an integer >= 1, got '2.5'");
  }
  {
    const std::string e = ErrorOf("backend: sim\nverbose: 1\n");
    ExpectContains(e, "key 'verbose': expected a bool (true/false), got '1'");
  }
  {
    const std::string e = ErrorOf("backend: [sim]\n");
    ExpectContains(e, "key 'backend': expected one of sim, can, got a list of 1 elements");
  }
  {
    const std::string e = ErrorOf("backend: sim\ngains: 3\n");
    ExpectContains(e, "key 'gains': expected a map");
  }
  {
    const std::string e = ErrorOf("backend: sim\nkp: [1, x, 3]\n");
    ExpectContains(e, "key 'kp': expected a list of 3 numbers, each in [0, 100], got 'x' at kp[1]");
  }
}

TEST(Params, OutOfRange) {
  {
    const std::string e = ErrorOf("backend: sim\nrate_hz: 0.5\n");
    ExpectContains(e, "params_test.yaml:2");
    ExpectContains(e, "key 'rate_hz': expected a number in [1, 5000], got 0.5 (out of range)");
  }
  {
    const std::string e = ErrorOf("backend: sim\nwindow: 0\n");
    ExpectContains(e, "key 'window': expected an integer >= 1, got 0 (out of range)");
  }
  {
    const std::string e = ErrorOf("backend: sim\nkp: [1, 2, 300]\n");
    ExpectContains(e, "got 300 (out of range) at kp[2]");
  }
  {
    const std::string e = ErrorOf("backend: ethercat\n");
    ExpectContains(e, "key 'backend': expected one of sim, can, got 'ethercat'");
  }
}

TEST(Params, WrongListSize) {
  const std::string e = ErrorOf("backend: sim\nkp: [1, 2]\n");
  ExpectContains(e, "key 'kp': expected a list of 3 numbers, each in [0, 100], got a list of 2 elements");
}

TEST(Params, EveryProblemIsReported) {
  try {
    Schema().LoadFile(WriteFile("many.yaml", "rate_hz: -1\nfoo: 1\n"));
    FAIL() << "no error";
  } catch (const ParamError& e) {
    EXPECT_EQ(e.Problems().size(), 3u) << e.what();  // unknown foo, missing backend, rate out of range
  }
}

TEST(Params, MalformedAndMissingFiles) {
  ExpectContains(ErrorOf("backend: [sim\n"), "malformed YAML");
  try {
    Schema().LoadFile("/nonexistent/dir/params.yaml");
    FAIL() << "no error";
  } catch (const ParamError& e) {
    ExpectContains(e.what(), "/nonexistent/dir/params.yaml: cannot open the file");
  }
  ExpectContains(ErrorOf("- 1\n- 2\n"), "expected a map of parameters");
}

TEST(Params, KeyPrefixInMessages) {
  YAML::Node node = YAML::Load("backend: sim\nrate_hz: 9000\n");
  try {
    Schema().Validate(node, "launch.yaml", "processes[0].components[1].params.");
    FAIL() << "no error";
  } catch (const ParamError& e) {
    ExpectContains(e.what(), "launch.yaml:2: key 'processes[0].components[1].params.rate_hz'");
  }
}

TEST(Params, ProgrammingErrorsAreLogicErrors) {
  const Params p = Schema().Validate(YAML::Load("backend: sim"), "<inline>");
  EXPECT_THROW(p.Get<int>("rate_hz"), std::logic_error);     // wrong type
  EXPECT_THROW(p.Get<double>("nothing"), std::logic_error);  // undeclared
  EXPECT_FALSE(p.Has("topics"));                              // optional without default
  ParamSchema s;
  s.Int("a");
  EXPECT_THROW(s.Int("a"), std::logic_error);
}
