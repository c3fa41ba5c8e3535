// Texture decoding for the loaders: every header first (the limits, the reduction), then the
// pixels in parallel.
#include "image_decode.hpp"

#include "vantage/engine/core/error.hpp"
#include "vantage/engine/image/image_codec.hpp"
#include "vantage/engine/load/texture_cache.hpp"

#include <tbb/parallel_for.h>

namespace vantage::engine {
namespace {

std::string named(const ImageSource& src, const std::string& problem) { return "image '" + src.name + "': " + problem; }

}  // namespace

std::vector<DecodedImage> decodeImages(const std::vector<ImageSource>& sources, const LoadLimits& limits) {
    std::vector<DecodedImage> out(sources.size());
    std::vector<int> reduction(sources.size(), -1);  // -1: not decoded
    uint64_t total = 0;
    for (size_t i = 0; i < sources.size(); ++i) {
        std::string problem;
        auto h = readImageHeader(sources[i].bytes, problem);
        if (!h) {
            out[i].problem = named(sources[i], problem);
            continue;
        }
        uint64_t pixels = uint64_t(h->width) * uint64_t(h->height);
        if (pixels > limits.maxImagePixels)
            throw Error(ErrorCode::TooLarge, "image '" + sources[i].name + "': " + std::to_string(h->width) + " x " +
                                                 std::to_string(h->height) + " pixels exceed the limit of " +
                                                 std::to_string(limits.maxImagePixels));
        total += pixels;
        if (total > limits.maxTotalImagePixels)
            throw Error(ErrorCode::TooLarge, "image '" + sources[i].name + "': the textures together exceed the limit of " +
                                                 std::to_string(limits.maxTotalImagePixels) + " pixels");
        reduction[i] = reductionFor(h->width, h->height, limits.textureTargetSize);
    }
    tbb::parallel_for(size_t(0), sources.size(), [&](size_t i) {
        if (reduction[i] < 0) return;
        std::string problem;
        auto decode = [&] { return decodeImage(sources[i].bytes, problem, reduction[i]); };
        out[i].image = limits.textureCache ? limits.textureCache->get(sources[i].bytes, reduction[i], decode) : decode();
        if (out[i].image) out[i].image->name = sources[i].name;
        else out[i].problem = named(sources[i], problem);
    });
    return out;
}

}  // namespace vantage::engine
