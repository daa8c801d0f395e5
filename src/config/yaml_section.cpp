#include "config/yaml_section.hpp"

#include <cmath>
#include <sstream>

namespace backdrive::config {

namespace {
std::string describe(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}
std::string range_text(double lo, double hi) {
  std::ostringstream s;
  s << '[' << lo << ", " << hi << ']';
  return s.str();
}
}  // namespace

YamlSection::YamlSection(std::string file, YAML::Node node, std::string path)
    : file_(std::move(file)), node_(std::move(node)), path_(std::move(path)) {}

void YamlSection::fail(const std::string& key, const std::string& problem) const {
  throw ConfigError(
      file_, key.empty() ? (path_.empty() ? std::string("(document)") : path_) : element(key),
      problem);
}

YAML::Node YamlSection::raw(const std::string& key) const {
  const YAML::Node& n = node_;
  return n[key];
}

bool YamlSection::has(const std::string& key) const {
  const YAML::Node n = raw(key);
  return n.IsDefined() && !n.IsNull();
}

YamlSection YamlSection::section(const std::string& key) const {
  const YAML::Node n = raw(key);
  if (!n.IsDefined() || n.IsNull()) fail(key, "missing (expected a map)");
  if (!n.IsMap()) fail(key, "expected a map of settings");
  return YamlSection(file_, n, element(key));
}

std::optional<YamlSection> YamlSection::optional_section(const std::string& key) const {
  if (!has(key)) return std::nullopt;
  return section(key);
}

std::string YamlSection::word(const std::string& key) const {
  const YAML::Node n = raw(key);
  if (!n.IsDefined() || n.IsNull()) fail(key, "missing (expected a word)");
  if (!n.IsScalar() || n.Scalar().empty()) fail(key, "expected a word");
  return n.Scalar();
}

std::string YamlSection::word_or(const std::string& key, const std::string& fallback) const {
  return has(key) ? word(key) : fallback;
}

std::vector<std::string> YamlSection::words(const std::string& key, std::size_t n) const {
  const YAML::Node node = raw(key);
  if (!node.IsDefined() || node.IsNull()) {
    fail(key, "missing (expected a list of " + std::to_string(n) + " names)");
  }
  if (!node.IsSequence() || node.size() != n)
    fail(key, "expected a list of " + std::to_string(n) + " names");
  std::vector<std::string> out;
  for (std::size_t i = 0; i < n; ++i) {
    if (!node[i].IsScalar() || node[i].Scalar().empty()) {
      fail(key + "[" + std::to_string(i) + "]", "expected a name");
    }
    out.push_back(node[i].Scalar());
  }
  return out;
}

double YamlSection::to_number(const YAML::Node& n, const std::string& elem, double lo,
                              double hi) const {
  if (!n.IsScalar()) throw ConfigError(file_, elem, "expected a number");
  double v = 0.0;
  if (!YAML::convert<double>::decode(n, v)) {
    throw ConfigError(file_, elem, "expected a number, got '" + n.Scalar() + "'");
  }
  if (!std::isfinite(v))
    throw ConfigError(file_, elem, "expected a finite number, got '" + n.Scalar() + "'");
  if (v < lo || v > hi) {
    throw ConfigError(file_, elem,
                      describe(v) + " is outside the allowed range " + range_text(lo, hi));
  }
  return v;
}

double YamlSection::number(const std::string& key, double lo, double hi) const {
  const YAML::Node n = raw(key);
  if (!n.IsDefined() || n.IsNull())
    fail(key, "missing (expected a number in " + range_text(lo, hi) + ")");
  return to_number(n, element(key), lo, hi);
}

double YamlSection::number_or(const std::string& key, double fallback, double lo, double hi) const {
  return has(key) ? number(key, lo, hi) : fallback;
}

std::vector<double> YamlSection::numbers(const std::string& key, std::size_t n, double lo,
                                         double hi) const {
  const YAML::Node node = raw(key);
  if (!node.IsDefined() || node.IsNull()) {
    fail(key, "missing (expected " + std::to_string(n) + " numbers in " + range_text(lo, hi) + ")");
  }
  if (node.IsScalar()) return std::vector<double>(n, to_number(node, element(key), lo, hi));
  if (!node.IsSequence() || node.size() != n) {
    fail(key, "expected a list of " + std::to_string(n) + " numbers (or one number for all)");
  }
  std::vector<double> out;
  for (std::size_t i = 0; i < n; ++i) {
    out.push_back(to_number(node[i], element(key) + "[" + std::to_string(i) + "]", lo, hi));
  }
  return out;
}

std::vector<double> YamlSection::numbers_or(const std::string& key, std::vector<double> fallback,
                                            double lo, double hi) const {
  return has(key) ? numbers(key, fallback.size(), lo, hi) : fallback;
}

int YamlSection::sign_or(const std::string& key, int fallback) const {
  if (!has(key)) return fallback;
  const double v = number(key, -1.0, 1.0);
  if (v != 1.0 && v != -1.0) fail(key, "expected +1 or -1");
  return v > 0 ? 1 : -1;
}

std::vector<std::pair<double, double>> YamlSection::pairs(const YAML::Node& node,
                                                          const std::string& elem, double value_lo,
                                                          double value_hi) const {
  if (!node.IsSequence() || node.size() < 2) {
    throw ConfigError(file_, elem, "expected a list of at least 2 [position, value] pairs");
  }
  std::vector<std::pair<double, double>> out;
  for (std::size_t i = 0; i < node.size(); ++i) {
    const std::string e = elem + "[" + std::to_string(i) + "]";
    if (!node[i].IsSequence() || node[i].size() != 2)
      throw ConfigError(file_, e, "expected a [position, value] pair");
    const double p = to_number(node[i][0], e + "[0]", -1e6, 1e6);
    const double v = to_number(node[i][1], e + "[1]", value_lo, value_hi);
    if (!out.empty() && !(p > out.back().first)) {
      throw ConfigError(file_, e, "positions must increase strictly");
    }
    out.emplace_back(p, v);
  }
  return out;
}

void YamlSection::allow_only(std::initializer_list<const char*> allowed) const {
  for (const auto& kv : node_) {
    const std::string key = kv.first.Scalar();
    bool known = false;
    for (const char* a : allowed) known = known || key == a;
    if (!known) {
      std::string list;
      for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      fail(key, "unknown setting (expected one of: " + list + ")");
    }
  }
}

namespace {
[[noreturn]] void throw_syntax(const std::string& name, const YAML::Exception& e) {
  throw ConfigError(
      name,
      "line " + std::to_string(e.mark.line + 1) + ", column " + std::to_string(e.mark.column + 1),
      "YAML syntax: " + e.msg);
}
}  // namespace

YAML::Node load_yaml_document(const std::filesystem::path& file) {
  const std::string name = file.string();
  try {
    return YAML::LoadFile(name);
  } catch (const YAML::BadFile&) {
    throw ConfigError(name, "(file)", "cannot be opened");
  } catch (const YAML::Exception& e) {
    throw_syntax(name, e);
  }
}

YAML::Node parse_yaml_document(const std::string& text, const std::string& label) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw_syntax(label, e);
  }
}

YamlSection load_yaml_file(const std::filesystem::path& file) {
  const std::string name = file.string();
  YAML::Node root = load_yaml_document(file);
  if (!root.IsMap())
    throw ConfigError(name, "(document)", "expected a map of sections at the top level");
  return YamlSection(name, root, "");
}

}  // namespace backdrive::config
