# basintwin::server_core: the service core (submissions, batches, reuse, decompositions,
# watch, uploads) over the store, with no network. It owns its ports (interfaces.hpp: the
# engine and analyzers; run_executor.hpp: the run backend) and includes no backend: the
# composition root passes one in.
basintwin_add_library(basintwin_server_core ALIAS server_core
  SOURCES errors.cpp spec.cpp watch.cpp catalog_source.cpp phases.cpp service_options.cpp
          listing.cpp publisher.cpp decomposer.cpp leases.cpp submissions.cpp results.cpp
          comparisons.cpp uploads.cpp retention.cpp service.cpp calibrations.cpp
  DEPS basintwin::server_common basintwin::server_storage nlohmann_json::nlohmann_json
       OpenSSL::Crypto)

basintwin_add_test(spec LABEL unit DEPS basintwin::server_core)
# The core's tests run it over the local backend (or a recording one).
basintwin_add_test(service LABEL unit DEPS basintwin::server_core basintwin::server_executor)
basintwin_add_test(service_leases LABEL unit DEPS basintwin::server_core)
basintwin_add_test(calibrations LABEL unit DEPS basintwin::server_core basintwin::server_executor)
basintwin_add_test(listing LABEL unit DEPS basintwin::server_core)
basintwin_add_test(publisher LABEL unit DEPS basintwin::server_core)
