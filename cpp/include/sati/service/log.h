#pragma once
/// \file
/// Levelled logging to stderr: "2026-12-13T03:21:29.123Z sati-core WARN message".

#include <sstream>
#include <string>

namespace sati::service {

enum class LogLevel { kDebug = 0, kInfo = 1, kWarn = 2, kError = 3 };

/// Sets the minimum level written. Thread-safe.
void SetLogLevel(LogLevel level);
/// Parses "debug", "info", "warn" or "error". \throws std::invalid_argument otherwise.
LogLevel ParseLogLevel(const std::string& name);
bool LogEnabled(LogLevel level);
/// Writes one line to stderr if level is enabled. Thread-safe.
void Log(LogLevel level, const std::string& message);

}  // namespace sati::service

#define SATI_LOG(level, expr)                                              \
  do {                                                                     \
    if (::sati::service::LogEnabled(::sati::service::LogLevel::level)) {   \
      std::ostringstream sati_log_stream_;                                 \
      sati_log_stream_ << expr;                                            \
      ::sati::service::Log(::sati::service::LogLevel::level, sati_log_stream_.str()); \
    }                                                                      \
  } while (0)
