// Reference normalisation (the only gate between a model's references and the file set).
#include "vantage/engine/load/file_set.hpp"

#include "vantage/engine/core/error.hpp"

#include <cctype>

namespace vantage::engine {
namespace {

[[noreturn]] void refuse(std::string_view reference, const char* why) {
    throw Error(ErrorCode::InvalidInput, "reference '" + std::string(reference) + "' " + why);
}

bool hasScheme(std::string_view s) {
    // RFC 3986: ALPHA *( ALPHA / DIGIT / "+" / "-" / "." ) ":" — this also catches "C:".
    size_t colon = s.find(':');
    if (colon == std::string_view::npos || colon == 0) return false;
    if (!std::isalpha(static_cast<unsigned char>(s[0]))) return false;
    for (size_t i = 1; i < colon; ++i) {
        char c = s[i];
        if (!std::isalnum(static_cast<unsigned char>(c)) && c != '+' && c != '-' && c != '.') return false;
    }
    return true;
}

}  // namespace

std::string normalizeReference(std::string_view reference) {
    if (reference.empty()) refuse(reference, "is empty");
    if (reference.find('\0') != std::string_view::npos) refuse(reference, "contains a NUL byte");
    if (hasScheme(reference)) refuse(reference, "has a scheme; only relative file names and data URIs are allowed");
    std::string path(reference);
    for (char& c : path)
        if (c == '\\') c = '/';
    if (path[0] == '/') refuse(reference, "is an absolute path");
    std::string out;
    size_t start = 0;
    while (start <= path.size()) {
        size_t end = path.find('/', start);
        if (end == std::string::npos) end = path.size();
        std::string_view part(path.data() + start, end - start);
        if (part == "..") refuse(reference, "leaves the model's folder ('..')");
        if (!part.empty() && part != ".") {
            if (!out.empty()) out += '/';
            out += part;
        }
        start = end + 1;
    }
    if (out.empty()) refuse(reference, "names no file");
    return out;
}

std::string resolveReference(std::string_view baseDir, std::string_view reference) {
    std::string name = normalizeReference(reference);
    if (baseDir.empty()) return name;
    return normalizeReference(std::string(baseDir) + "/" + name);
}

void MemoryFileSet::add(std::string name, std::vector<uint8_t> bytes) {
    const size_t size = bytes.size();
    auto [it, inserted] = files_.try_emplace(normalizeReference(name), std::move(bytes));
    if (!inserted) throw Error(ErrorCode::InvalidInput, "file '" + name + "' supplied twice");
    totalBytes_ += size;
}

void MemoryFileSet::add(std::string name, std::string_view bytes) {
    add(std::move(name), std::vector<uint8_t>(bytes.begin(), bytes.end()));
}

std::optional<std::span<const uint8_t>> MemoryFileSet::find(const std::string& name) const {
    auto it = files_.find(name);
    if (it == files_.end()) return std::nullopt;
    return std::span<const uint8_t>(it->second);
}

}  // namespace vantage::engine
