// Host-provided logging. Plugins log through the host's callback, never through a logging
// library's global registry, so that one -v/-q setting and one sink serve the whole process.
#pragma once

#include <atomic>
#include <string>

namespace granpipe {

enum class LogLevel : int { kDebug = 0, kInfo = 1, kWarn = 2, kError = 3 };

/// The callback the host installs; ctx is the host's. Thread-safe by the host's contract.
using LogCallback = void (*)(void* ctx, int level, const char* message);

namespace detail {
struct LogSink {
  std::atomic<LogCallback> callback{nullptr};
  std::atomic<void*> ctx{nullptr};
};
/// One sink per shared object (inline + hidden visibility => each plugin has its own copy,
/// which the host sets at plugin init through the descriptor).
inline LogSink& log_sink() {
  static LogSink sink;
  return sink;
}
}  // namespace detail

/// Installs the callback for this shared object (called by the plugin entry glue / host).
inline void set_log_callback(LogCallback cb, void* ctx) {
  detail::log_sink().ctx.store(ctx);
  detail::log_sink().callback.store(cb);
}

/// Logs a message through the host; silently dropped before the host installed a callback.
inline void log(LogLevel level, const std::string& message) {
  auto& s = detail::log_sink();
  if (auto cb = s.callback.load()) cb(s.ctx.load(), static_cast<int>(level), message.c_str());
}
inline void log_debug(const std::string& m) {
  log(LogLevel::kDebug, m);
}
inline void log_info(const std::string& m) {
  log(LogLevel::kInfo, m);
}
inline void log_warn(const std::string& m) {
  log(LogLevel::kWarn, m);
}

}  // namespace granpipe
