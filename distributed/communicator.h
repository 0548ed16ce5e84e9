#pragma once
// The message layer the distributed renderer and its compositors talk through: point-to-point
// messages of bytes between ranks, with the few collectives built on them. Two implementations:
// MPI ranks (mpi_runtime.cpp, the one file that includes MPI) and in-memory virtual ranks, one
// thread each, for tests (virtual_ranks.h). Only one thread of a rank calls a Communicator
// (MPI_THREAD_FUNNELED).
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <exception>
#include <new>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "engine/error.h"

namespace vf::dist {

using Bytes = std::vector<std::byte>;

// What one rank sent and how long it waited for messages, for --stats.
struct Traffic {
  std::int64_t bytesSent = 0;
  std::int64_t messagesSent = 0;
  double waitSeconds = 0.0;  // blocked in receive()
};

class Communicator {
 public:
  virtual ~Communicator() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;

  // Starts sending and returns at once; the message is delivered whether or not the receiver is
  // receiving yet. Messages from one rank to another with one tag arrive in the order sent.
  void send(int to, int tag, Bytes message);
  // Blocks until the next message from `from` with `tag` has arrived.
  Bytes receive(int from, int tag);
  // Waits until every message this rank has sent has left its buffers.
  virtual void flush() = 0;

  const Traffic& traffic() const { return traffic_; }

 protected:
  virtual void sendBytes(int to, int tag, Bytes message) = 0;
  virtual Bytes receiveBytes(int from, int tag) = 0;

 private:
  Traffic traffic_;
};

// Tags of the message kinds, so that the phases of a run never take each other's messages.
enum Tag : int {
  kTagCollective = 1,
  kTagParts = 2,     // exact: sub-image parts to strip owners
  kTagStrips = 3,    // finished strips to rank 0
  kTagPipeline = 4,  // sepia: strips travelling through the ranks
  kTagData = 5,      // data mode: a rank's box of voxels
  kTagTiles = 6,     // image mode: rendered tiles to rank 0
  kTagCells = 20,    // mesh data mode: cells sent to the ranks whose boxes they meet
};

// Appends plain values and arrays to a message.
class ByteWriter {
 public:
  template <class T>
  void put(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    const std::size_t at = bytes_.size();
    bytes_.resize(at + sizeof(T));
    std::memcpy(bytes_.data() + at, &value, sizeof(T));
  }
  template <class T>
  void putArray(const T* values, std::size_t count) {
    static_assert(std::is_trivially_copyable_v<T>);
    put<std::uint64_t>(count);
    const std::size_t at = bytes_.size();
    bytes_.resize(at + count * sizeof(T));
    if (count > 0) std::memcpy(bytes_.data() + at, values, count * sizeof(T));
  }
  // Values without a count (the reader knows how many).
  template <class T>
  void putRaw(const T* values, std::size_t count) {
    static_assert(std::is_trivially_copyable_v<T>);
    const std::size_t at = bytes_.size();
    bytes_.resize(at + count * sizeof(T));
    if (count > 0) std::memcpy(bytes_.data() + at, values, count * sizeof(T));
  }
  void putString(const std::string& s) { putArray(s.data(), s.size()); }
  Bytes take() { return std::move(bytes_); }

 private:
  Bytes bytes_;
};

// Reads what a ByteWriter wrote, in the same order; a short message is a logic error and throws.
class ByteReader {
 public:
  explicit ByteReader(const Bytes& bytes) : bytes_(bytes) {}
  template <class T>
  T get() {
    static_assert(std::is_trivially_copyable_v<T>);
    T value;
    need(sizeof(T));
    std::memcpy(&value, bytes_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return value;
  }
  template <class T>
  std::vector<T> getArray() {
    const std::uint64_t count = get<std::uint64_t>();
    need(count * sizeof(T));
    std::vector<T> out(count);
    if (count > 0) std::memcpy(out.data(), bytes_.data() + at_, count * sizeof(T));
    at_ += count * sizeof(T);
    return out;
  }
  // Copies `count` values into out (which holds them).
  template <class T>
  void getInto(T* out, std::size_t count) {
    need(count * sizeof(T));
    if (count > 0) std::memcpy(out, bytes_.data() + at_, count * sizeof(T));
    at_ += count * sizeof(T);
  }
  std::string getString() {
    const std::vector<char> chars = getArray<char>();
    return std::string(chars.begin(), chars.end());
  }
  bool done() const { return at_ == bytes_.size(); }

 private:
  void need(std::size_t n) const;
  const Bytes& bytes_;
  std::size_t at_ = 0;
};

// Collectives over send/receive (every rank calls them in the same sequence).
// Rank 0 gets every rank's message in rank order; the others get an empty list.
std::vector<Bytes> gatherToRoot(Communicator& comm, Bytes mine);
// Every rank gets rank 0's message.
Bytes broadcastFromRoot(Communicator& comm, Bytes rootMessage);
// Every rank gets every rank's message, in rank order.
std::vector<Bytes> allGather(Communicator& comm, Bytes mine);

// The error check after a phase: every rank passes its own failure (empty: it succeeded). If any
// rank failed, every rank throws RankFailure naming the first failed rank, the phase and the
// cause; rank 0's is the one to print (reportHere), so that a failure is reported once.
class RankFailure : public std::runtime_error {
 public:
  RankFailure(const std::string& message, bool reportHere, bool usage)
      : std::runtime_error(message), reportHere_(reportHere), usage_(usage) {}
  bool reportHere() const { return reportHere_; }
  bool usageError() const { return usage_; }  // the cause was a vf::UsageError (exit code 2)

 private:
  bool reportHere_;
  bool usage_;
};

struct PhaseOutcome {
  std::string error;   // empty: this rank's phase succeeded
  bool usage = false;  // the error was a usage error
};
void checkPhase(Communicator& comm, const std::string& phase, const PhaseOutcome& mine);

// Runs `body` and turns any exception it throws into this rank's PhaseOutcome, then checks the
// phase on every rank (checkPhase).
template <class F>
void runPhase(Communicator& comm, const std::string& phase, F&& body) {
  PhaseOutcome outcome;
  try {
    body();
  } catch (const RankFailure&) {
    throw;  // already agreed by every rank
  } catch (const UsageError& e) {
    outcome = {e.what(), true};
  } catch (const std::bad_alloc&) {
    outcome = {"out of memory", false};
  } catch (const std::exception& e) {
    outcome = {e.what(), false};
  }
  checkPhase(comm, phase, outcome);
}

// A 64-bit FNV-1a hash (of the scene and options every rank must agree on).
std::uint64_t fnv1a(const std::string& text);

}  // namespace vf::dist
