// Implementation of layered YAML configuration; see include/ace/core/config.hpp.
#include "ace/core/config.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

namespace ace::core {
namespace {

std::string JoinPath(const std::string& parent, std::string_view key) {
  return parent.empty() ? std::string(key) : parent + "." + std::string(key);
}

std::string KindName(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Map:
      return "a mapping";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Null:
      return "nothing";
    case YAML::NodeType::Scalar:
      return "\"" + node.Scalar() + "\"";
    default:
      return "an undefined value";
  }
}

std::string FormatNumber(double x) {
  std::ostringstream out;
  out.precision(12);
  out << x;
  return out.str();
}

YAML::Node ParseYaml(std::string_view text, const std::string& source) {
  try {
    return YAML::Load(std::string(text));
  } catch (const YAML::Exception& e) {
    throw ConfigError(source + ":" + std::to_string(e.mark.line + 1) + ":" +
                      std::to_string(e.mark.column + 1) + ": invalid YAML: " + e.msg);
  }
}

// "expected" text with the unit, if any, appended.
std::string WithUnit(std::string text, std::string_view unit) {
  if (!unit.empty()) {
    text += ' ';
    text += unit;
  }
  return text;
}

std::vector<std::string> KeyList(const YAML::Node& map) {
  std::vector<std::string> keys;
  for (const auto& entry : map)
    keys.push_back(entry.first.Scalar());
  return keys;
}

std::string KeysOf(const YAML::Node& map) {
  std::string text;
  for (const std::string& key : KeyList(map)) {
    if (!text.empty()) text += ", ";
    text += key;
  }
  return text;
}

}  // namespace

bool NumberRange::Contains(double x) const {
  if (!std::isfinite(x)) return false;
  const bool above_min = min_open ? x > min : x >= min;
  const bool below_max = max_open ? x < max : x <= max;
  return above_min && below_max;
}

std::string NumberRange::Describe() const {
  return std::string(min_open ? "(" : "[") + FormatNumber(min) + ", " + FormatNumber(max) +
         (max_open ? ")" : "]");
}

ConfigDocument ConfigDocument::FromText(std::string_view text, std::string source) {
  ConfigDocument doc;
  doc.root_ = ParseYaml(text, source);
  if (doc.root_.IsNull()) doc.root_ = YAML::Node(YAML::NodeType::Map);  // an empty file
  if (!doc.root_.IsMap()) {
    throw ConfigError(source + ": expected a mapping of sections at the top level, got " +
                      KindName(doc.root_));
  }
  doc.base_source_ = source;
  doc.RecordOrigins(doc.root_, "", source);
  return doc;
}

ConfigDocument ConfigDocument::FromFile(const std::filesystem::path& path) {
  std::error_code error;
  if (!std::filesystem::exists(path, error)) {
    throw ConfigError(path.string() + ": cannot open config file (no such file)");
  }
  if (!std::filesystem::is_regular_file(path, error)) {
    throw ConfigError(path.string() + ": cannot open config file (not a regular file)");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path.string() + ": cannot open config file (not readable)");
  std::stringstream text;
  text << in.rdbuf();
  return FromText(text.str(), path.string());
}

void ConfigDocument::RecordOrigins(const YAML::Node& node, const std::string& path,
                                   const std::string& source) {
  if (!path.empty()) origins_[path] = {source, node.Mark().line + 1};
  if (node.IsMap()) {
    for (const auto& entry : node) {
      RecordOrigins(entry.second, JoinPath(path, entry.first.Scalar()), source);
    }
  }
}

void ConfigDocument::Merge(const ConfigDocument& overlay) {
  MergeNode(root_, overlay.root_, "", overlay.base_source_);
}

void ConfigDocument::MergeNode(YAML::Node base, const YAML::Node& overlay, const std::string& path,
                               const std::string& source) {
  if (!overlay.IsMap()) {
    throw ConfigError(source + ":" + std::to_string(overlay.Mark().line + 1) + ": " +
                      (path.empty() ? std::string("top level") : path) +
                      ": expected a mapping, got " + KindName(overlay));
  }
  for (const auto& entry : overlay) {
    const std::string key = entry.first.Scalar();
    const std::string key_path = JoinPath(path, key);
    const std::string where = source + ":" + std::to_string(entry.first.Mark().line + 1);
    YAML::Node target = base[key];
    if (!base.IsMap() || !target.IsDefined()) {
      throw ConfigError(where + ": " + key_path +
                        ": unknown key (expected one of: " + KeysOf(base) + ")");
    }
    if (target.IsMap()) {
      MergeNode(target, entry.second, key_path, source);
    } else {
      if (entry.second.IsMap()) {
        throw ConfigError(where + ": " + key_path + ": expected a value, got a mapping");
      }
      base[key] = YAML::Clone(entry.second);
      RecordOrigins(entry.second, key_path, source);
    }
  }
}

void ConfigDocument::Set(std::string_view assignment) {
  const std::string source = "--set " + std::string(assignment);
  const auto eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0) {
    throw ConfigError(source + ": expected key.path=value");
  }
  const std::string key_path(assignment.substr(0, eq));
  const YAML::Node value = ParseYaml(assignment.substr(eq + 1), source);
  YAML::Node node = root_;
  std::string walked;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = key_path.find('.', start);
    const std::string key = key_path.substr(start, dot == std::string::npos ? dot : dot - start);
    walked = JoinPath(walked, key);
    if (!node.IsMap() || !node[key].IsDefined()) {
      throw ConfigError(source + ": " + walked + ": unknown key (expected one of: " +
                        (node.IsMap() ? KeysOf(node) : std::string("no keys below ")) + ")");
    }
    if (dot == std::string::npos) {
      if (node[key].IsMap()) {
        throw ConfigError(source + ": " + key_path + ": is a section; set one of its keys (" +
                          KeysOf(node[key]) + ")");
      }
      node[key] = YAML::Clone(value);
      origins_[key_path] = {source, 0};
      return;
    }
    node.reset(node[key]);
    start = dot + 1;
  }
}

