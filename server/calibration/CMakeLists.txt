# basintwin::calibration: fits a floater's uncertain parameters to measured records and
# features with Ceres Solver (docs/calibration.md). Ceres stays here: the engine depends on
# Eigen and the standard library only.
find_package(Ceres REQUIRED)
basintwin_add_library(basintwin_calibration ALIAS calibration
  SOURCES param_path.cpp spec.cpp calibrate.cpp floater_folder.cpp
  DEPS basintwin::engine basintwin::floaters basintwin::io nlohmann_json::nlohmann_json)
target_link_libraries(basintwin_calibration PRIVATE Ceres::ceres)
basintwin_add_test(calibration_spec LABEL unit DEPS basintwin::calibration)
basintwin_add_test(calibration_fit LABEL unit TIMEOUT 300 DEPS basintwin::calibration)
basintwin_add_test(calibration_soak LABEL soak TIMEOUT 1800 DEPS basintwin::calibration)
# The calibrated TetraSub showcase (docs/calibration.md): tens of minutes, skipped by default.
basintwin_add_test(calibration_showcase LABEL soak TIMEOUT 5400 DEPS basintwin::calibration)
