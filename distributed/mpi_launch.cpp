#include <cstdlib>

#include "distributed/mpi_runtime.h"

namespace vf::dist {

bool launchedByMpi() {
  // Open MPI's mpirun, PMIx launchers, MPICH's hydra and Slurm's srun set these.
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE", "SLURM_NTASKS"}) {
    if (std::getenv(name) != nullptr) return true;
  }
  return false;
}

}  // namespace vf::dist
