# basintwin::server_core: the service core (submissions, batches, reuse, decompositions,
# watch, uploads) over the store and the executor, with no network.
basintwin_add_library(basintwin_server_core ALIAS server_core
  SOURCES errors.cpp spec.cpp watch.cpp service.cpp calibrations.cpp
  DEPS basintwin::server_common basintwin::server_executor basintwin::server_storage nlohmann_json::nlohmann_json)

basintwin_add_test(spec LABEL unit DEPS basintwin::server_core)
basintwin_add_test(service LABEL unit DEPS basintwin::server_core)
basintwin_add_test(service_leases LABEL unit DEPS basintwin::server_core)
basintwin_add_test(calibrations LABEL unit DEPS basintwin::server_core)
