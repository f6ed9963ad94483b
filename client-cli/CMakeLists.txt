# basintwin: the remote CLI (issue 7). It links only the proto library (and CLI11,
# nlohmann-json), never the engine or the server: it is what researchers install on their
# own machines.
basintwin_add_library(basintwin_cli ALIAS cli
  SOURCES app.cpp client.cpp status.cpp options.cpp output.cpp progress.cpp csv.cpp
          decomposition_summary.cpp cases_command.cpp submit_commands.cpp run_commands.cpp
          result_commands.cpp upload_commands.cpp calibration_commands.cpp
          retention_commands.cpp
  DEPS basintwin::proto CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(basintwin_cli PRIVATE BASINTWIN_VERSION="${PROJECT_VERSION}")

add_executable(basintwin main.cpp)
basintwin_target_defaults(basintwin)
target_link_libraries(basintwin PRIVATE basintwin::cli)

basintwin_add_test(cli_format LABEL unit DEPS basintwin::cli)
basintwin_add_test(cli_args LABEL unit DEPS basintwin::cli)
