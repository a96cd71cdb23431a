#include "daemon/acceptance/certificate.hpp"

#include <algorithm>
#include <array>
#include <boost/json.hpp>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace jointrig::acceptance {

namespace json = boost::json;

namespace {

std::string str(const json::value& v) {
  if (v.is_string()) return std::string(v.as_string());
  if (v.is_null()) return "";
  if (v.is_number()) {
    std::array<char, 48> buf{};
    std::snprintf(buf.data(), buf.size(), "%.6g", v.to_number<double>());
    return buf.data();
  }
  if (v.is_bool()) return v.as_bool() ? "yes" : "no";
  return json::serialize(v);
}

std::string member(const json::object& o, std::string_view key) {
  const auto* v = o.if_contains(key);
  return v == nullptr ? "" : str(*v);
}

std::string num(double v) {
  std::array<char, 32> buf{};
  std::snprintf(buf.data(), buf.size(), "%.5g", v);
  return buf.data();
}

std::string coord(double v) {
  std::array<char, 32> buf{};
  std::snprintf(buf.data(), buf.size(), "%.1f", v);
  return buf.data();
}

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

constexpr std::string_view kCss = R"(
body{font-family:"DejaVu Sans",Helvetica,Arial,sans-serif;color:#111;margin:24px auto;max-width:980px;font-size:13px}
h1{font-size:22px;margin:0 0 4px} h2{font-size:16px;margin:22px 0 8px;border-bottom:1px solid #999}
table{border-collapse:collapse;width:100%} th,td{border:1px solid #bbb;padding:3px 6px;text-align:left;vertical-align:top}
th{background:#eee} td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
table.kv td:first-child{width:30%;font-weight:bold;background:#f6f6f6}
.hash{font-family:"DejaVu Sans Mono",monospace;font-size:12px;word-break:break-all}
.verdict{display:inline-block;padding:6px 14px;font-size:20px;font-weight:bold;border:2px solid}
.v-pass{color:#0a6b0a;border-color:#0a6b0a;background:#e8f6e8} .v-marginal{color:#8a5a00;border-color:#8a5a00;background:#fff4dc}
.v-fail,.v-error,.v-incomplete{color:#a00;border-color:#a00;background:#fde8e8}
span.s-pass{color:#0a6b0a;font-weight:bold} span.s-marginal{color:#8a5a00;font-weight:bold} span.s-fail{color:#a00;font-weight:bold}
figure{margin:10px 0;page-break-inside:avoid;break-inside:avoid} figcaption{font-weight:bold;margin-bottom:2px}
svg text{font-family:"DejaVu Sans",Helvetica,Arial,sans-serif;font-size:11px}
.sign{display:flex;gap:40px;margin-top:30px} .sign div{flex:1;border-top:1px solid #000;padding-top:4px}
ul.reasons{margin:6px 0}
@page{size:A4;margin:14mm}
@media print{body{margin:0;max-width:none;font-size:11px} h2{page-break-after:avoid} tr{page-break-inside:avoid}}
)";

constexpr std::array<const char*, 6> kColors = {"#1f5fbf", "#c0392b", "#2e8b57",
                                                "#8e44ad", "#d68910", "#555555"};

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  [[nodiscard]] bool ok() const { return lo <= hi; }
};

// 1-2-5 ticks covering [lo, hi].
std::vector<double> ticks(double lo, double hi) {
  const double span = hi - lo;
  const double raw = span / 5.0;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (const double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * mag;
    if (span / step <= 6.0) break;
  }
  std::vector<double> t;
  for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step) {
    t.push_back(std::abs(v) < 1e-12 * step ? 0.0 : v);
  }
  return t;
}

std::string svg_plot(const json::object& plot) {
  constexpr double kW = 900;
  constexpr double kH = 320;
  constexpr double kL = 70;
  constexpr double kR = 16;
  constexpr double kT = 12;
  constexpr double kB = 44;
  const json::array& series = plot.at("series").as_array();
  Range xr;
  Range yr;
  bool x_positive = true;
  for (const auto& s : series) {
    const auto& x = s.at("x").as_array();
    const auto& y = s.at("y").as_array();
    for (std::size_t i = 0; i < std::min(x.size(), y.size()); ++i) {
      if (!x[i].is_number() || !y[i].is_number()) continue;
      const double xv = x[i].to_number<double>();
      xr.add(xv);
      yr.add(y[i].to_number<double>());
      x_positive = x_positive && xv > 0.0;
    }
  }
  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 " << kW << " " << kH
    << "\" width=\"100%\" role=\"img\" aria-label=\"" << html_escape(member(plot, "title"))
    << "\">";
  if (!xr.ok()) {
    o << "<text x=\"" << kW / 2 << "\" y=\"" << kH / 2
      << "\" text-anchor=\"middle\">no data</text></svg>";
    return o.str();
  }
  // A frequency axis spanning more than two decades is drawn logarithmic.
  const bool logx = x_positive && xr.hi / xr.lo > 100.0;
  const auto fx = [&](double v) { return logx ? std::log10(v) : v; };
  double x0 = fx(xr.lo);
  double x1 = fx(xr.hi);
  double y0 = yr.lo;
  double y1 = yr.hi;
  if (x1 - x0 <= 0.0) {
    x0 -= 0.5;
    x1 += 0.5;
  }
  if (y1 - y0 <= 0.0) {
    const double pad = std::abs(y0) > 0.0 ? 0.1 * std::abs(y0) : 0.5;
    y0 -= pad;
    y1 += pad;
  } else {
    const double pad = 0.05 * (y1 - y0);
    y0 -= pad;
    y1 += pad;
  }
  const auto px = [&](double v) { return kL + (fx(v) - x0) / (x1 - x0) * (kW - kL - kR); };
  const auto py = [&](double v) { return kT + (y1 - v) / (y1 - y0) * (kH - kT - kB); };
  o << "<rect x=\"" << kL << "\" y=\"" << kT << "\" width=\"" << kW - kL - kR << "\" height=\""
    << kH - kT - kB << "\" fill=\"#fff\" stroke=\"#333\"/>";
  // Grid and tick labels.
  for (const double t : ticks(y0, y1)) {
    const double y = py(t);
    o << "<line x1=\"" << kL << "\" x2=\"" << kW - kR << "\" y1=\"" << coord(y) << "\" y2=\""
      << coord(y) << "\" stroke=\"#ddd\"/><text x=\"" << kL - 4 << "\" y=\"" << coord(y + 4)
      << "\" text-anchor=\"end\">" << num(t) << "</text>";
  }
  std::vector<double> xt;
  if (logx) {
    for (double d = std::floor(x0); d <= std::ceil(x1); d += 1.0) {
      if (d >= x0 - 1e-9 && d <= x1 + 1e-9) xt.push_back(std::pow(10.0, d));
    }
  } else {
    xt = ticks(x0, x1);
  }
  for (const double t : xt) {
    const double x = px(t);
    o << "<line y1=\"" << kT << "\" y2=\"" << kH - kB << "\" x1=\"" << coord(x) << "\" x2=\""
      << coord(x) << "\" stroke=\"#ddd\"/><text x=\"" << coord(x) << "\" y=\"" << kH - kB + 15
      << "\" text-anchor=\"middle\">" << num(t) << "</text>";
  }
  o << "<text x=\"" << (kL + kW - kR) / 2 << "\" y=\"" << kH - 8 << "\" text-anchor=\"middle\">"
    << html_escape(member(plot, "x_label")) << (logx ? " (log)" : "") << "</text>";
  o << "<text transform=\"translate(14," << (kT + kH - kB) / 2
    << ") rotate(-90)\" text-anchor=\"middle\">" << html_escape(member(plot, "y_label"))
    << "</text>";
  // The series: polylines broken at missing points; a legend at the top right, on a white box
  // drawn after the lines so that it stays readable.
  std::ostringstream legend;
  legend << "<rect x=\"" << kW - kR - 156 << "\" y=\"" << kT + 2 << "\" width=\"152\" height=\""
         << 14 * static_cast<double>(series.size()) + 6
         << "\" fill=\"#fff\" fill-opacity=\"0.85\" stroke=\"#ccc\"/>";
  std::size_t k = 0;
  for (const auto& s : series) {
    const char* color = kColors.at(k % kColors.size());
    const auto& x = s.at("x").as_array();
    const auto& y = s.at("y").as_array();
    std::string points;
    const auto flush = [&] {
      if (!points.empty()) {
        o << "<polyline fill=\"none\" stroke=\"" << color << "\" stroke-width=\"1.5\" points=\""
          << points << "\"/>";
      }
      points.clear();
    };
    for (std::size_t i = 0; i < std::min(x.size(), y.size()); ++i) {
      if (!x[i].is_number() || !y[i].is_number()) {
        flush();
        continue;
      }
      points +=
          coord(px(x[i].to_number<double>())) + "," + coord(py(y[i].to_number<double>())) + " ";
    }
    flush();
    const double ly = kT + 14 + 14 * static_cast<double>(k);
    legend << "<line x1=\"" << kW - kR - 150 << "\" x2=\"" << kW - kR - 130 << "\" y1=\"" << ly - 4
           << "\" y2=\"" << ly - 4 << "\" stroke=\"" << color << "\" stroke-width=\"2\"/><text x=\""
           << kW - kR - 126 << "\" y=\"" << ly << "\">"
           << html_escape(member(s.as_object(), "name")) << "</text>";
    ++k;
  }
  o << legend.str() << "</svg>";
  return o.str();
}

void kv_row(std::ostringstream& o, const std::string& key, const std::string& value,
            bool mono = false) {
  o << "<tr><td>" << html_escape(key) << "</td><td" << (mono ? " class=\"hash\"" : "") << ">"
    << html_escape(value) << "</td></tr>";
}

}  // namespace

std::string html_escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string certificate_html(const std::vector<json::object>& records) {
  if (records.empty() || member(records.front(), "record") != "header") {
    throw std::invalid_argument("certificate: the report does not start with its header");
  }
  const json::object& h = records.front();
  const json::object* verdict = nullptr;
  if (member(records.back(), "record") == "verdict") verdict = &records.back();
  const std::string v = verdict != nullptr ? member(*verdict, "verdict") : "incomplete";
  const std::string serial = member(h, "serial");

  std::ostringstream o;
  o << "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>Acceptance "
       "certificate: joint "
    << html_escape(serial) << "</title><style>" << kCss << "</style></head><body>";
  o << "<h1>Acceptance certificate: joint " << html_escape(serial) << "</h1>";
  o << "<p><span class=\"verdict v-" << html_escape(v) << "\" id=\"verdict\">" << upper(v)
    << "</span></p>";
  if (verdict == nullptr) {
    o << "<p>The battery did not finish: this report holds only what was completed.</p>";
  } else if (!verdict->at("reasons").as_array().empty()) {
    o << "<ul class=\"reasons\">";
    for (const auto& r : verdict->at("reasons").as_array()) {
      o << "<li>" << html_escape(str(r)) << "</li>";
    }
    o << "</ul>";
  }

  o << "<h2>Joint</h2><table class=\"kv\" id=\"joint\">";
  for (const auto& [k, val] : h.at("joint").as_object()) {
    kv_row(o, std::string(k), val.is_object() ? json::serialize(val) : str(val));
  }
  o << "</table>";

  const json::object& rc = h.at("recipe").as_object();
  o << "<h2>Recipe and software</h2><table class=\"kv\" id=\"recipe\">";
  kv_row(o, "recipe", member(rc, "name") + " version " + member(rc, "version"));
  kv_row(o, "variant", member(rc, "variant"));
  kv_row(o, "controller judged", member(rc, "controller"));
  kv_row(o, "recipe SHA-256", member(rc, "sha256"), true);
  kv_row(o, "recipe file", member(rc, "source"));
  kv_row(o, "software version", member(h, "software_version"));
  kv_row(o, "rig profile",
         member(h.at("profile").as_object(), "name") + " (" +
             member(h.at("profile").as_object(), "source") + ")");
  kv_row(o, "started", member(h, "started_at"));
  if (verdict != nullptr) {
    kv_row(o, "finished", member(*verdict, "finished_at"));
    kv_row(o, "wall time [s]", member(*verdict, "wall_time_s"));
    kv_row(o, "simulated / rig time [s]", member(*verdict, "sim_time_s"));
  }
  o << "</table>";

  o << "<h2>Measurements</h2><table id=\"measurements\"><tr><th>test</th><th>measurement</th>"
       "<th>value</th><th>low</th><th>high</th><th>marginal band</th><th>unit</th>"
       "<th>verdict</th><th>reason</th></tr>";
  for (const auto& r : records) {
    if (member(r, "record") != "measurement") continue;
    const std::string s = member(r, "verdict");
    const std::string value = member(r, "value");
    o << "<tr><td>" << html_escape(member(r, "test")) << "</td><td>"
      << html_escape(member(r, "name")) << "</td><td class=\"num\">"
      << (value.empty() ? "&mdash;" : html_escape(value)) << "</td><td class=\"num\">"
      << html_escape(member(r, "low")) << "</td><td class=\"num\">"
      << html_escape(member(r, "high")) << "</td><td class=\"num\">"
      << html_escape(member(r, "marginal")) << "</td><td>" << html_escape(member(r, "unit"))
      << "</td><td><span class=\"s-" << html_escape(s) << "\">" << upper(s) << "</span></td><td>"
      << html_escape(member(r, "reason"));
    const std::string detail = member(r, "detail");
    if (!detail.empty()) o << "<br><small>" << html_escape(detail) << "</small>";
    o << "</td></tr>";
  }
  o << "</table>";

  bool errors = false;
  for (const auto& r : records) {
    if (member(r, "record") != "test_error") continue;
    if (!errors)
      o << "<h2>Tests that could not run</h2><table id=\"errors\"><tr><th>test</th>"
           "<th>reason</th><th>trip</th></tr>";
    errors = true;
    const auto& trip = r.at("trip");
    o << "<tr><td>" << html_escape(member(r, "test")) << "</td><td>"
      << html_escape(member(r, "reason")) << (r.at("aborted").as_bool() ? " (aborted)" : "")
      << "</td><td>"
      << (trip.is_object() ? html_escape(member(trip.as_object(), "reason") + " at tick " +
                                         member(trip.as_object(), "tick"))
                           : std::string("&mdash;"))
      << "</td></tr>";
  }
  if (errors) o << "</table>";

  bool plots = false;
  for (const auto& r : records) {
    if (member(r, "record") != "test" || !r.contains("plots")) continue;
    for (const auto& p : r.at("plots").as_array()) {
      if (!plots) o << "<h2>Plots</h2>";
      plots = true;
      const json::object& po = p.as_object();
      o << "<figure class=\"plot\" id=\"plot-" << html_escape(member(po, "id")) << "\"><figcaption>"
        << html_escape(member(po, "title")) << " <small>(" << html_escape(member(r, "test"))
        << ")</small></figcaption>" << svg_plot(po) << "</figure>";
    }
  }

  o << "<div class=\"sign\"><div>Tested by (name, date, signature)</div><div>Approved by (name, "
       "date, signature)</div></div>";
  o << "</body></html>\n";
  return o.str();
}

}  // namespace jointrig::acceptance
