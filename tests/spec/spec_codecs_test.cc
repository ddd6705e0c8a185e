// Tests of the spec codecs and text helpers: number formatting, edit distance, echoes, subband
// names.
#include "spec/spec_codecs.h"

#include <cmath>
#include <cstdlib>
#include <limits>
#include <random>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/errors.h"
#include "spec/episode_spec.h"

namespace pvsim {
namespace spec {
namespace internal {
namespace {

TEST(FormatNumberTest, ReadsBackExactlyAndStaysShort) {
  EXPECT_EQ(FormatNumber(0.1), "0.1");
  EXPECT_EQ(FormatNumber(0.04), "0.04");
  EXPECT_EQ(FormatNumber(400.0), "400");
  EXPECT_EQ(FormatNumber(-3.0), "-3");
  EXPECT_EQ(FormatNumber(std::numeric_limits<double>::infinity()), ".inf");
  std::mt19937_64 random(7);
  std::uniform_real_distribution<double> exponent(-12.0, 12.0);
  for (int i = 0; i < 1000; ++i) {
    const double value = std::pow(10.0, exponent(random)) * (i % 2 ? -1.0 : 1.0);
    const std::string text = FormatNumber(value);
    EXPECT_EQ(std::strtod(text.c_str(), nullptr), value) << text;
    EXPECT_EQ(YAML::Load(text).as<double>(), value) << text;
  }
}

TEST(EditDistanceTest, CountsEditsAndTranspositions) {
  EXPECT_EQ(EditDistance("contol", "control"), 1u);
  EXPECT_EQ(EditDistance("lmabda", "lambda"), 1u);
  EXPECT_EQ(EditDistance("", "abc"), 3u);
  EXPECT_EQ(EditDistance("kitten", "sitting"), 3u);
  EXPECT_EQ(EditDistance("same", "same"), 0u);
}

TEST(SuggestTest, OffersOnlyCloseCandidates) {
  EXPECT_EQ(Suggest("lwtt", {"pvs", "lwt"}), std::optional<std::string>("lwt"));
  EXPECT_EQ(Suggest("banana", {"pvs", "lwt"}), std::nullopt);
}

TEST(EchoTest, QuotesStringsOnly) {
  EXPECT_EQ(Echo(YAML::Load("-3")), "-3");
  EXPECT_EQ(Echo(YAML::Load("abc")), "\"abc\"");
  EXPECT_EQ(Echo(YAML::Load("\"3\"")), "\"3\"");
  EXPECT_EQ(Echo(YAML::Load("[1, x]")), "[1, x]");
  EXPECT_EQ(Echo(YAML::Load("")), "nothing");
}

TEST(EchoTest, StaysOneShortLineWhateverTheValue) {
  std::string list = "[0";
  for (int i = 1; i < 100000; ++i) list += ", " + std::to_string(i);
  EXPECT_EQ(Echo(YAML::Load(list + "]")),
            "[0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, ...]");
  EXPECT_EQ(Echo(YAML::Load("|\n  two\n  lines\n")), "\"two\\nlines\\n\"");
  const std::string long_text(500, 'x');
  EXPECT_EQ(Echo(YAML::Load(long_text)), "\"" + std::string(79, 'x') + "...");
  EXPECT_EQ(Echo(YAML::Load("!!str 320")), "\"320\"");
}

TEST(CodecTest, StrTaggedScalarsAreStringsNotNumbersOrBooleans) {
  const ReadContext context{"run.yaml", "x", {}};
  EXPECT_THROW(Real(Limits::Positive()).decode(YAML::Load("!!str 2.5"), context), InputError);
  EXPECT_THROW(Int(1, 500).decode(YAML::Load("!!str 320"), context), InputError);
  EXPECT_THROW(Bool().decode(YAML::Load("!!str true"), context), InputError);
  EXPECT_EQ(Int(1, 500).decode(YAML::Load("!!int 320"), context), 320);
}

TEST(LimitsTest, DescribesEachShape) {
  EXPECT_EQ(Limits::Positive().Describe(), "> 0");
  EXPECT_EQ(Limits::NonNegative().Describe(), ">= 0");
  EXPECT_EQ(Limits::Closed(1, 5).Describe(), "in [1, 5]");
  EXPECT_EQ(Limits::AboveAtMost(0, 0.002).Describe(), "in (0, 0.002]");
  EXPECT_EQ(Limits::Any().Describe(), "");
  EXPECT_FALSE(Limits::Positive().Contains(0.0));
  EXPECT_TRUE(Limits::NonNegative().Contains(0.0));
}

TEST(CodecTest, RealRejectsNonFiniteAndOutOfRange) {
  const ReadContext context{"run.yaml", "x", {}};
  const Codec<double> positive = Real(Limits::Positive());
  EXPECT_EQ(positive.decode(YAML::Load("2.5"), context), 2.5);
  EXPECT_THROW(positive.decode(YAML::Load(".nan"), context), InputError);
  EXPECT_THROW(positive.decode(YAML::Load(".inf"), context), InputError);
  EXPECT_THROW(positive.decode(YAML::Load("0"), context), InputError);
  EXPECT_THROW(positive.decode(YAML::Load("[1]"), context), InputError);
}

TEST(CodecTest, IntAcceptsOnlyWholeDecimalNumbers) {
  const ReadContext context{"run.yaml", "n", {}};
  const Codec<int> levels = Int(1, 5);
  EXPECT_EQ(levels.decode(YAML::Load("3"), context), 3);
  for (const char* text : {"3.0", "0x3", "3abc", "", "[3]"}) {
    EXPECT_THROW(levels.decode(YAML::Load(text), context), InputError) << text;
  }
}

// Every integer is checked on its int64 value before it is narrowed: 2^32 + 1 is refused, not read
// as 1, and 2^32 not as 0 (below the minimum of 1).
TEST(CodecTest, IntChecksTheRangeBeforeNarrowing) {
  const ReadContext context{"run.yaml", "stop.max_iterations", {}};
  const Codec<int> iterations = Int(1, std::numeric_limits<int>::max());
  EXPECT_EQ(iterations.decode(YAML::Load("2147483647"), context), 2147483647);
  for (const char* text : {"4294967297", "4294967296", "1000000000000", "2147483648",
                           "-4294967295", "9223372036854775807"}) {
    try {
      iterations.decode(YAML::Load(text), context);
      FAIL() << text << " accepted";
    } catch (const InputError& error) {
      EXPECT_EQ(std::string(error.what()),
                std::string("run.yaml: stop.max_iterations: must be in [1, 2147483647], got ") +
                    text);
    }
  }
}

// Digits beyond int64 are out of range, said so, not "expected an integer".
TEST(CodecTest, Int64RefusesDigitsBeyondItsRangeAsOutOfRange) {
  const ReadContext context{"run.yaml", "seed", {}};
  const Codec<std::int64_t> seed = Int64(0, std::numeric_limits<std::int64_t>::max());
  EXPECT_EQ(seed.decode(YAML::Load("9223372036854775807"), context),
            std::numeric_limits<std::int64_t>::max());
  for (const char* text : {"9223372036854775808", "99999999999999999999999"}) {
    try {
      seed.decode(YAML::Load(text), context);
      FAIL() << text << " accepted";
    } catch (const InputError& error) {
      EXPECT_EQ(std::string(error.what()), std::string("run.yaml: seed: must be >= 0, got ") + text);
    }
  }
  EXPECT_THROW(seed.decode(YAML::Load("-1"), context), InputError);
}

TEST(CodecTest, EnumListsTheChoices) {
  const ReadContext context{"run.yaml", "control.law", {}};
  try {
    Enum<ControlLawKind>().decode(YAML::Load("[lm]"), context);
    FAIL() << "no throw";
  } catch (const InputError& error) {
    EXPECT_STREQ(error.what(), "run.yaml: control.law: must be one of lm|gn, got [lm]");
  }
}

TEST(SubbandTest, ParsesOnlyCanonicalNames) {
  EXPECT_EQ(ParseSubband("V2"), (vision::Subband{vision::SubbandKind::kV, 2}));
  EXPECT_EQ(ParseSubband("A12")->level, 12);
  for (const char* text : {"h1", "H0", "H01", "H", "X1", "H1x", "H-1", "A_2"}) {
    EXPECT_FALSE(ParseSubband(text).has_value()) << text;
  }
  EXPECT_EQ(vision::SubbandName({vision::SubbandKind::kD, 3}), "D3");
}

TEST(SubbandTest, AllSubbandsRunCoarseToFine) {
  EXPECT_EQ(AllSubbands(1), (std::vector<vision::Subband>{{vision::SubbandKind::kA, 1},
                                                          {vision::SubbandKind::kH, 1},
                                                          {vision::SubbandKind::kV, 1},
                                                          {vision::SubbandKind::kD, 1}}));
  EXPECT_EQ(AllSubbands(3).size(), 10u);
  EXPECT_EQ(AllSubbands(3).front(), (vision::Subband{vision::SubbandKind::kA, 3}));
  EXPECT_EQ(AllSubbands(3).back(), (vision::Subband{vision::SubbandKind::kD, 1}));
}

TEST(EnumTest, NamesRoundTrip) {
  EXPECT_STREQ(ToString(LightingPreset::kThesisVariation), "thesis-variation");
  EXPECT_EQ(ParseEnum<LightField>("castshadow"), LightField::kCastShadow);
  EXPECT_EQ(ParseEnum<LightField>("shadow"), std::nullopt);
}

}  // namespace
}  // namespace internal
}  // namespace spec
}  // namespace pvsim
