#include "common/error.h"

#include <gtest/gtest.h>

TEST(Error, MessageJoinsWhereWhatWhy) {
    cf::Error e{"cannot read scene", "street.gltf: nodes[3].camera", "index 9 is out of range"};
    EXPECT_EQ(e.message(), "street.gltf: nodes[3].camera: cannot read scene: index 9 is out of range");
    EXPECT_EQ(e.code, cf::ExitCode::kBadInput);
}

TEST(Error, EmptyPartsAreLeftOut) {
    cf::Error e{"watchdog fired", "", "label 70 never reached 3"};
    EXPECT_EQ(e.message(), "watchdog fired: label 70 never reached 3");
}

TEST(Result, HoldsValueOrError) {
    cf::Result<int> good = 42;
    ASSERT_TRUE(good.ok());
    EXPECT_EQ(*good, 42);
    cf::Result<int> bad = cf::Error{"x", "y", "z", cf::ExitCode::kGpuFault};
    ASSERT_FALSE(bad.ok());
    EXPECT_EQ(bad.error().code, cf::ExitCode::kGpuFault);
}

TEST(ResultDeathTest, ValueOfErrorIsAProgrammerError) {
    cf::Result<int> bad = cf::Error{"x", "y", "z"};
    EXPECT_DEATH((void)bad.value(), "CHECK failed");
}
