#include "engine/flow_graph.h"

#include <algorithm>
#include <exception>
#include <mutex>
#include <stdexcept>

#include <oneapi/tbb/enumerable_thread_specific.h>
#include <oneapi/tbb/flow_graph.h>
#include <oneapi/tbb/task_arena.h>

#include "engine/error.h"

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
  std::vector<double> nameSeconds;  // per node name
  double busySeconds = 0;
};

// A message as the runtime carries it: its number at its source and its typed payload (empty
// after a body threw).
struct Envelope {
  std::size_t item = 0;
  std::shared_ptr<void> payload;
};

using EnvelopeNode = flow::function_node<Envelope, Envelope>;
using SinkNode = flow::function_node<Envelope, flow::continue_msg>;
using StepNode = flow::continue_node<flow::continue_msg>;

constexpr std::size_t kNoSource = static_cast<std::size_t>(-1);

}  // namespace

struct FlowGraph::Impl {
  struct Source {
    std::size_t count = 0;
    std::size_t next = 0;  // read and written by the input node's body only, which is serial
    std::function<Payload(std::size_t)> make;
    std::vector<double> itemSeconds;  // element i written only by item i's nodes, one at a time
    std::unique_ptr<flow::input_node<Envelope>> node;
    std::unique_ptr<flow::limiter_node<Envelope>> limiter;
    bool startsAfterSteps = false;
  };
  // The sending end of a stream node and the source its messages come from.
  struct StreamEnd {
    flow::sender<Envelope>* sender = nullptr;
    std::size_t source = kNoSource;
  };

  // The graph outlives its nodes (members are destroyed in reverse order).
  oneapi::tbb::task_group_context context;
  flow::graph graph{context};
  flow::broadcast_node<flow::continue_msg> start{graph};
  std::vector<std::unique_ptr<Source>> sources;
  std::vector<std::unique_ptr<flow::graph_node>> nodes;
  std::vector<StreamEnd> streams;
  std::vector<StepNode*> steps;
  std::vector<std::string> names;
  bool hasSteps = false;
  bool ran = false;

  std::mutex errorMutex;
  std::exception_ptr firstError;
  oneapi::tbb::enumerable_thread_specific<ThreadTimes> times;

  std::size_t nameIndex(const std::string& name) {
    const auto it = std::find(names.begin(), names.end(), name);
    if (it != names.end()) return static_cast<std::size_t>(it - names.begin());
    names.push_back(name);
    return names.size() - 1;
  }

  const StreamEnd& stream(std::size_t node) const {
    if (node >= streams.size() || streams[node].sender == nullptr) {
      throw std::logic_error("flow graph: not a stream node of this graph");
    }
    return streams[node];
  }

  std::size_t addStream(flow::sender<Envelope>* sender, std::size_t source) {
    streams.push_back({sender, source});
    return streams.size() - 1;
  }

  // Runs one body, timed; an exception cancels the graph. Returns false when the body did not
  // complete (the graph is cancelled, or it threw).
  template <class F>
  bool runBody(std::size_t name, std::size_t source, std::size_t item, F&& body) {
    tsanAcquire();
    if (context.is_group_execution_cancelled()) {
      tsanRelease();
      return false;
    }
    ThreadTimes& local = times.local();
    if (local.index < 0) {
      local.index = std::max(0, oneapi::tbb::this_task_arena::current_thread_index());
      local.nameSeconds.assign(names.size(), 0.0);
    }
    bool completed = true;
    const Stopwatch watch;
    try {
      body();
    } catch (...) {
      completed = false;
      std::lock_guard lock(errorMutex);
      if (!firstError) firstError = std::current_exception();
      context.cancel_group_execution();
    }
    const double elapsed = watch.seconds();
    local.nameSeconds[name] += elapsed;
    local.busySeconds += elapsed;
    if (source != kNoSource && !sources[source]->itemSeconds.empty()) {
      sources[source]->itemSeconds[item] += elapsed;
    }
    tsanRelease();
    return completed;
  }

  // A sink's end: when its source limits the messages in flight, each finished message lets
  // the next one in.
  void endOfStream(SinkNode& sink, std::size_t source) {
    if (source != kNoSource && sources[source]->limiter) {
      flow::make_edge(sink, sources[source]->limiter->decrementer());
    }
  }
};

FlowGraph::FlowGraph() : impl_(std::make_unique<Impl>()) {}

FlowGraph::~FlowGraph() = default;

