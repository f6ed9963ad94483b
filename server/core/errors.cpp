#include "server/core/errors.hpp"

#include <nlohmann/json.hpp>

#include <cmath>

namespace basintwin::server {

std::string_view to_string(ErrorCode code) {
  switch (code) {
    case ErrorCode::kInvalidArgument:
      return "INVALID_ARGUMENT";
    case ErrorCode::kNotFound:
      return "NOT_FOUND";
    case ErrorCode::kFailedPrecondition:
      return "FAILED_PRECONDITION";
    case ErrorCode::kResourceExhausted:
    case ErrorCode::kTooLarge:
      return "RESOURCE_EXHAUSTED";
    case ErrorCode::kUnauthenticated:
      return "UNAUTHENTICATED";
    case ErrorCode::kInternal:
      return "INTERNAL";
  }
  return "INTERNAL";
}

ServiceError invalid_argument(std::string_view field, std::string_view value,
                              std::string_view requirement) {
  return ServiceError(
      ErrorCode::kInvalidArgument,
      std::string(field) + " = " + std::string(value) + ": " + std::string(requirement),
      std::string(field));
}

ServiceError not_found(std::string_view what, long long id) {
  return ServiceError(ErrorCode::kNotFound,
                      "no " + std::string(what) + " with id " + std::to_string(id));
}

ServiceError failed_precondition(const std::string& message) {
  return ServiceError(ErrorCode::kFailedPrecondition, message);
}

ServiceError resource_exhausted(const std::string& message) {
  return ServiceError(ErrorCode::kResourceExhausted, message);
}

ServiceError too_large(const std::string& message, std::string field) {
  return ServiceError(ErrorCode::kTooLarge, message, std::move(field));
}

ServiceError internal_error(const std::string& message) {
  return ServiceError(ErrorCode::kInternal, message);
}

std::string format_number(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  // nlohmann::json prints the shortest text that reads back to the same double.
  std::string text = nlohmann::json(value).dump();
  if (text.size() > 2 && text.ends_with(".0")) text.resize(text.size() - 2);
  return text;
}

}  // namespace basintwin::server
