# basintwin::sim: a case's run, from the case spec to sampled channels (docs/development.md).
basintwin_add_library(basintwin_sim ALIAS sim
  SOURCES run.cpp wave_run.cpp floater_run.cpp prescribed_motion.cpp driver_run.cpp mooring_stiffness.cpp
          run_cost.cpp
  DEPS basintwin::waves basintwin::cases basintwin::floaters basintwin::hydro basintwin::body basintwin::mooring)
target_compile_definitions(basintwin_sim PRIVATE BASINTWIN_VERSION="${PROJECT_VERSION}")

basintwin_add_test(wave_run LABEL unit DEPS basintwin::sim)
basintwin_add_test(wave_only_findings LABEL unit DEPS basintwin::sim basintwin::analysis)
basintwin_add_test(floater_run LABEL unit DEPS basintwin::sim basintwin::analysis)
basintwin_add_test(paper_comparison LABEL unit DEPS basintwin::sim basintwin::analysis)
basintwin_add_test(driver_run LABEL unit DEPS basintwin::sim)
basintwin_add_test(mooring_stiffness LABEL unit DEPS basintwin::sim)
basintwin_add_test(run_cost LABEL unit DEPS basintwin::sim)
