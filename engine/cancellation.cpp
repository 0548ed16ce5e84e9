#include "engine/cancellation.h"

#include <atomic>

#include <oneapi/tbb/task_group.h>

#include "engine/error.h"

namespace vf {

struct CancellableRun::Impl {
  oneapi::tbb::task_group_context context;
  // The context's own state cannot say it: a task group resets its context when its wait ends.
  std::atomic<bool> cancelled{false};
};

CancellableRun::CancellableRun() : impl_(std::make_unique<Impl>()) {}
CancellableRun::~CancellableRun() = default;

void CancellableRun::run(const std::function<void()>& work) {
  if (cancelled()) throw Cancelled("cancelled");
  oneapi::tbb::task_group group(impl_->context);
  const oneapi::tbb::task_group_status status = group.run_and_wait(work);
  if (status == oneapi::tbb::canceled || cancelled()) throw Cancelled("cancelled");
}

void CancellableRun::cancel() {
  impl_->cancelled.store(true);
  impl_->context.cancel_group_execution();
}

bool CancellableRun::cancelled() const {
  return impl_->cancelled.load();
}

}  // namespace vf
