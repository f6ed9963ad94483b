# server/app: the composition root, and the only room that links the transports (gRPC and
# HTTP), the engine's bridge and the run backends together: `serve` (the service), `worker`
# (a remote run worker), the binary's main, and the test bed (serve over the core's test
# doubles, for integration tests).
basintwin_add_library(basintwin_server_app ALIAS server_app
  SOURCES serve_command.cpp worker_command.cpp
  DEPS basintwin::server_grpc basintwin::server_http basintwin::server_executor
       basintwin::server_slurm basintwin::server_net basintwin::server_common basintwin::proto
       gRPC::grpc++ CLI11::CLI11)

add_executable(basintwin-server main.cpp)
basintwin_target_defaults(basintwin-server)
target_include_directories(basintwin-server PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(basintwin-server PRIVATE BASINTWIN_VERSION="${PROJECT_VERSION}")
target_link_libraries(basintwin-server PRIVATE basintwin::server_app basintwin::server_bridge
  basintwin::server_offline basintwin::engine CLI11::CLI11)

if(BASINTWIN_BUILD_TESTS)
  # The serve command over the test doubles, for integration tests only (not installed).
  add_executable(basintwin-server-testbed testbed_main.cpp)
  basintwin_target_defaults(basintwin-server-testbed)
  # The bridge's series analyzer (engine/analysis) gives the test bed real spectra.
  target_link_libraries(basintwin-server-testbed PRIVATE basintwin::server_app
    basintwin::server_bridge)
endif()
