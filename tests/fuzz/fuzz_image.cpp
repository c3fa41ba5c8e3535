// libFuzzer target: arbitrary bytes as a texture (engine/image: the header, then the pixels when
// the header's size is within a fuzzer's memory).
#include "vantage/engine/image/image_codec.hpp"

#include <cstdint>
#include <span>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    std::span<const uint8_t> bytes(data, size);
    std::string problem;
    auto header = vantage::engine::readImageHeader(bytes, problem);
    if (!header || uint64_t(header->width) * uint64_t(header->height) > (uint64_t(1) << 22)) return 0;
    // The other formats go to OpenImageIO, which is not ours to fuzz.
    if (header->format != vantage::engine::ImageFileFormat::Png && header->format != vantage::engine::ImageFileFormat::Jpeg)
        return 0;
    (void)vantage::engine::decodeImage(bytes, problem);
    return 0;
}
