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
