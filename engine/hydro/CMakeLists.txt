# basintwin::hydro: Morison members and heave plates, nonlinear hydrostatics, added mass.
basintwin_add_library(basintwin_hydro ALIAS hydro
  SOURCES members.cpp morison.cpp
  DEPS basintwin::body basintwin::waves Eigen3::Eigen)
basintwin_add_test(morison LABEL unit DEPS basintwin::hydro)
