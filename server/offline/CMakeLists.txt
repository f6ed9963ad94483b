# basintwin::server_offline: the binary's offline tools (simulate, decompose, cases,
# mooring-stiffness, calibrate, tank), which run the engine on files without a server.
basintwin_add_library(basintwin_server_offline ALIAS server_offline
  SOURCES commands.cpp cases_command.cpp simulate_command.cpp decompose_command.cpp
          mooring_stiffness_command.cpp calibrate_command.cpp tank_command.cpp
  DEPS basintwin::engine basintwin::analysis basintwin::io basintwin::server_bridge
       basintwin::calibration basintwin::server_cfd nlohmann_json::nlohmann_json CLI11::CLI11)
