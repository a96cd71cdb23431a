#include "web/json_text.hpp"

#include <charconv>
#include <cmath>

namespace jointrig {

namespace {

namespace json = boost::json;

void append_string(std::string& out, json::string_view s) {
  static constexpr char kHex[] = "0123456789abcdef";
  out += '"';
  for (const char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\b':
        out += "\\b";
        break;
      case '\f':
        out += "\\f";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          out += "\\u00";
          out += kHex[(c >> 4) & 0xf];
          out += kHex[c & 0xf];
        } else {
          out += c;
        }
    }
  }
  out += '"';
}

template <typename T>
void append_number(std::string& out, T x) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  out.append(buf, r.ptr);
}

void append_double(std::string& out, double x) {
  if (!std::isfinite(x)) {
    out += "null";
    return;
  }
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  out.append(buf, r.ptr);
  if (std::string_view(buf, static_cast<std::size_t>(r.ptr - buf)).find_first_of(".e") ==
      std::string_view::npos) {
    out += ".0";  // still a double when read back
  }
}

// indent < 0: compact.
void append(std::string& out, const json::value& v, int indent) {
  const auto newline = [&](int level) {
    out += '\n';
    out.append(static_cast<std::size_t>(level) * 2, ' ');
  };
  switch (v.kind()) {
    case json::kind::null:
      out += "null";
      break;
    case json::kind::bool_:
      out += v.get_bool() ? "true" : "false";
      break;
    case json::kind::int64:
      append_number(out, v.get_int64());
      break;
    case json::kind::uint64:
      append_number(out, v.get_uint64());
      break;
    case json::kind::double_:
      append_double(out, v.get_double());
      break;
    case json::kind::string:
      append_string(out, v.get_string());
      break;
    case json::kind::array: {
      const auto& a = v.get_array();
      out += '[';
      bool first = true;
      for (const auto& x : a) {
        if (!first) out += indent < 0 ? "," : ", ";
        append(out, x, indent < 0 ? indent : indent + 1);
        first = false;
      }
      out += ']';
      break;
    }
    case json::kind::object: {
      const auto& o = v.get_object();
      out += '{';
      bool first = true;
      for (const auto& [k, x] : o) {
        if (!first) out += ',';
        if (indent >= 0) newline(indent + 1);
        append_string(out, k);
        out += indent < 0 ? ":" : ": ";
        append(out, x, indent < 0 ? indent : indent + 1);
        first = false;
      }
      if (indent >= 0 && !o.empty()) newline(indent);
      out += '}';
      break;
    }
  }
}

}  // namespace

void append_json(std::string& out, const json::value& v) {
  append(out, v, -1);
}

std::string json_text(const json::value& v) {
  std::string out;
  append(out, v, -1);
  return out;
}

std::string json_text_pretty(const json::value& v) {
  std::string out;
  append(out, v, 0);
  return out;
}

}  // namespace jointrig
