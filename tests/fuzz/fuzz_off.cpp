// libFuzzer target: arbitrary bytes as a .off upload (detection by content runs first).
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    vantage::fuzz::loadAndPrepare("model.off", data, size);
    return 0;
}
