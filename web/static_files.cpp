#include "web/static_files.hpp"

#include <fstream>
#include <sstream>

#include "web/router.hpp"

namespace jointrig::web {

std::string mime_type(const std::string& filename) {
  const auto dot = filename.rfind('.');
  const std::string ext = dot == std::string::npos ? "" : filename.substr(dot + 1);
  if (ext == "html") return "text/html; charset=utf-8";
  if (ext == "js" || ext == "mjs") return "text/javascript; charset=utf-8";
  if (ext == "css") return "text/css; charset=utf-8";
  if (ext == "json") return "application/json";
  if (ext == "svg") return "image/svg+xml";
  if (ext == "png") return "image/png";
  if (ext == "ico") return "image/x-icon";
  return "application/octet-stream";
}

std::optional<StaticFile> load_static(const std::filesystem::path& root, const std::string& path) {
  namespace fs = std::filesystem;
  if (root.empty() || path.empty() || path.front() != '/') return std::nullopt;
  const auto decoded = percent_decode(path, false);
  if (!decoded) return std::nullopt;
  const std::string& p = *decoded;
  if (p.find("..") != std::string::npos || p.find('\0') != std::string::npos ||
      p.find('\\') != std::string::npos) {
    return std::nullopt;
  }
  std::error_code ec;
  const fs::path base = fs::canonical(root, ec);
  if (ec) return std::nullopt;
  fs::path file = base / p.substr(1);
  if (fs::is_directory(file, ec)) file /= "index.html";
  const fs::path real = fs::canonical(file, ec);
  if (ec || !fs::is_regular_file(real, ec)) return std::nullopt;
  // The resolved file must still be inside the root (a symlink may point elsewhere).
  const auto rel = real.lexically_relative(base);
  if (rel.empty() || *rel.begin() == "..") return std::nullopt;
  std::ifstream in(real, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  if (!in) return std::nullopt;
  return StaticFile{ss.str(), mime_type(real.filename().string())};
}

}  // namespace jointrig::web
