// libFuzzer target: arbitrary bytes as a .obj upload.
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    vantage::fuzz::loadAndPrepare("model.obj", data, size);
    return 0;
}
