// Error codes to HTTP statuses and the JSON error body.
#include "vantage/api/error_response.hpp"

#include <nlohmann/json.hpp>

namespace vantage::api {

int httpStatusFor(std::string_view code) {
    if (code == "invalid_input" || code == "bad_option") return 400;
    if (code == "unauthorized") return 401;
    if (code == "not_found") return 404;
    if (code == "too_large") return 413;
    if (code == "unsupported") return 415;
    if (code == "unprocessable") return 422;
    if (code == "busy") return 429;
    if (code == "unavailable") return 503;
    if (code == "timeout") return 504;
    if (code == "cancelled") return 409;
    return 500;
}

std::string errorJson(std::string_view code, std::string_view message) {
    nlohmann::json j = {{"error", {{"code", code}, {"message", message}}}};
    return j.dump();
}

}  // namespace vantage::api
