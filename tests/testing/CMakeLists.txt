# basintwin::testing: floating-point closeness, array closeness, a temporary-directory
# fixture, child processes and waiting on a state, shared by every test in the project.
basintwin_add_library(basintwin_testing ALIAS testing
  SOURCES closeness.cpp temp_dir.cpp process.cpp server_process.cpp wait.cpp
  DEPS GTest::gtest Eigen3::Eigen)

basintwin_add_test(testing_helpers LABEL unit)

# basintwin::testing_grpc: generic calls of every method of a gRPC service from its
# descriptor (tests/testing/grpc_methods.hpp), for tests that must cover each RPC.
basintwin_add_library(basintwin_testing_grpc ALIAS testing_grpc
  SOURCES grpc_methods.cpp
  DEPS gRPC::grpc++ protobuf::libprotobuf)

# basintwin::testing_http: a one-shot HTTP client for tests of the HTTP gateway
# (tests/testing/http_client.hpp).
basintwin_add_library(basintwin_testing_http ALIAS testing_http
  SOURCES http_client.cpp
  DEPS Boost::headers nlohmann_json::nlohmann_json)

# basintwin::testing_upload: a measured record uploaded over gRPC as a client does
# (tests/testing/grpc_upload.hpp), for tests and benches that drive a real server.
basintwin_add_library(basintwin_testing_upload ALIAS testing_upload
  SOURCES grpc_upload.cpp
  DEPS basintwin::proto gRPC::grpc++)