ConfigNode ConfigDocument::Root() const {
  return ConfigNode(this, root_, "");
}

std::string ConfigDocument::Dump() const {
  YAML::Emitter out;
  out << root_;
  return out.c_str();
}

std::string ConfigDocument::Where(const std::string& path, const YAML::Node& node) const {
  const auto it = origins_.find(path);
  if (it == origins_.end()) {
    return base_source_ + ":" + std::to_string(node.Mark().line + 1);
  }
  if (it->second.line == 0) return it->second.source;
  return it->second.source + ":" + std::to_string(it->second.line);
}

YAML::Node ConfigNode::Value(std::string_view key, std::string* full_path) const {
  *full_path = JoinPath(path_, key);
  const YAML::Node value = node_[std::string(key)];
  if (!value.IsDefined()) {
    throw ConfigError(doc_->Where(path_, node_) + ": " + *full_path + ": missing key");
  }
  doc_->read_paths_->insert(*full_path);
  return value;
}

void ConfigNode::Fail(const std::string& full_path, const YAML::Node& node,
                      const std::string& expected) const {
  throw ConfigError(doc_->Where(full_path, node) + ": " + full_path + ": expected " + expected +
                    ", got " + KindName(node));
}

ConfigNode ConfigNode::Child(std::string_view key) const {
  std::string full_path;
  const YAML::Node value = Value(key, &full_path);
  if (!value.IsMap()) Fail(full_path, value, "a mapping");
  return ConfigNode(doc_, value, full_path);
}

double ConfigNode::Number(std::string_view key, const NumberRange& range,
                          std::string_view unit) const {
  std::string full_path;
  const YAML::Node value = Value(key, &full_path);
  const std::string expected = WithUnit("a number in " + range.Describe(), unit);
  double x = 0.0;
  if (!value.IsScalar() || !YAML::convert<double>::decode(value, x) || !range.Contains(x)) {
    Fail(full_path, value, expected);
  }
  return x;
}

std::int64_t ConfigNode::Integer(std::string_view key, std::int64_t min, std::int64_t max) const {
  std::string full_path;
  const YAML::Node value = Value(key, &full_path);
  std::int64_t x = 0;
  if (!value.IsScalar() || !YAML::convert<std::int64_t>::decode(value, x) || x < min || x > max) {
    Fail(full_path, value,
         "an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
  }
  return x;
}

std::vector<std::int64_t> ConfigNode::IntegerList(std::string_view key, std::int64_t min,
                                                  std::int64_t max) const {
  std::string full_path;
  const YAML::Node value = Value(key, &full_path);
  const std::string expected =
      "a list of integers in [" + std::to_string(min) + ", " + std::to_string(max) + "]";
  if (!value.IsSequence()) Fail(full_path, value, expected);
  std::vector<std::int64_t> out;
  for (std::size_t i = 0; i < value.size(); ++i) {
    std::int64_t x = 0;
    if (!value[i].IsScalar() || !YAML::convert<std::int64_t>::decode(value[i], x) || x < min ||
        x > max) {
      Fail(full_path, value[i], expected);
    }
    out.push_back(x);
  }
  return out;
}

bool ConfigNode::Bool(std::string_view key) const {
  std::string full_path;
  const YAML::Node value = Value(key, &full_path);
  bool x = false;
  if (!value.IsScalar() || !YAML::convert<bool>::decode(value, x)) {
    Fail(full_path, value, "true or false");
  }
  return x;
}

std::string ConfigNode::String(std::string_view key) const {
  std::string full_path;
  const YAML::Node value = Value(key, &full_path);
  if (value.IsNull()) return {};  // `key:` with nothing after it, or `--set key=`
  if (!value.IsScalar()) Fail(full_path, value, "a string");
  return value.Scalar();
}

std::string ConfigNode::Choice(std::string_view key,
                               std::initializer_list<std::string_view> choices) const {
  std::string full_path;
  const YAML::Node value = Value(key, &full_path);
  std::string expected = "one of";
  for (std::string_view choice : choices) {
    if (value.IsScalar() && value.Scalar() == choice) return value.Scalar();
    expected += ' ';
    expected += choice;
  }
  Fail(full_path, value, expected);
}

std::array<double, 3> ConfigNode::Vector3(std::string_view key, const NumberRange& range,
                                          std::string_view unit) const {
  std::string full_path;
  const YAML::Node value = Value(key, &full_path);
  const std::string expected = WithUnit("a list of 3 numbers in " + range.Describe(), unit);
  std::array<double, 3> x{};
  if (!value.IsSequence() || value.size() != 3) Fail(full_path, value, expected);
  for (std::size_t i = 0; i < 3; ++i) {
    if (!value[i].IsScalar() || !YAML::convert<double>::decode(value[i], x[i]) ||
        !range.Contains(x[i])) {
      Fail(full_path, value[i], expected);
    }
  }
  return x;
}

std::vector<std::string> ConfigNode::Keys() const {
  return KeyList(node_);
}

void ConfigNode::ExpectNoOtherKeys() const {
  for (const auto& entry : node_) {
    const std::string full_path = JoinPath(path_, entry.first.Scalar());
    if (!doc_->read_paths_->contains(full_path)) {
      throw ConfigError(doc_->Where(full_path, entry.second) + ": " + full_path +
                        ": unknown key (no parser reads it)");
    }
  }
}

}  // namespace ace::core
