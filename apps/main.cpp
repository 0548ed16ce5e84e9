// The `volflow` command: the one place that parses the command line and reports errors.
#include <exception>
#include <iostream>
#include <string>

#include "apps/commands.h"
#include "distributed/communicator.h"
#include "distributed/mpi_runtime.h"
#include "engine/error.h"

namespace {

// One write per message: under mpirun the launcher's own messages share the stream, and a
// message written in pieces can be split by them.
void report(const char* prefix, const char* message) {
  std::cerr << (std::string("volflow: ") + prefix + message + "\n") << std::flush;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App root{"volflow: exact, parallel CPU volume rendering of tetrahedral meshes and volumes"};
  root.require_subcommand(1);
  vf::app::addRenderCommand(root);
  vf::app::addCompareCommand(root);
  vf::app::addInfoCommand(root);
  vf::app::addMeshCommand(root);
  vf::app::addBenchCommand(root);
  // Under mpirun every rank runs the same command line on the same files and fails alike before
  // the ranks meet: rank 0 alone prints those errors and the help (a failure once the ranks have
  // met is a RankFailure, printed by rank 0 for every rank).
  const bool reportsCommandLine = vf::dist::reportsCommandLineErrors();
  try {
    root.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return reportsCommandLine ? root.exit(e) : 0;
  } catch (const CLI::CallForAllHelp& e) {
    return reportsCommandLine ? root.exit(e) : 0;
  } catch (const CLI::ParseError& e) {
    if (reportsCommandLine) root.exit(e);
    return 2;
  } catch (const vf::dist::RankFailure& e) {
    // Every rank of a distributed run gets it; rank 0 alone prints it.
    if (e.reportHere()) report("error: ", e.what());
    return e.usageError() ? 2 : 1;
  } catch (const vf::UsageError& e) {
    if (reportsCommandLine) report("usage error: ", e.what());
    return 2;
  } catch (const vf::DataError& e) {
    if (reportsCommandLine) report("error: ", e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    if (reportsCommandLine) report("error: ", "out of memory");
    return 1;
  } catch (const std::exception& e) {
    if (reportsCommandLine) report("error: ", e.what());
    return 1;
  }
  return 0;
}
