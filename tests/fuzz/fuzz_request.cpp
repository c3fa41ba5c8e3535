// libFuzzer target for what api/ parses of a request: the query string into options, and the
// multipart parts into an upload (names checked, one model among them), then the model loaded
// from that upload. Input: the query on the first line, then parts, each "NAME\n" then its
// bytes, separated by a line "--part".
#include "vantage/api/options.hpp"
#include "vantage/api/upload.hpp"
#include "vantage/engine/core/error.hpp"
#include "vantage/engine/load/load.hpp"

#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    using namespace vantage;
    std::string_view in(reinterpret_cast<const char*>(data), size);
    const size_t eol = in.find('\n');
    try {
        api::parseOptions(api::parseQueryString(in.substr(0, eol)));
    } catch (const api::BadOption&) {
    }
    if (eol == std::string_view::npos) return 0;
    std::vector<api::UploadPart> parts;
    std::string_view rest = in.substr(eol + 1);
    while (!rest.empty() && parts.size() < 16) {
        size_t end = rest.find("\n--part\n");
        std::string_view part = rest.substr(0, end);
        size_t nl = part.find('\n');
        parts.push_back({"f", std::string(part.substr(0, nl)), "application/octet-stream",
                         nl == std::string_view::npos ? "" : std::string(part.substr(nl + 1))});
        if (end == std::string_view::npos) break;
        rest.remove_prefix(end + 8);
    }
    try {
        api::Upload u = api::uploadFromParts(parts);
        engine::LoadLimits limits;
        limits.maxUploadBytes = 1 << 20, limits.maxTriangles = limits.maxVertices = 100000;
        limits.maxImagePixels = limits.maxTotalImagePixels = 1 << 20;
        engine::loadScene(u.files, u.entry, limits);
    } catch (const engine::Error&) {
    }
    return 0;
}
