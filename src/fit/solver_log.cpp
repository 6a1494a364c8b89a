#include "fit/solver_log.hpp"

#include <atomic>
#include <mutex>

#include <glog/logging.h>

#include "common/error.hpp"

namespace uicfit::fit {

namespace {
std::atomic<int> g_level{0};
std::once_flag g_init;

void apply(int level) {
  FLAGS_logtostderr = true;  // glog's default writes files under /tmp
  FLAGS_minloglevel = level <= 0 ? google::GLOG_FATAL : (level == 1 ? google::GLOG_WARNING : google::GLOG_INFO);
  FLAGS_v = level >= 2 ? 1 : 0;
}
}  // namespace

void prepare_solver_logging() {
  std::call_once(g_init, [] {
    apply(g_level.load());
    if (!google::IsGoogleLoggingInitialized()) google::InitGoogleLogging("uicfit");
  });
}

void set_verbosity(int level) {
  if (level < 0 || level > 2) throw Error("verbosity must be 0, 1 or 2, got " + std::to_string(level));
  g_level = level;
  prepare_solver_logging();
  apply(level);
}

}  // namespace uicfit::fit
