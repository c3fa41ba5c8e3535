// libFuzzer target: arbitrary bytes as a .glb upload.
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    vantage::fuzz::loadAndPrepare("model.glb", data, size);
    return 0;
}
