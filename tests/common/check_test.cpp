#include "common/check.h"

#include <gtest/gtest.h>

TEST(CheckDeathTest, FailedCheckNamesFileLineAndExpression) {
    EXPECT_DEATH(CHECK(1 + 1 == 3), "check_test.cpp:[0-9]+: CHECK failed: 1 \\+ 1 == 3");
}

TEST(CheckDeathTest, ComparisonShowsOperands) {
    const int a = 4, b = 7;
    EXPECT_DEATH(CHECK_EQ(a, b), "CHECK failed: a == b \\(4 vs. 7\\)");
}

TEST(CheckDeathTest, MessageIsAppended) {
    EXPECT_DEATH(CHECK_MSG(false, "block " << 12 << " is busy"), "block 12 is busy");
}

TEST(Check, PassingChecksDoNothing) {
    int evaluated = 0;
    CHECK(++evaluated == 1);
    CHECK_LT(1, 2);
    CHECK_GE(2, 2);
    EXPECT_EQ(evaluated, 1);  // the condition is evaluated exactly once
}
