// libFuzzer target: arbitrary bytes as a .gltf upload.
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    vantage::fuzz::loadAndPrepare("model.gltf", data, size);
    return 0;
}
