#pragma once
// Errors outside the real-time loop: one exception type that names the file,
// the element and what was expected, so that every tool can print it and exit 2.

#include <stdexcept>
#include <string>

namespace backdrive {

class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string file, std::string element, std::string problem)
      : std::runtime_error(file + ": " + element + ": " + problem),
        file_(std::move(file)),
        element_(std::move(element)),
        problem_(std::move(problem)) {}

  const std::string& file() const noexcept { return file_; }
  const std::string& element() const noexcept { return element_; }
  const std::string& problem() const noexcept { return problem_; }

 private:
  std::string file_;
  std::string element_;
  std::string problem_;
};

/// Exit status every tool uses for bad input (config, URDF, command line).
inline constexpr int kExitBadInput = 2;

}  // namespace backdrive
