#pragma once
// Strict reading of YAML maps for the cell configuration. Every key a section reads is
// recorded; finish() rejects the keys nobody read, naming the key, its line and the keys that
// are allowed there. Errors are thrown as ConfigError while starting up and converted to
// pv::Error (Errc::kConfig) at the loader's boundary.

#include <filesystem>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace pv {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class MapReader {
 public:
  // `where` is the dotted path of this map ("cameras.left"), `file` the config file name for
  // messages. Throws if `node` is not a map.
  MapReader(YAML::Node node, std::string where, std::string file);

  bool has(const std::string& key) const;
  // Declares an optional key that was not read because it is absent, so that messages
  // about unknown keys list it among the allowed ones.
  void allow(const std::string& key) const { read_.insert(key); }

  // Typed access. Numbers are range-checked; strings may be restricted to a set of choices.
  std::string string(const std::string& key) const;
  std::string string(const std::string& key, const std::string& def) const;
  std::string choice(const std::string& key, const std::vector<std::string>& allowed,
                     const std::string& def) const;
  double number(const std::string& key, double def, double min, double max) const;
  double number(const std::string& key, double min, double max) const;  // required
  int integer(const std::string& key, int def, int min, int max) const;
  int integer(const std::string& key, int min, int max) const;  // required
  bool boolean(const std::string& key, bool def) const;
  std::vector<double> numbers(const std::string& key, size_t count, double min, double max) const;
  std::vector<std::string> strings(const std::string& key) const;  // empty when absent
  // Path relative to the directory of the config file.
  std::filesystem::path path(const std::string& key) const;
  std::optional<std::filesystem::path> optionalPath(const std::string& key) const;

  // Sub-map and list of sub-maps (absent -> empty list / empty map reader).
  MapReader map(const std::string& key) const;
  std::vector<MapReader> maps(const std::string& key) const;

  // Throws for any key of this map that was not read.
  void finish() const;

  [[noreturn]] void error(const std::string& key, const std::string& what) const;
  const std::string& where() const { return where_; }
  const std::string& file() const { return file_; }
  std::filesystem::path baseDir() const;
  int line() const;  // 1-based line of this map

 private:
  YAML::Node get(const std::string& key) const;  // marks the key as read
  std::string keyPath(const std::string& key) const;

  YAML::Node node_;
  std::string where_;
  std::string file_;
  mutable std::set<std::string> read_;
};

}  // namespace pv
