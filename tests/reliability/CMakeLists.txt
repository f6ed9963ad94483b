# Reliability tests (issue 9): bounded in count and time, run by default (label reliability).
# Longer soaks go under the label soak, which ./scripts/dev test skips.
basintwin_add_test(crash_safety LABEL reliability TIMEOUT 600
  DEPS basintwin::proto basintwin::server_storage gRPC::grpc++)
add_dependencies(crash_safety_test basintwin-server-testbed)
basintwin_add_test(security LABEL reliability DEPS basintwin::proto gRPC::grpc++)
add_dependencies(security_test basintwin-server-testbed)
basintwin_add_test(faults LABEL reliability DEPS basintwin::proto basintwin::server_storage gRPC::grpc++)
add_dependencies(faults_test basintwin-server-testbed)
basintwin_add_test(load LABEL reliability DEPS basintwin::proto gRPC::grpc++)
add_dependencies(load_test basintwin-server-testbed)
