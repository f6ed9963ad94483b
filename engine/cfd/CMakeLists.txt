# basintwin::tank: the OpenFOAM numerical wave tank as text (no dependencies; it links no
# OpenFOAM). basintwin::cfd: a case's tank, driven by the engine's paddle signal.
basintwin_add_library(basintwin_tank ALIAS tank SOURCES tank.cpp)
basintwin_add_library(basintwin_cfd ALIAS cfd
  SOURCES case_tank.cpp
  DEPS basintwin::tank basintwin::cases basintwin::sim basintwin::waves)

basintwin_add_test(tank LABEL unit DEPS basintwin::cfd)
