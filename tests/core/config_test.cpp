// Layered configuration: merging, overrides, typed reading, and error messages that name the
// file, the line, the key path and what was expected.
#include "ace/core/config.hpp"

#include <filesystem>
#include <fstream>

#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace ace::core {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

constexpr const char* kBase = R"(section:
  mass: 2.7e-3
  count: 4
  name: ball
  flag: true
  g: [0.0, 0.0, -9.81]
  cpus: [1, 3]
  inner:
    mode: zstd
)";

std::string ErrorOf(const std::function<void()>& action) {
  try {
    action();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

std::filesystem::path WriteFile(const std::string& name, const std::string& text) {
  // The process id keeps concurrent test runs (Release and sanitizer trees) apart.
  const auto path =
      std::filesystem::temp_directory_path() / (std::to_string(::getpid()) + "_" + name);
  std::ofstream(path) << text;
  return path;
}

TEST(ConfigDocument, ReadsTypedValues) {
  const ConfigDocument doc = ConfigDocument::FromText(kBase, "base.yaml");
  const ConfigNode section = doc.Root().Child("section");
  EXPECT_DOUBLE_EQ(section.Number("mass", NumberRange::Positive(1.0)), 2.7e-3);
  EXPECT_EQ(section.Integer("count", 0, 10), 4);
  EXPECT_EQ(section.String("name"), "ball");
  EXPECT_TRUE(section.Bool("flag"));
  EXPECT_EQ(section.Vector3("g", NumberRange::Closed(-10, 10))[2], -9.81);
  EXPECT_EQ(section.Child("inner").Choice("mode", {"zstd", "none"}), "zstd");
  EXPECT_EQ(section.IntegerList("cpus", 0, 7), (std::vector<std::int64_t>{1, 3}));
}

TEST(ConfigDocument, IntegerListsAreCheckedElementByElement) {
  ConfigDocument doc = ConfigDocument::FromText(kBase, "base.yaml");
  doc.Set("section.cpus=[]");
  EXPECT_TRUE(doc.Root().Child("section").IntegerList("cpus", 0, 7).empty());
  doc.Set("section.cpus=[1, 9]");
  EXPECT_THAT(
      ErrorOf([&] { doc.Root().Child("section").IntegerList("cpus", 0, 7); }),
      AllOf(HasSubstr("section.cpus"), HasSubstr("a list of integers in [0, 7]"), HasSubstr("9")));
  EXPECT_THAT(ErrorOf([&] { doc.Root().Child("section").IntegerList("name", 0, 7); }),
              HasSubstr("a list of integers"));
}

TEST(ConfigDocument, MergeOverridesOnlyTheGivenKeys) {
  ConfigDocument doc = ConfigDocument::FromText(kBase, "base.yaml");
  doc.Merge(ConfigDocument::FromText("section:\n  count: 7\n", "user.yaml"));
  const ConfigNode section = doc.Root().Child("section");
  EXPECT_EQ(section.Integer("count", 0, 10), 7);
  EXPECT_EQ(section.String("name"), "ball");
}

TEST(ConfigDocument, MergeRejectsUnknownKeyWithFileLineAndPath) {
  ConfigDocument doc = ConfigDocument::FromText(kBase, "base.yaml");
  const std::string error = ErrorOf([&] {
    doc.Merge(ConfigDocument::FromText("section:\n  count: 7\n  mas: 3\n", "user.yaml"));
  });
  EXPECT_THAT(error, AllOf(HasSubstr("user.yaml:3"), HasSubstr("section.mas"),
                           HasSubstr("unknown key"), HasSubstr("mass")));
}

TEST(ConfigDocument, MergeRejectsValueWhereSectionExpected) {
  ConfigDocument doc = ConfigDocument::FromText(kBase, "base.yaml");
  const std::string error =
      ErrorOf([&] { doc.Merge(ConfigDocument::FromText("section: 3\n", "user.yaml")); });
  EXPECT_THAT(error, AllOf(HasSubstr("user.yaml:1"), HasSubstr("section"),
                           HasSubstr("expected a mapping")));
}

TEST(ConfigDocument, WrongTypeNamesLineKeyAndExpectation) {
  ConfigDocument doc = ConfigDocument::FromText(kBase, "base.yaml");
  doc.Merge(ConfigDocument::FromText("\nsection:\n  mass: heavy\n", "user.yaml"));
  const std::string error = ErrorOf(
      [&] { doc.Root().Child("section").Number("mass", NumberRange::Positive(1.0), "kg"); });
  EXPECT_EQ(error, "user.yaml:3: section.mass: expected a number in (0, 1] kg, got \"heavy\"");
}

TEST(ConfigDocument, OutOfRangeValueIsRejected) {
  ConfigDocument doc = ConfigDocument::FromText(kBase, "base.yaml");
  doc.Merge(ConfigDocument::FromText("section:\n  count: 11\n", "user.yaml"));
  EXPECT_EQ(ErrorOf([&] { doc.Root().Child("section").Integer("count", 0, 10); }),
            "user.yaml:2: section.count: expected an integer in [0, 10], got \"11\"");
}

TEST(ConfigDocument, NonFiniteNumberIsRejected) {
  ConfigDocument doc = ConfigDocument::FromText(kBase, "base.yaml");
  doc.Set("section.mass=.nan");
  EXPECT_THAT(
      ErrorOf([&] { doc.Root().Child("section").Number("mass", NumberRange::Closed(-1e9, 1e9)); }),
      HasSubstr("--set section.mass=.nan: section.mass: expected a number"));
}

TEST(ConfigDocument, VectorOfWrongLengthIsRejected) {
  ConfigDocument doc = ConfigDocument::FromText(kBase, "base.yaml");
  doc.Merge(ConfigDocument::FromText("section:\n  g: [1, 2]\n", "user.yaml"));
  EXPECT_THAT(
      ErrorOf([&] {
        doc.Root().Child("section").Vector3("g", {-10, 10});
      }),
      AllOf(HasSubstr("user.yaml:2"), HasSubstr("section.g"), HasSubstr("a list of 3 numbers")));
}

TEST(ConfigDocument, ChoiceListsTheAllowedValues) {
  ConfigDocument doc = ConfigDocument::FromText(kBase, "base.yaml");
  doc.Set("section.inner.mode=lz4");
  EXPECT_THAT(ErrorOf([&] {
                doc.Root().Child("section").Child("inner").Choice("mode", {"zstd", "none"});
              }),
              HasSubstr("expected one of zstd none, got \"lz4\""));
}

TEST(ConfigDocument, SetOverridesOneValueAndNamesItselfInErrors) {
  ConfigDocument doc = ConfigDocument::FromText(kBase, "base.yaml");
  doc.Set("section.count=9");
  EXPECT_EQ(doc.Root().Child("section").Integer("count", 0, 10), 9);
  doc.Set("section.g=[1, 2, 3]");
  EXPECT_EQ(doc.Root().Child("section").Vector3("g", {-10, 10})[1], 2.0);
  doc.Set("section.count=nine");
  EXPECT_EQ(
      ErrorOf([&] { doc.Root().Child("section").Integer("count", 0, 10); }),
      "--set section.count=nine: section.count: expected an integer in [0, 10], got \"nine\"");
}

TEST(ConfigDocument, SetRejectsUnknownKeysSectionsAndMissingValue) {
  ConfigDocument doc = ConfigDocument::FromText(kBase, "base.yaml");
  EXPECT_THAT(ErrorOf([&] { doc.Set("section.cont=3"); }),
              AllOf(HasSubstr("--set section.cont=3"), HasSubstr("section.cont: unknown key"),
                    HasSubstr("count")));
  EXPECT_THAT(ErrorOf([&] { doc.Set("section.inner=3"); }), HasSubstr("is a section"));
  EXPECT_THAT(ErrorOf([&] { doc.Set("section.count"); }), HasSubstr("expected key.path=value"));
}

TEST(ConfigDocument, MissingFileIsNamed) {
  EXPECT_EQ(ErrorOf([] { ConfigDocument::FromFile("/nonexistent/ace.yaml"); }),
            "/nonexistent/ace.yaml: cannot open config file (no such file)");
}

TEST(ConfigDocument, DirectoryIsNotAConfigFile) {
  EXPECT_EQ(ErrorOf([] { ConfigDocument::FromFile(std::filesystem::temp_directory_path()); }),
            std::filesystem::temp_directory_path().string() +
                ": cannot open config file (not a regular file)");
}

TEST(ConfigDocument, EmptySetValueIsAnEmptyStringNotASection) {
  ConfigDocument doc = ConfigDocument::FromText(kBase, "base.yaml");
  doc.Set("section.name=");
  EXPECT_EQ(doc.Root().Child("section").String("name"), "");
  doc.Set("section.count=");
  EXPECT_EQ(ErrorOf([&] { doc.Root().Child("section").Integer("count", 0, 10); }),
            "--set section.count=: section.count: expected an integer in [0, 10], got nothing");
}

TEST(ConfigDocument, InvalidYamlNamesFileAndLine) {
  const auto path = WriteFile("ace_config_test_invalid.yaml", "section:\n  mass: [1, 2\n");
  EXPECT_THAT(ErrorOf([&] { ConfigDocument::FromFile(path); }),
              AllOf(HasSubstr(path.string() + ":"), HasSubstr("invalid YAML")));
  std::filesystem::remove(path);
}

TEST(ConfigDocument, FileValuesCarryTheirFileAndLine) {
  const auto path = WriteFile("ace_config_test_user.yaml", "# comment\nsection:\n  flag: maybe\n");
  ConfigDocument doc = ConfigDocument::FromText(kBase, "base.yaml");
  doc.Merge(ConfigDocument::FromFile(path));
  EXPECT_EQ(ErrorOf([&] { doc.Root().Child("section").Bool("flag"); }),
            path.string() + ":3: section.flag: expected true or false, got \"maybe\"");
  std::filesystem::remove(path);
}

TEST(ConfigDocument, ExpectNoOtherKeysFindsKeysNoParserRead) {
  const ConfigDocument doc = ConfigDocument::FromText(kBase, "base.yaml");
  const ConfigNode section = doc.Root().Child("section");
  section.Number("mass", NumberRange::Positive(1.0));
  EXPECT_THAT(
      ErrorOf([&] { section.ExpectNoOtherKeys(); }),
      AllOf(HasSubstr("base.yaml:3"), HasSubstr("section.count"), HasSubstr("unknown key")));
}

TEST(ConfigDocument, KeysComeInDocumentOrder) {
  const ConfigDocument doc =
      ConfigDocument::FromText("joints:\n  b: 1\n  a: 2\n  c: 3\n", "x.yaml");
  EXPECT_EQ(doc.Root().Child("joints").Keys(), (std::vector<std::string>{"b", "a", "c"}));
}

TEST(ConfigDocument, MissingKeyIsNamed) {
  const ConfigDocument doc = ConfigDocument::FromText(kBase, "base.yaml");
  EXPECT_THAT(ErrorOf([&] { doc.Root().Child("section").String("colour"); }),
              AllOf(HasSubstr("section.colour"), HasSubstr("missing key")));
}

TEST(NumberRange, DescribesOpenAndClosedEnds) {
  EXPECT_EQ(NumberRange::Positive(1.0).Describe(), "(0, 1]");
  EXPECT_EQ(NumberRange::Closed(-2.5, 3.0).Describe(), "[-2.5, 3]");
  EXPECT_FALSE(NumberRange::Positive(1.0).Contains(0.0));
  EXPECT_TRUE(NumberRange::NonNegative(1.0).Contains(0.0));
}

}  // namespace
}  // namespace ace::core
