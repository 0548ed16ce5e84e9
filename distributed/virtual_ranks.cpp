#include "distributed/virtual_ranks.h"

#include <condition_variable>
#include <deque>
#include <exception>
#include <map>
#include <memory>
#include <mutex>
#include <thread>
#include <tuple>
#include <vector>

namespace vf::dist {
namespace {

// Every undelivered message of the run, by (to, from, tag), each queue in send order.
class Mailboxes {
 public:
  void put(int from, int to, int tag, Bytes message) {
    {
      const std::lock_guard lock(mutex_);
      queues_[{to, from, tag}].push_back(std::move(message));
    }
    arrived_.notify_all();
  }

  Bytes take(int to, int from, int tag) {
    std::unique_lock lock(mutex_);
    auto& queue = queues_[{to, from, tag}];
    arrived_.wait(lock, [&] { return !queue.empty(); });
    Bytes message = std::move(queue.front());
    queue.pop_front();
    return message;
  }

 private:
  std::mutex mutex_;
  std::condition_variable arrived_;
  std::map<std::tuple<int, int, int>, std::deque<Bytes>> queues_;
};

class VirtualCommunicator final : public Communicator {
 public:
  VirtualCommunicator(Mailboxes& boxes, int rank, int size)
      : boxes_(boxes), rank_(rank), size_(size) {}
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  void flush() override {}

 protected:
  void sendBytes(int to, int tag, Bytes message) override {
    boxes_.put(rank_, to, tag, std::move(message));
  }
  Bytes receiveBytes(int from, int tag) override { return boxes_.take(rank_, from, tag); }

 private:
  Mailboxes& boxes_;
  int rank_;
  int size_;
};

}  // namespace

void runVirtualRanks(int ranks, const std::function<void(Communicator&)>& body) {
  Mailboxes boxes;
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(ranks));
  std::vector<std::thread> threads;
  for (int r = 0; r < ranks; ++r) {
    threads.emplace_back([&, r] {
      VirtualCommunicator comm(boxes, r, ranks);
      try {
        body(comm);
      } catch (...) {
        errors[static_cast<std::size_t>(r)] = std::current_exception();
      }
    });
  }
  for (std::thread& t : threads) t.join();
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

}  // namespace vf::dist
