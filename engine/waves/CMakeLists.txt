# basintwin::waves: linear and second-order wave kinematics (DESIGN.md section 3).
basintwin_add_library(basintwin_waves ALIAS waves
  SOURCES dispersion.cpp
  DEPS Eigen3::Eigen)

basintwin_add_test(dispersion LABEL unit DEPS basintwin::waves)
