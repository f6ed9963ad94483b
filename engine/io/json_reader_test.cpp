// The engine's JSON reader (json_reader.hpp): error texts, non-finite numbers in the text,
// typed getters with ranges and defaults, enum tables, unknown fields, and the rule that a
// field already in error gets no second, derived error. Pure string and JSON handling:
// every expectation is exact.
#include "engine/io/json_reader.hpp"

#include <gtest/gtest.h>

#include <array>

namespace bio = basintwin::io;
using nlohmann::json;

namespace {

const bio::FieldError* find(const std::vector<bio::FieldError>& errors, const std::string& field) {
  for (const auto& e : errors) {
    if (e.field == field) return &e;
  }
  return nullptr;
}

enum class Colour { kRed, kGreen };
constexpr std::array<std::pair<std::string_view, Colour>, 2> kColours{
    {{"red", Colour::kRed}, {"green", Colour::kGreen}}};

}  // namespace

TEST(JsonReader, MessagesNameFieldValueAndAllowed) {
  EXPECT_EQ((bio::FieldError{"wave.tp", "-1", "0 < tp <= 30 s"}).message(),
            "wave.tp = -1 is not allowed: 0 < tp <= 30 s");
  EXPECT_EQ((bio::FieldError{"wave.hs", "", "required: hs > 0 m"}).message(),
            "wave.hs is missing: required: hs > 0 m");
  EXPECT_EQ((bio::FieldError{"floater.mass", "", "body.inertia must be symmetric",
                             bio::FieldError::Kind::kRule})
                .message(),
            "floater.mass: body.inertia must be symmetric");
  // A rule's sentence that already names the field is not prefixed twice.
  EXPECT_EQ((bio::FieldError{"members[0]", "", "members[0].diameter = -1 is not allowed",
                             bio::FieldError::Kind::kRule})
                .message(),
            "members[0].diameter = -1 is not allowed");
  const std::vector<bio::FieldError> two{{"a", "1", "x"}, {"b", "", "y"}};
  EXPECT_EQ(bio::messages(two), "a = 1 is not allowed: x\nb is missing: y");
}

TEST(JsonReader, NonFiniteNumbersNameTheirFieldAndTheRestIsRead) {
  // Python's json.dumps writes NaN and Infinity; 1e400 is beyond the double range, which
  // nlohmann refuses (out_of_range 406) without saying where.
  const auto t =
      bio::parse_json_text(R"({"wave": {"tp": NaN, "hs": 0.2, "list": [1, -Infinity, 1e400]},
      "duration": -1e400, "rate": inf, "name": "x"})");
  EXPECT_TRUE(t.syntax_ok);
  ASSERT_EQ(t.errors.size(), 5u) << bio::messages(t.errors);
  for (const auto& [field, literal] : {std::pair<std::string, std::string>{"wave.tp", "NaN"},
                                       {"wave.list[1]", "-Infinity"},
                                       {"wave.list[2]", "1e400"},
                                       {"duration", "-1e400"},
                                       {"rate", "inf"}}) {
    const auto* e = find(t.errors, field);
    ASSERT_NE(e, nullptr) << field << " in " << bio::messages(t.errors);
    EXPECT_EQ(e->value, literal);
    EXPECT_NE(e->message().find("a finite number"), std::string::npos) << e->message();
  }
  EXPECT_TRUE(t.doc["wave"]["tp"].is_null());
  EXPECT_DOUBLE_EQ(t.doc["wave"]["hs"].get<double>(), 0.2);
  EXPECT_EQ(t.doc["wave"]["list"].size(), 3u);
  EXPECT_EQ(t.doc["name"], "x");
}

TEST(JsonReader, SyntaxErrorsAreOneDocumentError) {
  auto t = bio::parse_json_text(R"({"a": 1 "b": 2})");
  EXPECT_FALSE(t.syntax_ok);
  ASSERT_EQ(t.errors.size(), 1u);
  EXPECT_EQ(t.errors[0].field, "(document)");
  EXPECT_EQ(t.errors[0].message().rfind("(document): not valid JSON: ", 0), 0u)
      << t.errors[0].message();
  EXPECT_NE(t.errors[0].message().find("line 1, column 11"), std::string::npos)
      << t.errors[0].message();
  // NaN where a key belongs is a syntax error, not a number.
  t = bio::parse_json_text(R"({NaN: 1})");
  ASSERT_EQ(t.errors.size(), 1u);
  EXPECT_EQ(t.errors[0].field, "(document)");
  // A NaN before a syntax error is reported too, and the column stays that of the text.
  t = bio::parse_json_text(R"({"a": NaN, "b": 1 "c"})", "case.json");
  ASSERT_EQ(t.errors.size(), 2u) << bio::messages(t.errors);
  EXPECT_EQ(t.errors[0].field, "a");
  EXPECT_EQ(t.errors[1].field, "case.json");
  EXPECT_NE(t.errors[1].message().find("column 21"), std::string::npos) << t.errors[1].message();
  // A bare NaN document names the document.
  t = bio::parse_json_text("NaN");
  ASSERT_EQ(t.errors.size(), 1u);
  EXPECT_EQ(t.errors[0].field, "(document)");
  EXPECT_EQ(t.errors[0].value, "NaN");
}

