#pragma once
// Internal to libbackdrive (src/ is a private include path): reading a yaml map with errors that name the file and the element
// ("robot.five_bar.ik_branch[1]") and say what was expected.

#include "backdrive/config/error.hpp"
#include "backdrive/types.hpp"

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <initializer_list>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace backdrive::config {

class YamlSection {
 public:
  YamlSection(std::string file, YAML::Node node, std::string path);

  const std::string& file() const noexcept { return file_; }
  const std::string& path() const noexcept { return path_; }
  std::string element(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }

  bool has(const std::string& key) const;
  YamlSection section(const std::string& key) const;  // a required map
  std::optional<YamlSection> optional_section(const std::string& key) const;

  std::string word(const std::string& key) const;
  std::string word_or(const std::string& key, const std::string& fallback) const;
  std::vector<std::string> words(const std::string& key, std::size_t n) const;

  double number(const std::string& key, double lo, double hi) const;
  double number_or(const std::string& key, double fallback, double lo, double hi) const;
  /// Exactly n numbers in [lo, hi]; a single scalar is broadcast to all n.
  std::vector<double> numbers(const std::string& key, std::size_t n, double lo, double hi) const;
  std::vector<double> numbers_or(const std::string& key, std::vector<double> fallback, double lo,
                                 double hi) const;
  /// +1 or −1.
  int sign_or(const std::string& key, int fallback) const;
  /// A list of [position, value] pairs with strictly increasing positions.
  std::vector<std::pair<double, double>> pairs(const YAML::Node& node, const std::string& element,
                                               double value_lo, double value_hi) const;

  YAML::Node raw(const std::string& key) const;
  /// Reject keys outside `allowed` (catches typos such as 'frcition').
  void allow_only(std::initializer_list<const char*> allowed) const;
  [[noreturn]] void fail(const std::string& key, const std::string& problem) const;

 private:
  double to_number(const YAML::Node& n, const std::string& element, double lo, double hi) const;
  std::string file_;
  YAML::Node node_;
  std::string path_;
};

/// Parse a yaml file whose top level is a map. ConfigError on a missing file,
/// a syntax error (with its line) or a non-map document.
/// The whole document of a yaml file; ConfigError(file, "(file)" or "line L, column C", ...)
/// when it cannot be opened or parsed. Every loader of a robots/*.yaml section starts here.
YAML::Node load_yaml_document(const std::filesystem::path& file);
/// The same for yaml text held in memory (`label` stands for the file in messages).
YAML::Node parse_yaml_document(const std::string& text, const std::string& label);
/// load_yaml_document, checked to be a map of sections.
YamlSection load_yaml_file(const std::filesystem::path& file);

template <int N>
Vector<N> to_vector(const std::vector<double>& v) {
  Vector<N> out;
  for (int i = 0; i < N; ++i) out[i] = v[static_cast<std::size_t>(i)];
  return out;
}

}  // namespace backdrive::config
