#include "views_command.hpp"

#include <nlohmann/json.hpp>

namespace vantage::server {

namespace {
nlohmann::json vec(engine::Vec3f v) { return {v.x, v.y, v.z}; }
}  // namespace

std::string viewsJson(const engine::ViewResult& r) {
    using nlohmann::json;
    json views = json::array();
    for (size_t i = 0; i < r.views.size(); ++i) {
        const auto& v = r.views[i];
        views.push_back({{"rank", i},
                         {"direction", vec(v.direction)},
                         {"position", vec(v.position)},
                         {"azimuth_deg", v.azimuthDeg},
                         {"elevation_deg", v.elevationDeg},
                         {"interest_gain", v.interestGain},
                         {"candidate_gain", v.candidateGain}});
    }
    json planes = json::array();
    for (const auto& p : r.symmetryPlanes)
        planes.push_back({{"normal", vec(p.normal)}, {"offset", p.offset}, {"score", p.score}});
    json j = {{"center", vec(r.center)},  {"radius", r.radius},
              {"up", vec(r.up)},          {"views", views},
              {"covered_interest", r.coveredInterest}, {"symmetry_planes", planes},
              {"timings_ms", r.timingsMs}};
    return j.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
}

}  // namespace vantage::server
