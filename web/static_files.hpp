#pragma once
// Static files of the dashboard. A request path is decoded, must not contain "..", NUL or a
// backslash, and must resolve (symlinks followed) to a file under the root; anything else is 404.

#include <filesystem>
#include <optional>
#include <string>

namespace jointrig::web {

struct StaticFile {
  std::string body;
  std::string content_type;
};

/// The file for URL path `path` under `root`, or nullopt. "/" and folders give index.html.
std::optional<StaticFile> load_static(const std::filesystem::path& root, const std::string& path);

/// MIME type from a file name's extension.
std::string mime_type(const std::string& filename);

}  // namespace jointrig::web
