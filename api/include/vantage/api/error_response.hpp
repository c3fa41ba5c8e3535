// The error model of the HTTP API and the CLI: a code name, its status, its JSON body.
#pragma once

#include <string>
#include <string_view>

namespace vantage::api {

/// HTTP status for an error code name ("invalid_input" → 400, "too_large" → 413, …).
int httpStatusFor(std::string_view code);

/// {"error": {"code": code, "message": message}}
std::string errorJson(std::string_view code, std::string_view message);

}  // namespace vantage::api
