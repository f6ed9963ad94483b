# Tests that run the real binaries as a user would.
basintwin_add_test(server_binary LABEL integration)
add_dependencies(server_binary_test basintwin-server)
