# basintwin::server_storage: the server's SQLite database (runs, batches, chunked channels,
# decompositions), with schema migrations versioned in code. One Store class (one writer
# connection, every operation one transaction across the tables it touches), implemented
# table by table: store_runs, store_leases, store_batches, store_channels,
# store_decompositions, store_retention; store_rows.hpp holds their shared row readers.
basintwin_add_library(basintwin_server_storage ALIAS server_storage
  SOURCES sqlite.cpp channel.cpp records.cpp schema.cpp batch_state.cpp store.cpp store_runs.cpp
          store_leases.cpp store_batches.cpp store_channels.cpp store_decompositions.cpp
          store_retention.cpp calibration_store.cpp
  DEPS SQLite::SQLite3 PkgConfig::XXHASH nlohmann_json::nlohmann_json)

basintwin_add_test(store LABEL unit DEPS basintwin::server_storage)
basintwin_add_test(lease_store LABEL unit DEPS basintwin::server_storage)
basintwin_add_test(read_pool LABEL unit DEPS basintwin::server_storage)
basintwin_add_test(calibration_store LABEL unit DEPS basintwin::server_storage)
basintwin_add_test(retention LABEL unit DEPS basintwin::server_storage)
basintwin_add_test(batch_state LABEL unit DEPS basintwin::server_storage)
