#include "distributed/communicator.h"

#include "engine/stats.h"

namespace vf::dist {

void Communicator::send(int to, int tag, Bytes message) {
  traffic_.bytesSent += static_cast<std::int64_t>(message.size());
  traffic_.messagesSent += 1;
  sendBytes(to, tag, std::move(message));
}

Bytes Communicator::receive(int from, int tag) {
  const Stopwatch watch;
  Bytes message = receiveBytes(from, tag);
  traffic_.waitSeconds += watch.seconds();
  return message;
}

void ByteReader::need(std::size_t n) const {
  if (n > bytes_.size() - at_) {
    throw std::logic_error("distributed: a message is shorter than its contents say");
  }
}

std::vector<Bytes> gatherToRoot(Communicator& comm, Bytes mine) {
  std::vector<Bytes> all;
  if (comm.rank() != 0) {
    comm.send(0, kTagCollective, std::move(mine));
    return all;
  }
  all.resize(static_cast<std::size_t>(comm.size()));
  all[0] = std::move(mine);
  for (int r = 1; r < comm.size(); ++r) {
    all[static_cast<std::size_t>(r)] = comm.receive(r, kTagCollective);
  }
  return all;
}

Bytes broadcastFromRoot(Communicator& comm, Bytes rootMessage) {
  if (comm.rank() != 0) return comm.receive(0, kTagCollective);
  for (int r = 1; r < comm.size(); ++r) comm.send(r, kTagCollective, rootMessage);
  return rootMessage;
}

std::vector<Bytes> allGather(Communicator& comm, Bytes mine) {
  const std::vector<Bytes> gathered = gatherToRoot(comm, std::move(mine));
  ByteWriter writer;
  for (const Bytes& b : gathered) writer.putArray(b.data(), b.size());
  const Bytes joined = broadcastFromRoot(comm, writer.take());
  ByteReader reader(joined);
  std::vector<Bytes> all;
  for (int r = 0; r < comm.size(); ++r) all.push_back(reader.getArray<std::byte>());
  return all;
}

void checkPhase(Communicator& comm, const std::string& phase, const PhaseOutcome& mine) {
  ByteWriter writer;
  writer.put<std::uint8_t>(mine.error.empty() ? 0 : 1);
  writer.put<std::uint8_t>(mine.usage ? 1 : 0);
  writer.putString(mine.error);
  const std::vector<Bytes> all = allGather(comm, writer.take());
  for (int r = 0; r < comm.size(); ++r) {
    ByteReader reader(all[static_cast<std::size_t>(r)]);
    const bool failed = reader.get<std::uint8_t>() != 0;
    const bool usage = reader.get<std::uint8_t>() != 0;
    const std::string error = reader.getString();
    if (!failed) continue;
    int others = 0;
    for (int q = r + 1; q < comm.size(); ++q) {
      ByteReader rest(all[static_cast<std::size_t>(q)]);
      others += rest.get<std::uint8_t>() != 0 ? 1 : 0;
    }
    std::string message = "rank " + std::to_string(r) + " of " + std::to_string(comm.size()) +
                          " failed in " + phase + ": " + error;
    if (others > 0) message += " (and " + std::to_string(others) + " more ranks failed)";
    throw RankFailure(message, comm.rank() == 0, usage);
  }
}

std::uint64_t fnv1a(const std::string& text) {
  std::uint64_t h = 14695981039346656037ull;
  for (const char c : text) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  return h;
}

}  // namespace vf::dist
