# The distributed layer: ranks, compositing across ranks, and the distributed render runtime.
# mpi_runtime.cpp is the one file that includes MPI; without VF_MPI, mpi_absent.cpp stands in
# (a run under a launcher is then refused, a run without one renders on one node).
set(VF_DISTRIBUTED_SOURCES communicator.cpp compositor.cpp data_mode.cpp image_mode.cpp
                           mesh_data_mode.cpp mesh_partition.cpp
                           kd_split.cpp mpi_launch.cpp rank_render.cpp
                           virtual_ranks.cpp)
if(VF_MPI)
  list(APPEND VF_DISTRIBUTED_SOURCES mpi_runtime.cpp)
else()
  list(APPEND VF_DISTRIBUTED_SOURCES mpi_absent.cpp)
endif()
list(TRANSFORM VF_DISTRIBUTED_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
add_library(vf_distributed STATIC ${VF_DISTRIBUTED_SOURCES})
target_link_libraries(vf_distributed PUBLIC vf_passes vf_datasets vf_engine Threads::Threads)
if(VF_MPI)
  target_link_libraries(vf_distributed PRIVATE MPI::MPI_CXX)
endif()
vf_target_defaults(vf_distributed)
