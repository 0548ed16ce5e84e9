#include "engine/flow_graph.h"

#include <exception>
#include <mutex>
#include <optional>

#include <oneapi/tbb/enumerable_thread_specific.h>
#include <oneapi/tbb/flow_graph.h>
#include <oneapi/tbb/task_arena.h>

namespace vf {
namespace {

namespace flow = oneapi::tbb::flow;

// Debian's libtbb is not built with ThreadSanitizer, so the hand-overs inside it (task spawn,
// wait_for_all) are invisible to TSan and every access across them would be reported. Under TSan
// the graph states them: the main thread publishes the graph before activating it, each body
// acquires at its start and publishes at its end, and the main thread acquires after the wait.
// Outside TSan these are no-ops.
#if defined(__SANITIZE_THREAD__)
#define VF_UNDER_TSAN 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define VF_UNDER_TSAN 1
#endif
#endif
#if defined(VF_UNDER_TSAN)
extern "C" void __tsan_acquire(void* address);
extern "C" void __tsan_release(void* address);
// The hand-over's key is a constant's address: a body must not read its own closure (written by
// the main thread) before it has acquired.
constexpr char kHandOverKey = 0;
void tsanAcquire() {
  __tsan_acquire(const_cast<char*>(&kHandOverKey));
}
void tsanRelease() {
  __tsan_release(const_cast<char*>(&kHandOverKey));
}
#else
void tsanAcquire() {}
void tsanRelease() {}
#endif

struct ThreadTimes {
  int index = -1;
  std::vector<double> stageSeconds;
  double busySeconds = 0;
};

}  // namespace

void runLinearGraph(std::size_t itemCount, const std::vector<StageSpec>& stages,
                    const GraphOptions& options, RunStats* stats) {
  if (itemCount == 0 || stages.empty()) return;
  oneapi::tbb::task_group_context context;
  flow::graph graph(context);

  std::mutex errorMutex;
  std::exception_ptr firstError;
  oneapi::tbb::enumerable_thread_specific<ThreadTimes> times;
  // Each element is written only by the stages of its own item, which run one after another.
  const bool recordItems = options.recordItemSeconds && stats != nullptr;
  std::vector<double> itemSeconds(recordItems ? itemCount : 0, 0.0);

  std::size_t next = 0;
  flow::input_node<std::size_t> source(graph, [&](oneapi::tbb::flow_control& control) {
    tsanAcquire();
    const std::size_t item = next < itemCount ? next++ : itemCount;
    tsanRelease();
    if (item == itemCount) control.stop();
    return item == itemCount ? std::size_t{0} : item;
  });

  std::vector<std::unique_ptr<flow::function_node<std::size_t, std::size_t>>> nodes;
  std::vector<std::unique_ptr<flow::sequencer_node<std::size_t>>> sequencers;
  flow::sender<std::size_t>* tail = &source;
  std::optional<flow::limiter_node<std::size_t>> limiter;
  if (options.maxInFlight > 0) {
    limiter.emplace(graph, options.maxInFlight);
    flow::make_edge(source, *limiter);
    tail = &*limiter;
  }
  for (std::size_t s = 0; s < stages.size(); ++s) {
    const StageSpec& stage = stages[s];
    if (stage.inOrder) {
      sequencers.push_back(std::make_unique<flow::sequencer_node<std::size_t>>(
          graph, [](const std::size_t& item) { return item; }));
      flow::make_edge(*tail, *sequencers.back());
      tail = sequencers.back().get();
    }
    const std::size_t concurrency =
        stage.concurrency == 0 ? static_cast<std::size_t>(flow::unlimited) : stage.concurrency;
    nodes.push_back(std::make_unique<flow::function_node<std::size_t, std::size_t>>(
        graph, concurrency, [&, s](std::size_t item) {
          tsanAcquire();
          if (context.is_group_execution_cancelled()) {
            tsanRelease();
            return item;
          }
          ThreadTimes& local = times.local();
          if (local.index < 0) {
            local.index = std::max(0, oneapi::tbb::this_task_arena::current_thread_index());
            local.stageSeconds.assign(stages.size(), 0.0);
          }
          const Stopwatch watch;
          try {
            stages[s].body(item);
          } catch (...) {
            std::lock_guard lock(errorMutex);
            if (!firstError) firstError = std::current_exception();
            context.cancel_group_execution();
          }
          const double elapsed = watch.seconds();
          local.stageSeconds[s] += elapsed;
          local.busySeconds += elapsed;
          if (!itemSeconds.empty()) itemSeconds[item] += elapsed;
          tsanRelease();
          return item;
        }));
    flow::make_edge(*tail, *nodes.back());
    tail = nodes.back().get();
  }
  std::optional<flow::function_node<std::size_t, flow::continue_msg>> done;
  if (limiter) {
    done.emplace(graph, flow::unlimited, [](std::size_t) { return flow::continue_msg(); });
    flow::make_edge(*tail, *done);
    flow::make_edge(*done, limiter->decrementer());
  }

  tsanRelease();
  source.activate();
  graph.wait_for_all();
  tsanAcquire();
  if (firstError) std::rethrow_exception(firstError);

  if (stats == nullptr) return;
  for (const ThreadTimes& t : times) {
    if (t.index < 0) continue;
    for (std::size_t s = 0; s < stages.size(); ++s) stats->add(stages[s].name, t.stageSeconds[s]);
    if (stats->threadBusySeconds.size() <= static_cast<std::size_t>(t.index)) {
      stats->threadBusySeconds.resize(t.index + 1, 0.0);
    }
    stats->threadBusySeconds[t.index] += t.busySeconds;
  }
  if (!itemSeconds.empty()) {
    if (stats->workItemSeconds.size() < itemCount) stats->workItemSeconds.resize(itemCount, 0.0);
    for (std::size_t i = 0; i < itemCount; ++i) stats->workItemSeconds[i] += itemSeconds[i];
  }
}

}  // namespace vf
