#pragma once
// A file's whole content as text, for the tools (the robot file and its parts
// that backdrive-run puts into BD_CONFIG, a child process's captured output).
// An unreadable file gives an empty string: the callers report what they
// expected to find there.

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace backdrive::tools {

inline std::string read_text_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace backdrive::tools
