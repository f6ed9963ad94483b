# basintwin-server: the long-running service (serve) and its offline tools
# (simulate, decompose, cases, mooring-stiffness, calibrate), all in one binary.
add_subdirectory(common)
add_subdirectory(storage)
add_subdirectory(net)
add_subdirectory(core)
add_subdirectory(executor)
add_subdirectory(slurm)
add_subdirectory(grpc)
add_subdirectory(http)
# serve (in server_grpc) starts the HTTP gateway, which uses server_grpc's convert functions.
target_link_libraries(basintwin_server_grpc PUBLIC basintwin::server_http)
add_subdirectory(cfd)
add_subdirectory(bridge)
add_subdirectory(calibration)
add_executable(basintwin-server main.cpp offline/commands.cpp
  offline/cases_command.cpp offline/simulate_command.cpp offline/decompose_command.cpp
  offline/mooring_stiffness_command.cpp offline/calibrate_command.cpp offline/tank_command.cpp)
basintwin_target_defaults(basintwin-server)
target_include_directories(basintwin-server PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(basintwin-server PRIVATE BASINTWIN_VERSION="${PROJECT_VERSION}")
target_link_libraries(basintwin-server PRIVATE basintwin::engine basintwin::proto CLI11::CLI11)
target_link_libraries(basintwin-server PRIVATE basintwin::analysis basintwin::io basintwin::server_bridge
  basintwin::calibration basintwin::server_cfd nlohmann_json::nlohmann_json)
