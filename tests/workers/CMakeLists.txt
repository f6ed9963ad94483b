# Worker leases end to end (issue 11): real server processes on loopback, real
# `worker --run` / `worker --pull` processes, killed with SIGKILL where the test says so.
# Bounded in time (every wait has a deadline); run by default (label integration).
basintwin_add_test(workers LABEL integration TIMEOUT 300
  DEPS basintwin::proto basintwin::testing_grpc gRPC::grpc++ nlohmann_json::nlohmann_json)
add_dependencies(workers_test basintwin-server-testbed basintwin)
basintwin_add_test(worker_engine LABEL integration TIMEOUT 300
  DEPS basintwin::proto gRPC::grpc++ nlohmann_json::nlohmann_json)
add_dependencies(worker_engine_test basintwin-server)
