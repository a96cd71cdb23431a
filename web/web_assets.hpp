#pragma once
// The dashboard's files: the list the daemon needs in its web folder (static/ and the vendored
// uPlot under node_modules/), checked at start so that a folder without them is refused, naming
// the missing file, instead of serving a blank page and a dead E-STOP; and where the folder is.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace jointrig::web {

/// Every file of the dashboard, relative to the web folder ("static/index.html",
/// "static/js/app.js", ..., "node_modules/uplot/dist/uPlot.esm.js"): web/static/ as built, and
/// the vendored libraries that index.html and the modules load.
const std::vector<std::string>& web_assets();

/// The first file of web_assets() that is not a regular file under `web_dir`, or nullopt.
std::optional<std::string> missing_web_asset(const std::filesystem::path& web_dir);

/// The web folder: `given` (--web-dir) when set; else `<exe's folder>/../share/jointrig/web` when
/// it holds static/ (an installed jointrigd); else `build_default` (the source tree's web/).
std::filesystem::path resolve_web_dir(const std::optional<std::filesystem::path>& given,
                                      const std::filesystem::path& exe,
                                      const std::filesystem::path& build_default);

}  // namespace jointrig::web
