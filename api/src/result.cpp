#include "vantage/api/result.hpp"

#include <nlohmann/json.hpp>
#include <openssl/evp.h>

namespace vantage::api {

std::string base64(const std::vector<uint8_t>& bytes) {
    std::string out(4 * ((bytes.size() + 2) / 3) + 1, '\0');
    int n = EVP_EncodeBlock(reinterpret_cast<unsigned char*>(out.data()), bytes.data(), int(bytes.size()));
    out.resize(size_t(n));
    return out;
}

namespace {
nlohmann::json imageJson(const EncodedImage& i) {
    return {{"mime", i.mime}, {"width", i.width}, {"height", i.height}, {"data_base64", base64(i.bytes)}};
}
}  // namespace

std::string resultJson(const ThumbnailResult& r) {
    using nlohmann::json;
    json views = json::array();
    for (const auto& v : r.views)
        views.push_back({{"rank", v.rank},
                         {"direction", {v.direction.x, v.direction.y, v.direction.z}},
                         {"azimuth_deg", v.azimuthDeg},
                         {"elevation_deg", v.elevationDeg},
                         {"interest_gain", v.interestGain},
                         {"image", imageJson(v.image)}});
    json timings = json::object();
    for (const auto& [k, ms] : r.timingsMs) timings[k] = ms;
    json files = json::array();
    for (const auto& f : r.files) files.push_back({{"name", f.name}, {"bytes", f.bytes}, {"sha256", f.sha256}});
    json j = {{"model", {{"sha256", r.sha256}, {"files", files}, {"format", r.format}, {"vertices", r.vertices}, {"triangles", r.triangles}, {"components", r.components}}},
              {"views", views},
              {"covered_interest", r.coveredInterest},
              {"up", {r.up.x, r.up.y, r.up.z}},
              {"up_estimate", {{"source", r.upEstimate.source},
                               {"confidence", r.upEstimate.confidence},
                               {"runner_up", {r.upEstimate.runnerUp.x, r.upEstimate.runnerUp.y, r.upEstimate.runnerUp.z}}}},
              {"warnings", r.warnings},
              {"timings_ms", timings}};
    if (r.heatmap) j["heatmap"] = imageJson(*r.heatmap);
    return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

}  // namespace vantage::api
