# basintwin::mooring: lumped-mass mooring lines with series springs, static equilibrium,
# the analytic elastic catenary and the mooring stiffness matrix (docs/mooring.md).
basintwin_add_library(basintwin_mooring ALIAS mooring
  SOURCES catenary.cpp line.cpp mooring.cpp
  DEPS Eigen3::Eigen)
basintwin_add_test(catenary LABEL unit DEPS basintwin::mooring)
basintwin_add_test(line LABEL unit DEPS basintwin::mooring)
basintwin_add_test(mooring LABEL unit DEPS basintwin::mooring)
