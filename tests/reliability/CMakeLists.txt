# Reliability tests (issue 9): bounded in count and time, run by default (label reliability).
# Longer soaks go under the label soak, which ./scripts/dev test skips.
basintwin_add_test(crash_safety LABEL reliability TIMEOUT 600
  DEPS basintwin::proto basintwin::server_storage basintwin::testing_upload gRPC::grpc++
       nlohmann_json::nlohmann_json)
add_dependencies(crash_safety_test basintwin-server-testbed)
# The same with 200 kills (the test's DISABLED_ soak case): label soak, not run by default.
basintwin_add_test_variant(crash_safety_soak TEST crash_safety LABEL soak TIMEOUT 3600
  ARGS --gtest_also_run_disabled_tests --gtest_filter=CrashSafety.DISABLED_Soak*)
basintwin_add_test(security LABEL reliability
  DEPS basintwin::proto basintwin::testing_grpc gRPC::grpc++)
add_dependencies(security_test basintwin-server-testbed basintwin-server)
basintwin_add_test(faults LABEL reliability DEPS basintwin::proto basintwin::server_storage gRPC::grpc++)
add_dependencies(faults_test basintwin-server-testbed)
basintwin_add_test(load LABEL reliability DEPS basintwin::proto gRPC::grpc++)
add_dependencies(load_test basintwin-server-testbed)