FlowGraph::Step FlowGraph::step(std::string name, std::function<void()> body,
                                const std::vector<Step>& after) {
  Impl& g = *impl_;
  const std::size_t id = g.nameIndex(name);
  auto node = std::make_unique<StepNode>(
      g.graph, [&g, id, body = std::move(body)](const flow::continue_msg&) {
        g.runBody(id, kNoSource, 0, body);
        return flow::continue_msg();
      });
  if (after.empty()) {
    flow::make_edge(g.start, *node);
  } else {
    for (const Step& s : after) {
      if (s.node >= g.steps.size()) throw std::logic_error("flow graph: not a step of this graph");
      flow::make_edge(*g.steps[s.node], *node);
    }
  }
  g.hasSteps = true;
  g.steps.push_back(node.get());
  g.nodes.push_back(std::move(node));
  return Step{g.steps.size() - 1};
}

std::size_t FlowGraph::addSource(std::size_t count, std::function<Payload(std::size_t)> make,
                                 SourceOptions options) {
  Impl& g = *impl_;
  const std::size_t sourceId = g.sources.size();
  g.sources.push_back(std::make_unique<Impl::Source>());
  Impl::Source& source = *g.sources.back();
  source.count = count;
  source.make = std::move(make);
  if (options.recordItemSeconds) source.itemSeconds.assign(count, 0.0);
  source.node = std::make_unique<flow::input_node<Envelope>>(
      g.graph, [&g, &source](oneapi::tbb::flow_control& control) {
        tsanAcquire();
        Envelope e;
        if (source.next == source.count || g.context.is_group_execution_cancelled()) {
          control.stop();
        } else {
          e.item = source.next++;
          try {
            e.payload = source.make(e.item);
          } catch (...) {
            std::lock_guard lock(g.errorMutex);
            if (!g.firstError) g.firstError = std::current_exception();
            g.context.cancel_group_execution();
          }
        }
        tsanRelease();
        return e;
      });
  flow::sender<Envelope>* tail = source.node.get();
  if (options.maxInFlight > 0) {
    source.limiter = std::make_unique<flow::limiter_node<Envelope>>(g.graph, options.maxInFlight);
    flow::make_edge(*source.node, *source.limiter);
    tail = source.limiter.get();
  }
  if (!options.after.empty()) {
    source.startsAfterSteps = true;
    auto starter = std::make_unique<StepNode>(g.graph, [&source](const flow::continue_msg&) {
      source.node->activate();
      return flow::continue_msg();
    });
    for (const Step& s : options.after) {
      if (s.node >= g.steps.size()) throw std::logic_error("flow graph: not a step of this graph");
      flow::make_edge(*g.steps[s.node], *starter);
    }
    g.nodes.push_back(std::move(starter));
  }
  return g.addStream(tail, sourceId);
}

std::size_t FlowGraph::addNode(std::size_t input, std::string name, std::size_t concurrency,
                               Transform body) {
  Impl& g = *impl_;
  const Impl::StreamEnd in = g.stream(input);
  const std::size_t id = g.nameIndex(name);
  const std::size_t source = in.source;
  auto node = std::make_unique<EnvelopeNode>(
      g.graph, concurrency == kUnlimited ? static_cast<std::size_t>(flow::unlimited) : concurrency,
      [&g, id, source, body = std::move(body)](const Envelope& message) {
        Envelope out{message.item, nullptr};
        if (message.payload) {
          g.runBody(id, source, message.item, [&] { out.payload = body(message.payload.get()); });
        }
        return out;
      });
  flow::make_edge(*in.sender, *node);
  flow::sender<Envelope>* sender = node.get();
  g.nodes.push_back(std::move(node));
  return g.addStream(sender, source);
}

void FlowGraph::addSink(std::size_t input, std::string name, std::size_t concurrency,
                        Transform body) {
  Impl& g = *impl_;
  const Impl::StreamEnd in = g.stream(input);
  const std::size_t id = g.nameIndex(name);
  const std::size_t source = in.source;
  auto node = std::make_unique<SinkNode>(
      g.graph, concurrency == kUnlimited ? static_cast<std::size_t>(flow::unlimited) : concurrency,
      [&g, id, source, body = std::move(body)](const Envelope& message) {
        if (message.payload) {
          g.runBody(id, source, message.item, [&] { body(message.payload.get()); });
        }
        return flow::continue_msg();
      });
  flow::make_edge(*in.sender, *node);
  g.endOfStream(*node, source);
  g.nodes.push_back(std::move(node));
}

