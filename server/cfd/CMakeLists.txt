# basintwin::server_cfd: the OpenFOAM tank's runner (child processes, gauge histories to
# channels), used by the engine adapter for cases with solver "openfoam" (docs/cfd.md).
basintwin_add_library(basintwin_server_cfd ALIAS server_cfd
  SOURCES tank_runner.cpp
  DEPS basintwin::cfd basintwin::server_common basintwin::server_core)

basintwin_add_test(tank_runner LABEL unit DEPS basintwin::server_cfd)
