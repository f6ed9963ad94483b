// Runs a case in the OpenFOAM numerical wave tank (docs/cfd.md): writes the tank the
// generator (engine/cfd) makes into a work directory of its own, runs blockMesh, topoSet,
// setFields, decomposePar and interIsoFoam (under mpirun with ranks > 1) as child processes,
// and turns the gauge histories into the run's channels on the case's output grid.
//
// OpenFOAM is a separate GPL program: it is run, never linked. Every child runs in a process
// group of its own; a cancel or the run-time limit (RunContext::cancelled) kills the group,
// and any process left with its working directory in the tank (an MPI rank) is killed too.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "engine/cases/case_spec.hpp"
#include "engine/cfd/tank.hpp"
#include "server/core/interfaces.hpp"

namespace basintwin::server::cfd {

struct TankRunOptions {
  // Where the programs are looked up (PATH when empty) and the OpenFOAM installation
  // (WM_PROJECT_DIR; /usr/share/openfoam, the Debian package, when empty and unset).
  std::string openfoam_dir;
  // How often the children are polled (progress, cancel) [ms].
  int poll_ms = 100;
  // Keep the work directory after a successful run too (the solver's logs are always kept).
  bool keep_work_dir = false;
};

// The solver's command: interIsoFoam, or with ranks > 1 `mpirun -np N ... interIsoFoam
// -parallel`; inside a Slurm job with at least N tasks (a tank run's job under the Slurm
// backend, docs/slurm.md) mpirun takes the job's allocation, elsewhere it may oversubscribe
// the machine's cores. `slurm_tasks` is the job's SLURM_NTASKS (0 outside a job).
std::vector<std::string> solver_command(int ranks, int slurm_tasks, bool root);
// SLURM_NTASKS when SLURM_JOB_ID is set too, else 0.
int slurm_tasks_from_environment();

// The work directory of a run: <root>/run-<id> (root: context.work_root, or
// <temp>/basintwin-cfd when empty; a run without an id gets run-p<pid>-<n>).
std::filesystem::path tank_work_dir(const RunContext& context);

// Runs the case (solver "openfoam"). Progress is the solver's time over the duration.
// Throws std::runtime_error with the reason (a program's exit status and the last lines of
// its log, FOAM FATAL, a collapsed time step) and where the work directory was kept; a
// cancelled run throws after every child is gone. On success the work directory is
// removed (its log.* files are moved to <root>/logs/run-<id>/).
RunOutput run_tank(const cases::CaseSpec& spec, const RunContext& context,
                   const TankRunOptions& options = {});

// "OpenFOAM v1912 interIsoFoam, moving flap, M40H4, 2 ranks": what the server's log says
// of a tank run (the emulated flap says "(fallback)", a 3D tank "3D, ").
std::string tank_description(const cases::CaseSpec& spec);
// The mesh's cells per direction: "87 x 36" (x by z), in 3D "23 x 19 x 20" (x by y by z).
std::string tank_cells_text(const basintwin::cfd::TankLayout& layout);

}  // namespace basintwin::server::cfd
