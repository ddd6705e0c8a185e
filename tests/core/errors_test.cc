// Tests of the error types: message layout of InputError and the contents of PVSIM_THROW_UNLESS.
#include "core/errors.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace pvsim {
namespace {

using ::testing::HasSubstr;

TEST(InputErrorTest, NamesFileFieldAndProblem) {
  const InputError error("run.yaml", "control.lambda", "must be > 0, got -3");
  EXPECT_STREQ(error.what(), "run.yaml: control.lambda: must be > 0, got -3");
}

TEST(InputErrorTest, OmitsEmptyField) {
  EXPECT_STREQ(InputError("arm.urdf", "", "malformed XML").what(), "arm.urdf: malformed XML");
}

TEST(InputErrorTest, IsOneShortLineWhateverItsPartsHold) {
  // urdfdom's joined console messages, a link named by a megabyte, a CSV header with a newline.
  const std::string huge(1 << 20, 'x');
  const InputError error("arm.urdf", "link " + huge, "urdfdom: first\nsecond\r\tthird " + huge);
  const std::string message = error.what();
  EXPECT_EQ(message.find_first_of("\n\r\t"), std::string::npos) << message.substr(0, 200);
  EXPECT_LE(message.size(),
            std::string("arm.urdf: : ").size() + kMaxErrorFieldBytes + kMaxErrorProblemBytes + 6);
  EXPECT_THAT(message, ::testing::StartsWith("arm.urdf: link xxx"));
  EXPECT_THAT(message, HasSubstr("…: urdfdom: first second  third xxx"));
  EXPECT_EQ(error.problem().size(), huge.size() + 29);  // the parts themselves stay whole
}

TEST(InputErrorTest, CutsALongPartAtACharacterBoundary) {
  std::string field(kMaxErrorFieldBytes - 1, 'a');
  field += "θθ";  // two-byte characters across the cut
  const std::string message = InputError("f", field, "p").what();
  EXPECT_EQ(message, "f: " + std::string(kMaxErrorFieldBytes - 1, 'a') + "…: p");
}

TEST(InputErrorTest, BytesOutsideUtf8BecomeTheReplacementCharacter) {
  // yaml-cpp quotes one byte of a multi-byte character ("unknown escape character: \xEF"); the
  // message must stay UTF-8 (Python cannot make an exception's text of it otherwise).
  const std::string replacement = "\xEF\xBF\xBD";
  EXPECT_EQ(std::string(InputError("f", "k", "escape \xEF").what()), "f: k: escape " + replacement);
  EXPECT_EQ(std::string(InputError("f", "k", "a\xC3(b").what()), "f: k: a" + replacement + "(b");
  EXPECT_EQ(std::string(InputError("f", "k", "\x80\xC0\xAF\xED\xA0\x80").what()),
            "f: k: " + replacement + replacement + replacement + replacement + replacement +
                replacement);
  // Well-formed text of every length is kept as it is.
  const std::string text = "θ €𝄞 é";
  EXPECT_EQ(std::string(InputError("f", "k", text).what()), "f: k: " + text);
}

TEST(ThrowUnlessTest, ReportsConditionPlaceAndValues) {
  const int rows = 3;
  const int cols = 4;
  try {
    PVSIM_THROW_UNLESS(rows == cols, rows, cols);
    FAIL() << "no throw";
  } catch (const InternalError& error) {
    EXPECT_THAT(error.what(), HasSubstr("rows == cols"));
    EXPECT_THAT(error.what(), HasSubstr("errors_test.cc"));
    EXPECT_THAT(error.what(), HasSubstr("(3, 4)"));
  }
}

}  // namespace
}  // namespace pvsim
