// Results by content: the key is the SHA-256 of the model's files and the normalised options;
// least recently used entries leave first when the byte budget is exceeded.
#pragma once

#include <cstddef>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>

namespace vantage::server {

class ResultCache {
  public:
    explicit ResultCache(size_t maxBytes) : maxBytes_(maxBytes) {}
    std::shared_ptr<const std::string> get(const std::string& key);
    void put(const std::string& key, std::shared_ptr<const std::string> value);
    size_t bytes() const;
    size_t entries() const;

  private:
    using Entry = std::pair<std::string, std::shared_ptr<const std::string>>;
    const size_t maxBytes_;
    mutable std::mutex mutex_;
    std::list<Entry> order_;  // most recent first
    std::unordered_map<std::string, std::list<Entry>::iterator> index_;
    size_t bytes_ = 0;
};

}  // namespace vantage::server
