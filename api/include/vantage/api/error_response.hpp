// The error model of the HTTP API and the CLI: a code name, its status, its JSON body.
#pragma once

#include <string>
#include <string_view>

namespace vantage::api {

/// HTTP status for an error code name ("invalid_input" → 400, "too_large" → 413, …).
int httpStatusFor(std::string_view code);

/// {"error": {"code": code, "message": message}}; invalid UTF-8 in the message becomes U+FFFD
/// rather than an exception.
std::string errorJson(std::string_view code, std::string_view message);

/// Text from a request made safe to quote in a message, a JSON string or a log line: valid
/// UTF-8 is kept, control characters (NUL too) and bytes that are not UTF-8 become \xNN; at most
/// `maxBytes` of the input are read ("…" marks a cut).
std::string printable(std::string_view text, size_t maxBytes = 256);

}  // namespace vantage::api
