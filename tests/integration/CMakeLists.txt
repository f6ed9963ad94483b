# Tests that run the real binaries as a user would.
basintwin_add_test(server_binary LABEL integration)
add_dependencies(server_binary_test basintwin-server)
target_compile_definitions(server_binary_test PRIVATE BASINTWIN_EXPECTED_VERSION="${PROJECT_VERSION}")
basintwin_add_test(cases_cli LABEL integration DEPS nlohmann_json::nlohmann_json)
add_dependencies(cases_cli_test basintwin-server)
basintwin_add_test(decompose_cli LABEL integration DEPS basintwin::io nlohmann_json::nlohmann_json)
add_dependencies(decompose_cli_test basintwin-server)
basintwin_add_test(simulate_cli LABEL integration DEPS basintwin::io)
add_dependencies(simulate_cli_test basintwin-server)
basintwin_add_test(server_grpc LABEL integration DEPS basintwin::proto basintwin::server_storage
  basintwin::testing_upload gRPC::grpc++ nlohmann_json::nlohmann_json)
add_dependencies(server_grpc_test basintwin-server-testbed)
basintwin_add_test(server_log LABEL integration DEPS basintwin::proto gRPC::grpc++)
add_dependencies(server_log_test basintwin-server-testbed)
basintwin_add_test(server_http LABEL integration DEPS basintwin::proto basintwin::testing_http basintwin::analysis gRPC::grpc++ Boost::headers nlohmann_json::nlohmann_json)
add_dependencies(server_http_test basintwin-server-testbed basintwin-server)
basintwin_add_test(cli_e2e LABEL integration TIMEOUT 900 DEPS basintwin::io nlohmann_json::nlohmann_json
  SQLite::SQLite3
  ARGS --gtest_filter=-CliEndToEnd.TlsAgainstAPlaintextServerIsOneSentence)
add_dependencies(cli_e2e_test basintwin basintwin-server basintwin-server-testbed)
# Needs the system CA bundle and skips without it: its own entry, reported as skipped then.
basintwin_add_test_variant(cli_e2e_tls_bundle TEST cli_e2e LABEL integration SKIPPABLE
  ARGS --gtest_filter=CliEndToEnd.TlsAgainstAPlaintextServerIsOneSentence)
basintwin_add_test(server_engine LABEL integration DEPS basintwin::proto basintwin::io gRPC::grpc++ nlohmann_json::nlohmann_json)
add_dependencies(server_engine_test basintwin-server)
basintwin_add_test(drivers_cli LABEL integration DEPS basintwin::io nlohmann_json::nlohmann_json)
add_dependencies(drivers_cli_test basintwin-server)
basintwin_add_test(drivers_server LABEL integration DEPS basintwin::server_bridge nlohmann_json::nlohmann_json)
basintwin_add_test(server_tls LABEL integration DEPS basintwin::proto gRPC::grpc++ Boost::headers OpenSSL::SSL OpenSSL::Crypto nlohmann_json::nlohmann_json)
add_dependencies(server_tls_test basintwin basintwin-server)
basintwin_add_test(calibrate_cli LABEL integration DEPS basintwin::io nlohmann_json::nlohmann_json)
add_dependencies(calibrate_cli_test basintwin-server)
# The OpenFOAM tank (docs/cfd.md): OpenFOAM reads the files; cancel, limit and FOAM FATAL
# through the server; the coarse F14 pair against the engine (a few minutes on 2 cores).
basintwin_add_test(cfd_tank LABEL integration TIMEOUT 900 DEPS basintwin::cfd basintwin::proto gRPC::grpc++ nlohmann_json::nlohmann_json)
add_dependencies(cfd_tank_test basintwin-server)
basintwin_add_test(admission LABEL integration DEPS basintwin::proto basintwin::testing_http gRPC::grpc++ Boost::headers nlohmann_json::nlohmann_json)
add_dependencies(admission_test basintwin-server)
# Calibrations as server jobs (docs/calibration.md, "The server job"): the real server, its
# gRPC and HTTP APIs and the CLI; synthetic recoveries of the test spar (about a minute).
basintwin_add_test(calibration_server LABEL integration TIMEOUT 600 DEPS basintwin::proto basintwin::testing_http gRPC::grpc++ Boost::headers nlohmann_json::nlohmann_json)
add_dependencies(calibration_server_test basintwin basintwin-server)
basintwin_add_test(series_stream LABEL integration DEPS basintwin::proto basintwin::server_storage
  basintwin::testing_upload gRPC::grpc++)
add_dependencies(series_stream_test basintwin-server-testbed)
