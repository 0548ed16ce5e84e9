#include "engine/threads.h"

#include <algorithm>
#include <optional>

#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/task_arena.h>

namespace vf {

struct ThreadLimit::Impl {
  std::optional<oneapi::tbb::global_control> control;
};

ThreadLimit::ThreadLimit(int threads) : impl_(std::make_unique<Impl>()) {
  if (threads > 0) {
    impl_->control.emplace(oneapi::tbb::global_control::max_allowed_parallelism,
                           static_cast<std::size_t>(threads));
  }
}

ThreadLimit::~ThreadLimit() = default;

int maxConcurrency() {
  const auto allowed = oneapi::tbb::global_control::active_value(
      oneapi::tbb::global_control::max_allowed_parallelism);
  return std::max(
      1, std::min(oneapi::tbb::this_task_arena::max_concurrency(), static_cast<int>(allowed)));
}

int workerIndex() {
  return std::max(0, oneapi::tbb::this_task_arena::current_thread_index());
}

}  // namespace vf
