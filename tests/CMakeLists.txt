# Integration, end-to-end and browser tests. Unit tests sit beside the code they test.
add_subdirectory(integration)
add_subdirectory(reliability)
add_subdirectory(browser)
add_subdirectory(slurm)
add_subdirectory(workers)
add_subdirectory(mooring)
