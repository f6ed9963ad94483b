# basintwin::server_slurm: the Slurm command-line client (sbatch, squeue, scontrol, scancel,
# sinfo run from argument vectors with timeouts), the job-state mapping, and the Slurm run
# executor (docs/slurm.md).
basintwin_add_library(basintwin_server_slurm ALIAS server_slurm
  SOURCES command.cpp job_state.cpp slurm_client.cpp slurm_executor.cpp
  DEPS basintwin::server_common basintwin::server_executor basintwin::server_storage Threads::Threads)

basintwin_add_test(slurm_client LABEL unit DEPS basintwin::server_slurm)
