# basintwin::body: the 6-DoF rigid body (quaternion attitude, added mass, user damping, RK4).
basintwin_add_library(basintwin_body ALIAS body
  SOURCES rigid_body.cpp
  DEPS Eigen3::Eigen)
basintwin_add_test(rigid_body LABEL unit DEPS basintwin::body)
