#include "web/json_text.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>

namespace jointrig {

namespace {

namespace json = boost::json;

void append_string(std::string& out, json::string_view s) {
  static constexpr char kHex[] = "0123456789abcdef";
  out += '"';
  const char* run = s.data();  // start of the characters not yet appended
  const char* const end = s.data() + s.size();
  for (const char* p = run; p != end; ++p) {
    const auto c = static_cast<unsigned char>(*p);
    if (c >= 0x20 && c != '"' && c != '\\') continue;
    out.append(run, p);
    run = p + 1;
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
        out += "\\u00";
        out += kHex[c >> 4];
        out += kHex[c & 0xf];
    }
  }
  out.append(run, end);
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
  char buf[40];
  char* end = std::to_chars(buf, buf + 32, x).ptr;
  if (std::find_if(buf, end, [](char c) { return c == '.' || c == 'e'; }) == end) {
    *end++ = '.';  // still a double when read back
    *end++ = '0';
  }
  out.append(buf, end);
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
