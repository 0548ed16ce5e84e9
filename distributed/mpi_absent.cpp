// Stands in for mpi_runtime.cpp in a build without MPI (VF_MPI=OFF).
#include "distributed/mpi_runtime.h"
#include "engine/error.h"

namespace vf::dist {

std::unique_ptr<RankRuntime> startMpiRanks() {
  throw UsageError(
      "--distribute under an MPI launcher: this volflow was built without MPI (configure with "
      "-DVF_MPI=ON and libopenmpi-dev installed)");
}

}  // namespace vf::dist
