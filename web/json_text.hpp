#pragma once
// JSON text for people and scripts. Boost.JSON writes doubles as "2.592E3" and "0E0", and a
// non-finite double as "Infinity"/"NaN", which is not JSON; every JSON that jointrig prints,
// serves or stores goes through these instead.

#include <boost/json.hpp>
#include <string>

namespace jointrig {

/// Appends the JSON text (RFC 8259) of `v` to `out`, compact. A double is written as the shortest
/// decimal that reads back as the same double, with a ".0" when it would otherwise read as an
/// integer ("2592.0", "0.8241653418124008", "1e-07"); a non-finite double becomes null.
void append_json(std::string& out, const boost::json::value& v);

/// The compact JSON text of `v`.
std::string json_text(const boost::json::value& v);

/// The same, indented by two spaces a level, for a terminal: one member per line, arrays on one
/// line.
std::string json_text_pretty(const boost::json::value& v);

}  // namespace jointrig
