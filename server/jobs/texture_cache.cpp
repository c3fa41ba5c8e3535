#include "texture_cache.hpp"

#include "vantage/api/upload.hpp"

namespace vantage::server {

std::optional<engine::Image> ServiceTextureCache::get(std::span<const uint8_t> encoded, int reduction,
                                                      const std::function<std::optional<engine::Image>()>& decode) {
    const std::string key =
        api::sha256Hex(std::string_view(reinterpret_cast<const char*>(encoded.data()), encoded.size())) + "/" + std::to_string(reduction);
    if (auto kept = lru_.get(key)) {
        ++hits_;
        return *kept;
    }
    ++misses_;
    std::optional<engine::Image> image = decode();
    if (image) lru_.put(key, std::make_shared<const engine::Image>(*image));
    return image;
}

}  // namespace vantage::server
