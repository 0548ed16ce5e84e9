#pragma once
// The flow-graph runtime: the only engine interface over oneTBB's flow graph (flow_graph.cpp is
// the only file that includes it).
//
// A graph has two kinds of nodes. A step runs its body once, after the steps it depends on: the
// dependency part of a frame (face setup). A stream carries typed messages from a source through
// nodes to sinks: each node's body takes its input message and returns its output message, so the
// state of a tile or a brick travels in its message. Sources hand out their messages as the
// workers take them, as the paper's work queue; a source may wait for steps before it starts.
#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "engine/stats.h"

namespace vf {

class FlowGraph {
 public:
  // Handles to nodes of this graph, for wiring.
  struct Step {
    std::size_t node = 0;
  };
  template <class T>
  struct Stream {
    std::size_t node = 0;
  };

  struct SourceOptions {
    std::vector<Step> after;      // the source starts once these steps have run
    std::size_t maxInFlight = 0;  // messages between the source and the sinks (0: unlimited)
    // Adds each message's summed node time to RunStats::workItemSeconds, indexed by its number
    // at the source (per-tile costs for the bench's scheduling study).
    bool recordItemSeconds = false;
  };

  // Concurrency of a node: at most this many bodies at once; 0 is unlimited, 1 serial.
  static constexpr std::size_t kUnlimited = 0;

  FlowGraph();
  ~FlowGraph();
  FlowGraph(const FlowGraph&) = delete;
  FlowGraph& operator=(const FlowGraph&) = delete;

  // Runs body once after every step in `after` (at the start of the run when empty).
  Step step(std::string name, std::function<void()> body, const std::vector<Step>& after = {});

  // Messages make(0) .. make(count - 1), made one at a time as the successors accept them.
  template <class Make>
  auto source(std::size_t count, Make make) {
    // An overload, not a default argument: SourceOptions' member initializers are not usable in
    // a default argument inside the enclosing class (clang rejects it).
    return source(count, std::move(make), SourceOptions{});
  }
  template <class Make>
  auto source(std::size_t count, Make make, SourceOptions options) {
    using T = std::invoke_result_t<Make&, std::size_t>;
    return Stream<T>{addSource(
        count, [make = std::move(make)](std::size_t i) { return erase(make(i)); },
        std::move(options))};
  }

  // A node that turns each message into another: body(In&) -> Out.
  template <class In, class Body>
  auto map(Stream<In> in, std::string name, std::size_t concurrency, Body body) {
    using Out = std::invoke_result_t<Body&, In&>;
    return Stream<Out>{
        addNode(in.node, std::move(name), concurrency, [body = std::move(body)](void* message) {
          return erase(body(*static_cast<In*>(message)));
        })};
  }

  // The end of a stream: body(In&).
  template <class In, class Body>
  void sink(Stream<In> in, std::string name, std::size_t concurrency, Body body) {
    addSink(in.node, std::move(name), concurrency, [body = std::move(body)](void* message) {
      body(*static_cast<In*>(message));
      return Payload();
    });
  }

  // The same messages, in the order of their numbers at the source.
  template <class T>
  Stream<T> inOrder(Stream<T> in) {
    return Stream<T>{addSequencer(in.node)};
  }

  // `lanes` serial sinks that run in parallel with each other: a message goes to lane
  // laneOf(message) and is delivered there in the order of positionOf(message), which numbers a
  // lane's messages 0, 1, 2, ...; a message waits until every earlier one of its lane has come.
  template <class In, class LaneOf, class PositionOf, class Body>
  void orderedLanes(Stream<In> in, std::string name, std::size_t lanes, LaneOf laneOf,
                    PositionOf positionOf, Body body) {
    addLanes(
        in.node, std::move(name), lanes,
        [laneOf = std::move(laneOf)](const void* m) { return laneOf(*static_cast<const In*>(m)); },
        [positionOf = std::move(positionOf)](const void* m) {
          return positionOf(*static_cast<const In*>(m));
        },
        [body = std::move(body)](void* message) {
          body(*static_cast<In*>(message));
          return Payload();
        });
  }

  // Runs the graph until every message has reached its sink and every step has run (once per
  // graph). Adds each node's summed time to stats->seconds[name] (nodes of one name add up) and
  // per-thread busy time to stats->threadBusySeconds. The first exception thrown by a body
  // cancels the graph and is rethrown here after the graph has drained; a graph cancelled from
  // outside (engine/cancellation.h) throws Cancelled once drained.
  void run(RunStats* stats);

 private:
  using Payload = std::shared_ptr<void>;
  using Transform = std::function<Payload(void* message)>;
  using Key = std::function<std::size_t(const void* message)>;

  template <class T>
  static Payload erase(T&& value) {
    return std::make_shared<std::decay_t<T>>(std::forward<T>(value));
  }

  std::size_t addSource(std::size_t count, std::function<Payload(std::size_t)> make,
                        SourceOptions options);
  std::size_t addNode(std::size_t input, std::string name, std::size_t concurrency, Transform body);
  void addSink(std::size_t input, std::string name, std::size_t concurrency, Transform body);
  std::size_t addSequencer(std::size_t input);
  void addLanes(std::size_t input, std::string name, std::size_t lanes, Key laneOf, Key positionOf,
                Transform body);

  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vf
