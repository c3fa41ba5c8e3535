// libFuzzer target: arbitrary bytes as a .stl upload (detection by content runs first).
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    vantage::fuzz::loadAndPrepare("model.stl", data, size);
    return 0;
}
