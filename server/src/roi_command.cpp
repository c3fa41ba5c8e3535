// roi JSON and PLY.
#include "roi_command.hpp"

#include "vantage/render/heatmap.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstring>

namespace vantage::server {

std::string roiJson(const engine::Surface& s, const engine::RoiResult& r) {
    using nlohmann::json;
    json positions = json::array();
    for (const auto& p : s.mesh.positions) positions.push_back({p.x, p.y, p.z});
    json j = {{"vertex_count", s.mesh.positions.size()},
              {"positions", positions},
              {"interest", r.interest},
              {"distinctness", r.distinctness},
              {"association", r.association},
              {"extremity", r.extremity},
              {"limb_like", r.limbLike},
              {"hull_volume", r.hullVolume},
              {"object_volume", r.objectVolume},
              {"extreme_vertices", r.extremeVertices},
              {"timings_ms", r.timingsMs}};
    return j.dump(-1, ' ', false, json::error_handler_t::replace) + "\n";
}

std::string roiPly(const engine::Surface& s, const engine::RoiResult& r) {
    std::string out = "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(s.mesh.positions.size()) +
                      "\nproperty float x\nproperty float y\nproperty float z\nproperty float interest\n"
                      "property uchar red\nproperty uchar green\nproperty uchar blue\nelement face " +
                      std::to_string(s.mesh.triangles.size()) + "\nproperty list uchar uint vertex_indices\nend_header\n";
    auto put = [&](const void* p, size_t n) { out.append(static_cast<const char*>(p), n); };
    for (size_t v = 0; v < s.mesh.positions.size(); ++v) {
        const auto& p = s.mesh.positions[v];
        float xyzi[4] = {p.x, p.y, p.z, r.interest[v]};
        put(xyzi, sizeof xyzi);
        auto c = render::heatColor(r.interest[v]);
        put(c.data(), 3);
    }
    for (const auto& t : s.mesh.triangles) {
        uint8_t three = 3;
        put(&three, 1);
        put(t.data(), 12);
    }
    return out;
}

}  // namespace vantage::server