TEST(JsonReader, GettersReadTypesRangesAndDefaults) {
  const json doc = json::parse(R"({"x": 2.5, "n": 3, "big": 5000000000, "s": "hi", "b": true,
                                   "bad": "two", "neg": -1, "c": "green"})");
  std::vector<bio::FieldError> errors;
  bio::ObjectReader r(doc, "obj", errors);
  EXPECT_EQ(r.number("x", std::nullopt, "x > 0"), 2.5);
  EXPECT_EQ(r.number("absent", 7.0, "any"), 7.0);
  EXPECT_EQ(r.integer("n", std::nullopt, "n >= 1", 1, 10), 3);
  EXPECT_EQ(r.string("s", std::nullopt, "text"), "hi");
  EXPECT_EQ(r.boolean("b", false), true);
  EXPECT_EQ(r.enumeration<Colour>("c", Colour::kRed, kColours), Colour::kGreen);
  EXPECT_TRUE(errors.empty()) << bio::messages(errors);

  EXPECT_FALSE(r.number("bad", 1.0, "must be > 0 m"));
  EXPECT_FALSE(r.number("neg", std::nullopt, "must be > 0 m", [](double v) { return v > 0.0; }));
  EXPECT_FALSE(r.integer("big", 1, "an integer in [1, 10]", 1, 10));
  EXPECT_FALSE(r.number("required", std::nullopt, "r > 0"));
  ASSERT_EQ(errors.size(), 4u) << bio::messages(errors);
  EXPECT_EQ(errors[0].message(), "obj.bad = \"two\" is not allowed: must be a number > 0 m");
  EXPECT_EQ(errors[1].message(), "obj.neg = -1 is not allowed: must be > 0 m");
  EXPECT_EQ(errors[2].message(), "obj.big = 5000000000 is not allowed: an integer in [1, 10]");
  EXPECT_EQ(errors[3].message(), "obj.required is missing: required: r > 0");
}

TEST(JsonReader, EnumsComeFromOneTable) {
  EXPECT_EQ(bio::one_of<Colour>(kColours), "one of \"red\" \"green\"");
  EXPECT_EQ(bio::enum_name<Colour>(kColours, Colour::kGreen), "green");
  EXPECT_EQ(bio::enum_from_name<Colour>(kColours, "blue"), std::nullopt);
  const json doc = json::parse(R"({"c": "blue", "d": 3})");
  std::vector<bio::FieldError> errors;
  bio::ObjectReader r(doc, "", errors);
  EXPECT_FALSE(r.enumeration<Colour>("c", Colour::kRed, kColours));
  EXPECT_FALSE(r.enumeration<Colour>("d", Colour::kRed, kColours));
  EXPECT_FALSE(r.enumeration<Colour>("e", std::nullopt, kColours));
  ASSERT_EQ(errors.size(), 3u);
  EXPECT_EQ(errors[0].message(), "c = \"blue\" is not allowed: one of \"red\" \"green\"");
  EXPECT_EQ(errors[1].message(), "d = 3 is not allowed: one of \"red\" \"green\"");
  EXPECT_EQ(errors[2].message(), "e is missing: required: one of \"red\" \"green\"");
}

TEST(JsonReader, UnknownFieldsListTheKnownOnes) {
  const json doc = json::parse(R"({"a": 1, "colour": "red", "note": "why"})");
  std::vector<bio::FieldError> errors;
  bio::ObjectReader r(doc, "thing", errors);
  r.number("a", 0.0, "any");
  r.number("b", 0.0, "any");
  r.allow("note");
  r.finish();
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].kind, bio::FieldError::Kind::kUnknownField);
  EXPECT_EQ(errors[0].message(),
            "thing.colour = \"red\" is not allowed: unknown field; known fields here: a, b, note");
}

TEST(JsonReader, AFieldInErrorGetsNoSecondError) {
  // What parse_json_text leaves for a NaN: the field is null and already has its error.
  auto t = bio::parse_json_text(R"({"o": {"tp": NaN, "n": 1}})");
  std::vector<bio::FieldError> errors = t.errors;
  bio::ObjectReader o(t.doc["o"], "o", errors);
  EXPECT_FALSE(o.number("tp", std::nullopt, "tp > 0"));  // no "is missing"
  o.check(false, "tp", 0.0, "tp > 0");                   // no range error either
  o.check(false, "n", 1.0, "n > 1");                     // a field without an error gets one
  ASSERT_EQ(errors.size(), 2u) << bio::messages(errors);
  EXPECT_EQ(errors[1].field, "o.n");

  // errors_touch: the field itself, fields inside it, objects that hold it; not unknown fields.
  const std::vector<bio::FieldError> some{
      {"wave.tp", "NaN", "finite"},
      {"basin", "\"nowhere\"", "a basin"},
      {"wave.colour", "1", "unknown", bio::FieldError::Kind::kUnknownField}};
  EXPECT_TRUE(bio::errors_touch(some, "wave.tp"));
  EXPECT_TRUE(bio::errors_touch(some, "wave"));
  EXPECT_TRUE(bio::errors_touch(some, "basin.gauges[1].x"));
  EXPECT_FALSE(bio::errors_touch(some, "wave.tpx"));
  EXPECT_FALSE(bio::errors_touch(some, "wave.colour"));
  EXPECT_FALSE(bio::errors_touch(some, "basins"));
}

TEST(JsonReader, RequireObjectReportsOnce) {
  const json doc = json::parse("[1, 2]");
  std::vector<bio::FieldError> errors;
  bio::ObjectReader r(doc, "driver", errors);
  EXPECT_FALSE(r.require_object("an object with \"mode\""));
  EXPECT_FALSE(r.has("mode"));
  EXPECT_EQ(r.number("x", 1.0, "any"), 1.0);
  r.finish();
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].message(), "driver = [1,2] is not allowed: an object with \"mode\"");
}
