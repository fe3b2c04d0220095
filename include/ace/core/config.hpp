// Configuration documents: YAML files layered on the built-in defaults, single-value overrides
// from the command line, and typed, range-checked reading with errors that name the file, the
// line, the key path and what was expected.
//
// A ConfigDocument starts from a base document that defines every key (config/default.yaml,
// compiled into the binaries). Files merged on top may set any subset of those keys and no
// other; `Set("a.b.c=value")` overrides one value. Modules then read their section through a
// ConfigNode and call ExpectNoOtherKeys() so that the defaults and the parsers cannot drift.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace ace::core {

// Every configuration problem: the message is complete and meant for the user.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// An interval of allowed numbers, open or closed at each end.
struct NumberRange {
  double min;
  double max;
  bool min_open = false;
  bool max_open = false;

  static NumberRange Closed(double lo, double hi) { return {lo, hi, false, false}; }
  static NumberRange Positive(double hi) { return {0.0, hi, true, false}; }
  static NumberRange NonNegative(double hi) { return {0.0, hi, false, false}; }
  bool Contains(double x) const;
  std::string Describe() const;  // e.g. "(0, 1]"
};

class ConfigNode;

class ConfigDocument {
 public:
  // Parses YAML text; `source` names it in messages (a path, or "built-in default").
  static ConfigDocument FromText(std::string_view text, std::string source);
  // Reads and parses a file; a missing or unreadable file is a ConfigError naming it.
  static ConfigDocument FromFile(const std::filesystem::path& path);

  // Layers `overlay` on this document. Every key of the overlay must exist here with the same
  // kind (mapping or value); otherwise a ConfigError names the overlay's file, line and key.
  void Merge(const ConfigDocument& overlay);
  // Applies one "key.path=value" override; the value is parsed as YAML ("3", "[0, 0, 1]").
  void Set(std::string_view assignment);

  // The root mapping, for typed reading.
  ConfigNode Root() const;
  // The document as YAML text (after merges and overrides), e.g. to record it in a log.
  std::string Dump() const;

 private:
  friend class ConfigNode;
  struct Origin {
    std::string source;
    int line = 0;  // 1-based; 0 when the value came from the command line
  };
  ConfigDocument() = default;
  void MergeNode(YAML::Node base, const YAML::Node& overlay, const std::string& path,
                 const std::string& source);
  void RecordOrigins(const YAML::Node& node, const std::string& path, const std::string& source);
  std::string Where(const std::string& path, const YAML::Node& node) const;

  YAML::Node root_;
  std::string base_source_;
  std::map<std::string, Origin> origins_;  // key path -> where its current value came from
  // Key paths read so far; shared by the nodes handed out (reading is logically const).
  std::shared_ptr<std::set<std::string>> read_paths_ = std::make_shared<std::set<std::string>>();
};

// A mapping inside a ConfigDocument. Reading a key marks it as used.
class ConfigNode {
 public:
  ConfigNode Child(std::string_view key) const;
  double Number(std::string_view key, const NumberRange& range, std::string_view unit = {}) const;
  std::int64_t Integer(std::string_view key, std::int64_t min, std::int64_t max) const;
  // A list of integers, each in [min, max] (an empty list is allowed).
  std::vector<std::int64_t> IntegerList(std::string_view key, std::int64_t min,
                                        std::int64_t max) const;
  bool Bool(std::string_view key) const;
  std::string String(std::string_view key) const;
  // One of `choices`, e.g. {"zstd", "none"}.
  std::string Choice(std::string_view key, std::initializer_list<std::string_view> choices) const;
  std::array<double, 3> Vector3(std::string_view key, const NumberRange& range,
                                std::string_view unit = {}) const;

  // The keys of this mapping in document order, for sections keyed by name (e.g. per joint).
  std::vector<std::string> Keys() const;

  // Fails if this mapping has a key no parser read: call after reading every field.
  void ExpectNoOtherKeys() const;

  const std::string& path() const { return path_; }

 private:
  friend class ConfigDocument;
  ConfigNode(const ConfigDocument* doc, YAML::Node node, std::string path)
      : doc_(doc), node_(std::move(node)), path_(std::move(path)) {}
  YAML::Node Value(std::string_view key, std::string* full_path) const;
  [[noreturn]] void Fail(const std::string& full_path, const YAML::Node& node,
                         const std::string& expected) const;

  const ConfigDocument* doc_;
  YAML::Node node_;
  std::string path_;
};

}  // namespace ace::core
