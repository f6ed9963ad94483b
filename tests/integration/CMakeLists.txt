# Tests that run the real binaries as a user would.
basintwin_add_test(server_binary LABEL integration)
add_dependencies(server_binary_test basintwin-server)
basintwin_add_test(cases_cli LABEL integration DEPS nlohmann_json::nlohmann_json)
add_dependencies(cases_cli_test basintwin-server)
basintwin_add_test(decompose_cli LABEL integration DEPS basintwin::io nlohmann_json::nlohmann_json)
add_dependencies(decompose_cli_test basintwin-server)
basintwin_add_test(simulate_cli LABEL integration DEPS basintwin::io)
add_dependencies(simulate_cli_test basintwin-server)
