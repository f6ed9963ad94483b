# basintwin::server_grpc: the gRPC transport (basintwin.v1.Runs and WorkerService with the
# callback API, health checking, reflection), the `serve` command and the `worker` command.
basintwin_add_library(basintwin_server_grpc ALIAS server_grpc
  SOURCES status.cpp convert.cpp auth.cpp runs_service.cpp catalog_service.cpp grpc_server.cpp
          serve_command.cpp worker_service.cpp worker_command.cpp calibrations_service.cpp
  DEPS basintwin::server_core basintwin::server_net basintwin::server_slurm basintwin::proto
       gRPC::grpc++ gRPC::grpc++_reflection CLI11::CLI11 Boost::headers)

basintwin_add_test(status LABEL unit DEPS basintwin::server_grpc)

if(BASINTWIN_BUILD_TESTS)
  # The serve command over the test doubles, for integration tests only (not installed).
  add_executable(basintwin-server-testbed testbed_main.cpp)
  basintwin_target_defaults(basintwin-server-testbed)
  target_link_libraries(basintwin-server-testbed PRIVATE basintwin::server_grpc)
  # The bridge's series analyzer (engine/analysis); the bridge target is defined later.
  target_link_libraries(basintwin-server-testbed PRIVATE basintwin_server_bridge)
endif()
