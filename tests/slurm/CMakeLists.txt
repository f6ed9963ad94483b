# Tests against a real single-node Slurm (label slurm, run by ./scripts/dev test). The
# fixture `slurm` brings it up with scripts/slurm-local before the first of them and down
# after the last, whatever the outcome (FIXTURES_CLEANUP runs even when tests fail). They
# share one node, so they run one at a time (RESOURCE_LOCK slurm). Needs root, as CI has.
add_test(NAME slurm_up COMMAND ${PROJECT_SOURCE_DIR}/scripts/slurm-local up --shared)
set_tests_properties(slurm_up PROPERTIES FIXTURES_SETUP slurm LABELS slurm TIMEOUT 1000
  RESOURCE_LOCK slurm)
add_test(NAME slurm_down COMMAND ${PROJECT_SOURCE_DIR}/scripts/slurm-local down --shared)
set_tests_properties(slurm_down PROPERTIES FIXTURES_CLEANUP slurm LABELS slurm TIMEOUT 120
  RESOURCE_LOCK slurm)

# basintwin_slurm_test(NAME ...): a basintwin_add_test under label slurm that needs the fixture.
function(basintwin_slurm_test name)
  basintwin_add_test(${name} LABEL slurm TIMEOUT 300 ${ARGN})
  if(TEST ${name})
    set_tests_properties(${name} PROPERTIES FIXTURES_REQUIRED slurm RESOURCE_LOCK slurm)
  endif()
endfunction()

basintwin_slurm_test(slurm_jobs DEPS basintwin::server_slurm)
basintwin_slurm_test(slurm_executor DEPS basintwin::server_slurm basintwin::server_storage
  nlohmann_json::nlohmann_json ARGS --gtest_filter=-*TankRun*)
if(TARGET slurm_executor_test)
  add_dependencies(slurm_executor_test basintwin-server basintwin)
  # The tank run of ranks tasks (OpenFOAM, docs/cfd.md) on its own: minutes on a loaded machine.
  basintwin_add_test_variant(slurm_tank TEST slurm_executor LABEL slurm TIMEOUT 900
    ARGS --gtest_filter=*TankRunIsOneJob*)
  set_tests_properties(slurm_tank PROPERTIES FIXTURES_REQUIRED slurm RESOURCE_LOCK slurm)
  # The coarse 3D tank of the spread F14s (10 s, 2 ranks; issue 17's acceptance): about 4
  # minutes on this loaded 2-core machine, so under soak too (the default run skips it;
  # `ctest -L soak` or `-R slurm_tank3d` runs it, the fixture coming along).
  basintwin_add_test_variant(slurm_tank3d TEST slurm_executor LABEL slurm TIMEOUT 900
    ARGS --gtest_filter=*TankRun3d*)
  set_tests_properties(slurm_tank3d PROPERTIES FIXTURES_REQUIRED slurm RESOURCE_LOCK slurm
    LABELS "slurm;soak")
endif()
basintwin_slurm_test(slurm_backend DEPS basintwin::server_slurm basintwin::server_storage)
