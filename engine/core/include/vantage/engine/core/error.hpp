// The one exception type the Vantage libraries throw, and its codes.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace vantage::engine {

enum class ErrorCode { InvalidInput, Unsupported, TooLarge, Unprocessable, Cancelled, Timeout, Internal };

/// Stable lower-case name of a code, as it appears in CLI and HTTP errors ("invalid_input", …).
std::string_view errorCodeName(ErrorCode);

class Error : public std::runtime_error {
  public:
    Error(ErrorCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
    ErrorCode code() const { return code_; }

  private:
    ErrorCode code_;
};

[[noreturn]] void throwInternal(const char* file, int line, const char* what);

}  // namespace vantage::engine

/// A checked invariant: an impossible state throws Internal with file and line.
#define VANTAGE_CHECK(cond)                                                                   \
    do {                                                                                      \
        if (!(cond)) ::vantage::engine::throwInternal(__FILE__, __LINE__, #cond);             \
    } while (0)
