#include "web/web_assets.hpp"

#include <string_view>
#include <system_error>

#include "web/web_assets_embedded.hpp"  // generated: kWebAssetsList (web/CMakeLists.txt)

namespace jointrig::web {

const std::vector<std::string>& web_assets() {
  static const std::vector<std::string> list = [] {
    std::vector<std::string> out;
    std::string_view rest = kWebAssetsList;
    while (!rest.empty()) {
      const auto end = rest.find('\n');
      const std::string_view line = rest.substr(0, end);
      if (!line.empty()) out.emplace_back(line);
      if (end == std::string_view::npos) break;
      rest.remove_prefix(end + 1);
    }
    return out;
  }();
  return list;
}

std::optional<std::string> missing_web_asset(const std::filesystem::path& web_dir) {
  for (const auto& rel : web_assets()) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(web_dir / rel, ec)) return rel;
  }
  return std::nullopt;
}

std::filesystem::path resolve_web_dir(const std::optional<std::filesystem::path>& given,
                                      const std::filesystem::path& exe,
                                      const std::filesystem::path& build_default) {
  if (given) return *given;
  std::error_code ec;
  auto installed = (exe.parent_path() / ".." / "share" / "jointrig" / "web").lexically_normal();
  if (!exe.empty() && std::filesystem::is_directory(installed / "static", ec)) return installed;
  return build_default;
}

}  // namespace jointrig::web
