# basintwin::waves: linear and second-order wave kinematics (docs/waves.md).
basintwin_add_library(basintwin_waves ALIAS waves
  SOURCES dispersion.cpp basin.cpp spectrum.cpp focused_group.cpp wavemaker.cpp
          second_order.cpp kinematics.cpp wave_field.cpp record_components.cpp sincos.cpp
          interrupt.cpp
  DEPS Eigen3::Eigen)

basintwin_add_test(dispersion LABEL unit DEPS basintwin::waves)
basintwin_add_test(sincos LABEL unit DEPS basintwin::waves)
basintwin_add_test(second_order LABEL unit DEPS basintwin::waves)
basintwin_add_test(spectrum LABEL unit DEPS basintwin::waves)
basintwin_add_test(wavemaker LABEL unit DEPS basintwin::waves)
basintwin_add_test(focused_group LABEL unit DEPS basintwin::waves)
basintwin_add_test(wave_field LABEL unit DEPS basintwin::waves)
basintwin_add_test(free_wave_lattice LABEL unit DEPS basintwin::waves)
basintwin_add_test(record_components LABEL unit DEPS basintwin::waves)
