// The MPI communicator: the only file that includes MPI. Sends are non-blocking (MPI_Isend) and
// their buffers live until flush(); a message larger than one MPI count is sent in chunks.
#include <mpi.h>

#include <climits>
#include <cstdio>
#include <deque>
#include <iostream>

#include "distributed/mpi_runtime.h"
#include "engine/error.h"

namespace vf::dist {
namespace {

// Largest physical message; a logical message is its 8-byte length followed by the payload, cut
// into chunks of at most this many bytes, all with the message's tag (MPI keeps their order).
constexpr std::size_t kChunkBytes = std::size_t{1} << 30;

class MpiCommunicator final : public Communicator {
 public:
  MpiCommunicator() {
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
  }
  ~MpiCommunicator() override { flush(); }

  int rank() const override { return rank_; }
  int size() const override { return size_; }

  void flush() override {
    for (Pending& p : pending_) MPI_Wait(&p.request, MPI_STATUS_IGNORE);
    pending_.clear();
  }

 protected:
  void sendBytes(int to, int tag, Bytes message) override {
    dropCompleted();
    Bytes framed(sizeof(std::uint64_t) + message.size());
    const std::uint64_t length = message.size();
    std::memcpy(framed.data(), &length, sizeof length);
    if (!message.empty()) {
      std::memcpy(framed.data() + sizeof length, message.data(), message.size());
    }
    message = Bytes();
    pending_.push_back(Pending{std::move(framed), {}});
    Bytes& bytes = pending_.back().bytes;
    // Every chunk but the last goes out synchronously (large messages only); the last one (the
    // only one for most messages) is non-blocking.
    std::size_t at = 0;
    while (bytes.size() - at > kChunkBytes) {
      MPI_Send(bytes.data() + at, static_cast<int>(kChunkBytes), MPI_BYTE, to, tag, MPI_COMM_WORLD);
      at += kChunkBytes;
    }
    MPI_Isend(bytes.data() + at, static_cast<int>(bytes.size() - at), MPI_BYTE, to, tag,
              MPI_COMM_WORLD, &pending_.back().request);
  }

  Bytes receiveBytes(int from, int tag) override {
    Bytes first = receiveChunk(from, tag);
    std::uint64_t length = 0;
    if (first.size() < sizeof length)
      throw std::logic_error("distributed: a message without length");
    std::memcpy(&length, first.data(), sizeof length);
    Bytes message(length);
    std::size_t have = first.size() - sizeof length;
    if (have > 0) std::memcpy(message.data(), first.data() + sizeof length, have);
    first = Bytes();
    while (have < length) {
      const Bytes chunk = receiveChunk(from, tag);
      std::memcpy(message.data() + have, chunk.data(), chunk.size());
      have += chunk.size();
    }
    return message;
  }

 private:
  struct Pending {
    Bytes bytes;
    MPI_Request request;
  };

  Bytes receiveChunk(int from, int tag) {
    MPI_Status status;
    MPI_Probe(from, tag, MPI_COMM_WORLD, &status);
    int count = 0;
    MPI_Get_count(&status, MPI_BYTE, &count);
    Bytes chunk(static_cast<std::size_t>(count));
    MPI_Recv(chunk.data(), count, MPI_BYTE, from, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    return chunk;
  }

  // Frees the buffers of the sends that have completed, oldest first.
  void dropCompleted() {
    while (!pending_.empty()) {
      int done = 0;
      MPI_Test(&pending_.front().request, &done, MPI_STATUS_IGNORE);
      if (!done) break;
      pending_.pop_front();
    }
  }

  int rank_ = 0;
  int size_ = 1;
  std::deque<Pending> pending_;  // a deque keeps each buffer in place while MPI reads it
};

class MpiRanks final : public RankRuntime {
 public:
  MpiRanks() {
    int provided = MPI_THREAD_SINGLE;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
    if (provided < MPI_THREAD_FUNNELED) {
      MPI_Finalize();
      throw UsageError("MPI does not provide MPI_THREAD_FUNNELED");
    }
    world_ = std::make_unique<MpiCommunicator>();
  }
  ~MpiRanks() override {
    world_.reset();
    MPI_Finalize();
  }

  Communicator& world() override { return *world_; }

  [[noreturn]] void abort(const std::string& message, int exitCode) override {
    std::cerr << "volflow: error: " << message << "\n" << std::flush;
    MPI_Abort(MPI_COMM_WORLD, exitCode);
    std::_Exit(exitCode);
  }

 private:
  std::unique_ptr<MpiCommunicator> world_;
};

}  // namespace

std::unique_ptr<RankRuntime> startMpiRanks() {
  return std::make_unique<MpiRanks>();
}

}  // namespace vf::dist
