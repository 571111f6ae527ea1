#include "config/yaml_reader.h"

#include <cmath>
#include <sstream>

namespace pv {
namespace {

std::string lineOf(const YAML::Node& n) {
  const YAML::Mark m = n.Mark();
  if (m.line < 0) return "";
  return ", line " + std::to_string(m.line + 1);
}

std::string formatNumber(double v) {
  std::ostringstream ss;
  ss << v;
  return ss.str();
}

}  // namespace

MapReader::MapReader(YAML::Node node, std::string where, std::string file)
    : node_(std::move(node)), where_(std::move(where)), file_(std::move(file)) {
  if (node_ && !node_.IsNull() && !node_.IsMap())
    throw ConfigError(file_ + lineOf(node_) + ": '" + (where_.empty() ? "<top>" : where_) +
                      "' must be a map of keys");
}

std::string MapReader::keyPath(const std::string& key) const {
  return where_.empty() ? key : where_ + "." + key;
}

int MapReader::line() const { return node_ ? node_.Mark().line + 1 : 0; }

std::filesystem::path MapReader::baseDir() const {
  std::filesystem::path p(file_);
  return p.has_parent_path() ? p.parent_path() : std::filesystem::path(".");
}

void MapReader::error(const std::string& key, const std::string& what) const {
  YAML::Node n = (node_ && node_.IsMap()) ? node_[key] : YAML::Node();
  std::string line = (n && n.IsDefined()) ? lineOf(n) : lineOf(node_);
  throw ConfigError(file_ + line + ": '" + keyPath(key) + "' " + what);
}

bool MapReader::has(const std::string& key) const {
  if (!node_ || !node_.IsMap()) return false;
  const YAML::Node n = node_[key];
  return n.IsDefined() && !n.IsNull();
}

YAML::Node MapReader::get(const std::string& key) const {
  read_.insert(key);
  if (!node_ || !node_.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
  return node_[key];
}

std::string MapReader::string(const std::string& key) const {
  if (!has(key)) error(key, "is required");
  YAML::Node n = get(key);
  if (!n.IsScalar()) error(key, "must be a string");
  return n.Scalar();
}

std::string MapReader::string(const std::string& key, const std::string& def) const {
  if (!has(key)) {
    read_.insert(key);
    return def;
  }
  return string(key);
}

std::string MapReader::choice(const std::string& key, const std::vector<std::string>& allowed,
                              const std::string& def) const {
  const std::string v = string(key, def);
  for (const auto& a : allowed)
    if (a == v) return v;
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
  error(key, "is '" + v + "'; allowed: " + list);
}

double MapReader::number(const std::string& key, double min, double max) const {
  if (!has(key)) error(key, "is required");
  YAML::Node n = get(key);
  double v = 0;
  try {
    if (!n.IsScalar()) throw YAML::Exception(n.Mark(), "not a scalar");
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    error(key, "must be a number");
  }
  if (!std::isfinite(v) || v < min || v > max)
    error(key, "is " + formatNumber(v) + "; allowed: " + formatNumber(min) + " to " + formatNumber(max));
  return v;
}

double MapReader::number(const std::string& key, double def, double min, double max) const {
  if (!has(key)) {
    read_.insert(key);
    return def;
  }
  return number(key, min, max);
}

int MapReader::integer(const std::string& key, int min, int max) const {
  if (!has(key)) error(key, "is required");
  YAML::Node n = get(key);
  long long v = 0;
  try {
    if (!n.IsScalar()) throw YAML::Exception(n.Mark(), "not a scalar");
    v = n.as<long long>();
  } catch (const YAML::Exception&) {
    error(key, "must be a whole number");
  }
  if (v < min || v > max)
    error(key, "is " + std::to_string(v) + "; allowed: " + std::to_string(min) + " to " + std::to_string(max));
  return static_cast<int>(v);
}

int MapReader::integer(const std::string& key, int def, int min, int max) const {
  if (!has(key)) {
    read_.insert(key);
    return def;
  }
  return integer(key, min, max);
}

bool MapReader::boolean(const std::string& key, bool def) const {
  if (!has(key)) {
    read_.insert(key);
    return def;
  }
  YAML::Node n = get(key);
  try {
    if (!n.IsScalar()) throw YAML::Exception(n.Mark(), "not a scalar");
    return n.as<bool>();
  } catch (const YAML::Exception&) {
    error(key, "must be true or false");
  }
}

std::vector<double> MapReader::numbers(const std::string& key, size_t count, double min, double max) const {
  if (!has(key)) error(key, "is required");
  YAML::Node n = get(key);
  if (!n.IsSequence() || (count != 0 && n.size() != count))
    error(key, count ? "must be a list of " + std::to_string(count) + " numbers" : "must be a list of numbers");
  std::vector<double> out;
  for (const auto& item : n) {
    double v = 0;
    try {
      v = item.as<double>();
    } catch (const YAML::Exception&) {
      error(key, "must hold numbers only");
    }
    if (!std::isfinite(v) || v < min || v > max)
      error(key, "holds " + formatNumber(v) + "; allowed: " + formatNumber(min) + " to " + formatNumber(max));
    out.push_back(v);
  }
  return out;
}

std::vector<std::string> MapReader::strings(const std::string& key) const {
  std::vector<std::string> out;
  if (!has(key)) {
    read_.insert(key);
    return out;
  }
  YAML::Node n = get(key);
  if (n.IsScalar()) return {n.Scalar()};
  if (!n.IsSequence()) error(key, "must be a list of strings");
  for (const auto& item : n) {
    if (!item.IsScalar()) error(key, "must hold strings only");
    out.push_back(item.Scalar());
  }
  return out;
}

std::filesystem::path MapReader::path(const std::string& key) const {
  std::filesystem::path p(string(key));
  return p.is_absolute() ? p : baseDir() / p;
}

std::optional<std::filesystem::path> MapReader::optionalPath(const std::string& key) const {
  if (!has(key)) {
    read_.insert(key);
    return std::nullopt;
  }
  return path(key);
}

MapReader MapReader::map(const std::string& key) const {
  YAML::Node n = get(key);
  if (n.IsDefined() && !n.IsNull() && !n.IsMap()) error(key, "must be a map of keys");
  return MapReader(n.IsDefined() ? n : YAML::Node(), keyPath(key), file_);
}

std::vector<MapReader> MapReader::maps(const std::string& key) const {
  std::vector<MapReader> out;
  YAML::Node n = get(key);
  if (!n.IsDefined() || n.IsNull()) return out;
  if (!n.IsSequence()) error(key, "must be a list of maps");
  for (size_t i = 0; i < n.size(); ++i) {
    if (!n[i].IsMap()) error(key, "item " + std::to_string(i) + " must be a map of keys");
    out.emplace_back(n[i], keyPath(key) + "[" + std::to_string(i) + "]", file_);
  }
  return out;
}

void MapReader::finish() const {
  if (!node_ || !node_.IsMap()) return;
  for (const auto& kv : node_) {
    const std::string k = kv.first.as<std::string>();
    if (read_.count(k)) continue;
    std::string allowed;
    for (const auto& a : read_) allowed += (allowed.empty() ? "" : ", ") + a;
    throw ConfigError(file_ + lineOf(kv.first) + ": unknown key '" + keyPath(k) + "'; allowed here: " +
                      (allowed.empty() ? "(none)" : allowed));
  }
}

}  // namespace pv
