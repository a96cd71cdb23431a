#include "web/json_text.hpp"

#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <limits>

namespace jointrig {
namespace {

namespace json = boost::json;

TEST(JsonText, NumbersArePlainDecimalsThatReadBackAsTheSameKind) {
  const json::array a{2592.0,
                      0.8241653418124008,
                      1e-7,
                      -0.0,
                      0.0,
                      1e300,
                      std::int64_t{-3},
                      std::uint64_t{18446744073709551615ULL}};
  const std::string text = json_text(a);
  EXPECT_EQ(text, "[2592.0,0.8241653418124008,1e-07,-0.0,0.0,1e+300,-3,18446744073709551615]");
  const json::value back = json::parse(text);
  ASSERT_EQ(back.as_array().size(), a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(back.as_array()[i].kind(), a[i].kind()) << i;
    EXPECT_EQ(back.as_array()[i], a[i]) << i;
  }
}

TEST(JsonText, ShortestRoundTripForEveryDouble) {
  // Values whose shortest decimal has 17 significant digits, and neighbours of powers of ten.
  for (const double x :
       {0.1 + 0.2, 1.0 / 3.0, std::nextafter(1.0, 2.0), std::nextafter(1e-5, 0.0),
        std::numeric_limits<double>::max(), std::numeric_limits<double>::denorm_min()}) {
    // Read back with from_chars: Boost 1.81's parser is not correctly rounded (it reads
    // "1e-05" one ulp off), so it cannot judge a round trip.
    const std::string text = json_text(json::value(x));
    double back = 0.0;
    const auto r = std::from_chars(text.data(), text.data() + text.size(), back);
    EXPECT_EQ(r.ptr, text.data() + text.size()) << text;
    EXPECT_EQ(back, x) << text;
  }
}

TEST(JsonText, NonFiniteIsNullNotInfinity) {
  const json::array a{std::numeric_limits<double>::infinity(),
                      -std::numeric_limits<double>::infinity(), std::nan("")};
  EXPECT_EQ(json_text(a), "[null,null,null]");
}

TEST(JsonText, StringsAreEscaped) {
  const json::value v = json::object{{"k\"ey", "a\\b\n\t\x01\xc3\xa9/"}};
  const std::string text = json_text(v);
  EXPECT_EQ(text, "{\"k\\\"ey\":\"a\\\\b\\n\\t\\u0001\xc3\xa9/\"}");
  EXPECT_EQ(json::parse(text), v);
}

TEST(JsonText, PrettyIndentsMembersAndKeepsArraysOnOneLine) {
  const json::value v = json::object{{"a", 1.5},
                                     {"b", json::array{1, 2}},
                                     {"c", json::object{}},
                                     {"d", json::object{{"e", true}}}};
  EXPECT_EQ(
      json_text_pretty(v),
      "{\n  \"a\": 1.5,\n  \"b\": [1, 2],\n  \"c\": {},\n  \"d\": {\n    \"e\": true\n  }\n}");
  EXPECT_EQ(json::parse(json_text_pretty(v)), v);
}

TEST(JsonText, EqualsBoostJsonOnADocumentWithoutDoubles) {
  const json::value v = json::parse(
      R"({"x":[1,-2,{"y":null,"z":"s"}],"t":true,"f":false,"e":[],"o":{},"u":"\u00e9"})");
  EXPECT_EQ(json_text(v), json::serialize(v));
}

}  // namespace
}  // namespace jointrig
