// Error codes and the internal-invariant helper.
#include "vantage/engine/core/error.hpp"

namespace vantage::engine {

std::string_view errorCodeName(ErrorCode code) {
    switch (code) {
        case ErrorCode::InvalidInput: return "invalid_input";
        case ErrorCode::Unsupported: return "unsupported";
        case ErrorCode::TooLarge: return "too_large";
        case ErrorCode::Unprocessable: return "unprocessable";
        case ErrorCode::Cancelled: return "cancelled";
        case ErrorCode::Timeout: return "timeout";
        case ErrorCode::Internal: return "internal";
    }
    return "internal";
}

void throwInternal(const char* file, int line, const char* what) {
    throw Error(ErrorCode::Internal, std::string("internal error at ") + file + ":" + std::to_string(line) + ": " + what);
}

}  // namespace vantage::engine