std::size_t FlowGraph::addSequencer(std::size_t input) {
  Impl& g = *impl_;
  const Impl::StreamEnd in = g.stream(input);
  auto node = std::make_unique<flow::sequencer_node<Envelope>>(
      g.graph, [](const Envelope& message) { return message.item; });
  flow::make_edge(*in.sender, *node);
  flow::sender<Envelope>* sender = node.get();
  g.nodes.push_back(std::move(node));
  return g.addStream(sender, in.source);
}

void FlowGraph::addLanes(std::size_t input, std::string name, std::size_t lanes, Key laneOf,
                         Key positionOf, Transform body) {
  Impl& g = *impl_;
  const Impl::StreamEnd in = g.stream(input);
  const std::size_t id = g.nameIndex(name);
  const std::size_t source = in.source;
  std::vector<flow::sequencer_node<Envelope>*> sequencers;
  auto shared = std::make_shared<Transform>(std::move(body));
  for (std::size_t lane = 0; lane < lanes; ++lane) {
    auto sequencer = std::make_unique<flow::sequencer_node<Envelope>>(
        g.graph, [positionOf](const Envelope& message) {
          tsanAcquire();
          const std::size_t position = positionOf(message.payload.get());
          tsanRelease();
          return position;
        });
    auto serial = std::make_unique<SinkNode>(
        g.graph, flow::serial, [&g, id, source, shared](const Envelope& message) {
          g.runBody(id, source, message.item, [&] { (*shared)(message.payload.get()); });
          return flow::continue_msg();
        });
    flow::make_edge(*sequencer, *serial);
    g.endOfStream(*serial, source);
    sequencers.push_back(sequencer.get());
    g.nodes.push_back(std::move(sequencer));
    g.nodes.push_back(std::move(serial));
  }
  // Routes each message to its lane; a message without payload (its body threw) goes nowhere,
  // its lane then waits for it until the cancelled graph drains.
  auto router = std::make_unique<SinkNode>(
      g.graph, flow::unlimited,
      [&g, laneOf = std::move(laneOf),
       sequencers = std::move(sequencers)](const Envelope& message) {
        if (!message.payload || g.context.is_group_execution_cancelled()) {
          return flow::continue_msg();
        }
        tsanAcquire();
        const std::size_t lane = laneOf(message.payload.get());
        tsanRelease();
        if (lane >= sequencers.size()) {
          std::lock_guard lock(g.errorMutex);
          if (!g.firstError) {
            g.firstError = std::make_exception_ptr(std::logic_error("flow graph: no such lane"));
          }
          g.context.cancel_group_execution();
          return flow::continue_msg();
        }
        sequencers[lane]->try_put(message);
        return flow::continue_msg();
      });
  flow::make_edge(*in.sender, *router);
  g.nodes.push_back(std::move(router));
}

void FlowGraph::run(RunStats* stats) {
  Impl& g = *impl_;
  if (g.ran) throw std::logic_error("flow graph: a graph runs once");
  g.ran = true;
  tsanRelease();
  if (g.hasSteps) g.start.try_put(flow::continue_msg());
  for (const auto& source : g.sources) {
    if (!source->startsAfterSteps) source->node->activate();
  }
  g.graph.wait_for_all();
  tsanAcquire();
  if (g.firstError) std::rethrow_exception(g.firstError);
  // Cancelled from outside (a CancellableRun the graph's context is bound to): work was skipped.
  if (g.context.is_group_execution_cancelled()) throw Cancelled("cancelled");

  if (stats == nullptr) return;
  for (const ThreadTimes& t : g.times) {
    if (t.index < 0) continue;
    for (std::size_t n = 0; n < g.names.size(); ++n) stats->add(g.names[n], t.nameSeconds[n]);
    if (stats->threadBusySeconds.size() <= static_cast<std::size_t>(t.index)) {
      stats->threadBusySeconds.resize(t.index + 1, 0.0);
    }
    stats->threadBusySeconds[t.index] += t.busySeconds;
  }
  for (const auto& source : g.sources) {
    const std::vector<double>& items = source->itemSeconds;
    if (items.empty()) continue;
    if (stats->workItemSeconds.size() < items.size()) stats->workItemSeconds.resize(items.size());
    for (std::size_t i = 0; i < items.size(); ++i) stats->workItemSeconds[i] += items[i];
  }
}

}  // namespace vf
