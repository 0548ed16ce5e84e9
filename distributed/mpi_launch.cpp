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

int launcherRank() {
  for (const char* name : {"OMPI_COMM_WORLD_RANK", "PMIX_RANK", "PMI_RANK", "SLURM_PROCID"}) {
    if (const char* value = std::getenv(name)) return std::atoi(value);
  }
  return 0;
}

bool reportsCommandLineErrors() {
  if (!launchedByMpi()) return true;
  // mpirun A : B runs several command lines (Open MPI's application contexts): each may fail
  // alone, so each reports.
  const char* contexts = std::getenv("OMPI_NUM_APP_CTX");
  if (contexts != nullptr && std::atoi(contexts) > 1) return true;
  return launcherRank() == 0;
}

}  // namespace vf::dist
