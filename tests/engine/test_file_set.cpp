#include "vantage/engine/core/error.hpp"
#include "vantage/engine/load/file_set.hpp"

#include <gtest/gtest.h>

using namespace vantage::engine;

TEST(FileSet, NormalisesRelativeReferences) {
    EXPECT_EQ(normalizeReference("a.bin"), "a.bin");
    EXPECT_EQ(normalizeReference("./tex//a.png"), "tex/a.png");
    EXPECT_EQ(normalizeReference("tex\\a.png"), "tex/a.png");
    EXPECT_EQ(resolveReference("sub", "a.png"), "sub/a.png");
}
