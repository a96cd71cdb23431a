#pragma once
// The acceptance certificate (issue 14): one self-contained HTML file rendered from a report's
// records (report.hpp), so that it can be rendered again from any stored report. Inline CSS and
// inline SVG plots: no network, no scripts. It shows the joint record, the recipe and its hash,
// the software version and profile, the battery's verdict and reasons, each measurement with its
// limits and verdict, each test's error, the tests' plots (TestOutput::plots), and lines to sign.
// Printable: print CSS (A4, no page break inside a plot or table row).

#include <boost/json/object.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace jointrig::acceptance {

/// The certificate of `records` (a header first; without a verdict record it says the battery did
/// not finish). Throws std::invalid_argument when the first record is not a header.
std::string certificate_html(const std::vector<boost::json::object>& records);

/// `text` with &, <, >, " and ' escaped for HTML text and attribute values.
std::string html_escape(std::string_view text);

}  // namespace jointrig::acceptance
