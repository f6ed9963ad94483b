// Spec handling: SHA-256 against the FIPS 180-4 / NIST example vectors, canonical text
// invariance, and the phase and sweep edits with their error messages.
#include "server/core/spec.hpp"

#include <gtest/gtest.h>

#include "server/core/errors.hpp"

namespace basintwin::server {
namespace {

using nlohmann::json;

TEST(Sha256, MatchesTheNistExampleVectors) {
  // FIPS 180-4 examples (NIST CSRC "SHA256.pdf"): empty, one block, two blocks (56 bytes
  // forces the length into a second block), and one million 'a'.
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(sha256_hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(CanonicalJson, IgnoresKeyOrderWhitespaceAndIntegralFloats) {
  const auto a =
      parse_spec(R"({"tp": 2.0, "name": "F14", "waves": {"b": [1, 2.50], "a": 3}})", "spec_json");
  const auto b =
      parse_spec(R"({"name":"F14","waves":{"a":3.0,"b":[1.0,2.5]},"tp":2})", "spec_json");
  EXPECT_EQ(canonical_json(a), canonical_json(b));
  EXPECT_EQ(canonical_json(a), R"({"name":"F14","tp":2,"waves":{"a":3,"b":[1,2.5]}})");
  const auto c =
      parse_spec(R"({"name":"F14","waves":{"a":3,"b":[1,2.5]},"tp":2.0000001})", "spec_json");
  EXPECT_NE(canonical_json(a), canonical_json(c));
  EXPECT_NE(sha256_hex(canonical_json(a)), sha256_hex(canonical_json(c)));
}

TEST(ParseSpec, NamesTheFieldForTextThatIsNotAnObject) {
  // A number beyond double range (1e999) is nlohmann's out_of_range, not a parse_error; found
  // by fuzz/case_fuzz, it used to escape as an internal error.
  for (const std::string text : {"{not json", "[1, 2]", "42", R"({"wave": {"tp": 1e999}})"}) {
    try {
      parse_spec(text, "base_specs_json[1]");
      FAIL() << text;
    } catch (const ServiceError& e) {
      EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
      EXPECT_TRUE(std::string(e.what()).starts_with("base_specs_json[1] = ")) << e.what();
    }
  }
}

TEST(SpecEdits, PhaseAndSweepValuesLandInTheirFields) {
  json spec =
      parse_spec(R"({"name":"F11","wave":{"focus_amplitude":0.04,"tp":2.02}})", "spec_json");
  EXPECT_EQ(phase_of(spec), 0.0) << "absent phase means crest-focused";
  apply_phase(spec, 180.0);
  EXPECT_EQ(phase_of(spec), 180.0);
  EXPECT_EQ(spec["wave"]["phase_deg"].get<double>(), 180.0) << "the schema's path";
  apply_sweep_value(spec, SweepParameter::kSteepnessScale, 1.5, "steepness_scales[0]");
  EXPECT_DOUBLE_EQ(spec["wave"]["focus_amplitude"].get<double>(), 0.06);
  apply_sweep_value(spec, SweepParameter::kSpreadingDeg, 20.0, "spreading_deg[0]");
  EXPECT_EQ(spec["wave"]["spreading_deg"].get<double>(), 20.0);
  apply_sweep_value(spec, SweepParameter::kTp, 2.25, "tp_s[0]");
  EXPECT_EQ(spec["wave"]["tp"].get<double>(), 2.25);
  EXPECT_EQ(case_name_of(spec), "F11");
}

TEST(SpecEdits, OutOfRangeValuesNameFieldAndValue) {
  json spec = parse_spec(R"({"wave":{"tp":2.02}})", "spec_json");
  const auto message = [&](SweepParameter parameter, double value, const char* field) {
    try {
      apply_sweep_value(spec, parameter, value, field);
    } catch (const ServiceError& e) {
      EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message(SweepParameter::kSpreadingDeg, 120, "spreading_deg[1]"),
            "spreading_deg[1] = 120: a spreading angle must be in [0, 90) deg");
  EXPECT_EQ(message(SweepParameter::kTp, -2, "tp_s[0]"),
            "tp_s[0] = -2: a peak period must be > 0 s");
  EXPECT_EQ(message(SweepParameter::kSteepnessScale, 0, "steepness_scales[3]"),
            "steepness_scales[3] = 0: a steepness scale must be > 0");
  EXPECT_NE(message(SweepParameter::kSteepnessScale, 2, "steepness_scales[0]")
                .find("wave.focus_amplitude = missing"),
            std::string::npos);
  json bad_phase = parse_spec(R"({"wave":{"phase_deg": 400}})", "spec_json");
  EXPECT_THROW(phase_of(bad_phase), ServiceError);
  json negative = parse_spec(R"({"wave":{"phase_deg": -90}})", "spec_json");
  EXPECT_EQ(phase_of(negative), 270.0) << "the schema allows -360..360, stored in [0, 360)";
}

}  // namespace
}  // namespace basintwin::server
