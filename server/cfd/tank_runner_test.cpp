// The tank runner's solver command (docs/cfd.md, "How the server runs it"; docs/slurm.md):
// one rank is interIsoFoam alone; more ranks run under mpirun, which may oversubscribe the
// machine's cores outside a Slurm job but takes the job's allocation inside one that has
// enough tasks.
#include "server/cfd/tank_runner.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <string>
#include <vector>

namespace basintwin::server::cfd {
namespace {

bool has(const std::vector<std::string>& argv, const std::string& arg) {
  return std::find(argv.begin(), argv.end(), arg) != argv.end();
}

TEST(TankSolverCommand, OneRankIsTheSolverAlone) {
  EXPECT_EQ(solver_command(1, 0, false), std::vector<std::string>{"interIsoFoam"});
  EXPECT_EQ(solver_command(1, 8, true), std::vector<std::string>{"interIsoFoam"});
}

TEST(TankSolverCommand, OutsideSlurmMpirunMayOversubscribe) {
  const auto argv = solver_command(2, 0, false);
  const std::vector<std::string> expected{"mpirun",          "-np",          "2",
                                          "--oversubscribe", "interIsoFoam", "-parallel"};
  EXPECT_EQ(argv, expected);
  EXPECT_TRUE(has(solver_command(2, 0, true), "--allow-run-as-root"));
}

TEST(TankSolverCommand, InsideAJobOfEnoughTasksMpirunTakesItsAllocation) {
  const auto argv = solver_command(4, 4, false);
  const std::vector<std::string> expected{"mpirun", "-np", "4", "interIsoFoam", "-parallel"};
  EXPECT_EQ(argv, expected);
  EXPECT_FALSE(has(solver_command(2, 8, true), "--oversubscribe"));
  // A job of fewer tasks than ranks (a job submitted by hand): as outside a job.
  EXPECT_TRUE(has(solver_command(4, 2, false), "--oversubscribe"));
}

TEST(TankSolverCommand, SlurmTasksComeFromTheJobsEnvironment) {
  ::unsetenv("SLURM_JOB_ID");
  ::setenv("SLURM_NTASKS", "4", 1);
  EXPECT_EQ(slurm_tasks_from_environment(), 0) << "SLURM_NTASKS without a job";
  ::setenv("SLURM_JOB_ID", "17", 1);
  EXPECT_EQ(slurm_tasks_from_environment(), 4);
  ::setenv("SLURM_NTASKS", "four", 1);
  EXPECT_EQ(slurm_tasks_from_environment(), 0);
  ::setenv("SLURM_NTASKS", "0", 1);
  EXPECT_EQ(slurm_tasks_from_environment(), 0);
  ::unsetenv("SLURM_NTASKS");
  EXPECT_EQ(slurm_tasks_from_environment(), 0);
  ::unsetenv("SLURM_JOB_ID");
}

}  // namespace
}  // namespace basintwin::server::cfd
