#pragma once
// The MPI ranks of a distributed run. mpi_runtime.cpp is the only file that includes MPI;
// without VF_MPI, mpi_absent.cpp refuses to start ranks.
#include <memory>
#include <string>

#include "distributed/communicator.h"

namespace vf::dist {

// True when an MPI launcher (mpirun, mpiexec, srun) started this process: it then has ranks to
// talk to. Without one, a distributed render is the single-node render.
bool launchedByMpi();
// The rank the launcher gave this process (0 without one).
int launcherRank();
// Whether this process prints an error raised before the ranks meet (a bad flag or option, a
// scene that does not parse; also help): every rank of `mpirun -np N volflow ...` has the same
// command line and the same files and fails alike, so rank 0 alone prints it, while every rank
// still exits non-zero. With several command lines (mpirun A : B) every rank prints its own.
bool reportsCommandLineErrors();

// MPI for as long as it lives: MPI_Init_thread with MPI_THREAD_FUNNELED (only the thread that
// created it talks to MPI; oneTBB's workers never do), MPI_Finalize at the end.
class RankRuntime {
 public:
  virtual ~RankRuntime() = default;
  virtual Communicator& world() = 0;
  // The last resort when ranks can no longer agree (a failure in the middle of an exchange):
  // prints the message and ends every rank of the job with the exit code.
  [[noreturn]] virtual void abort(const std::string& message, int exitCode) = 0;
};

// Throws UsageError when MPI is not built in or does not give FUNNELED threading.
std::unique_ptr<RankRuntime> startMpiRanks();

}  // namespace vf::dist
