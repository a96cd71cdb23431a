#pragma once
// A whole file's bytes, for tests that compare outputs or inspect what was written.

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace jointrig::test {

inline std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace jointrig::test
