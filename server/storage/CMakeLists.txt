# basintwin::server_storage: the server's SQLite database (runs, batches, chunked channels,
# decompositions), with schema migrations versioned in code.
basintwin_add_library(basintwin_server_storage ALIAS server_storage
  SOURCES sqlite.cpp channel.cpp records.cpp schema.cpp store.cpp calibration_store.cpp
  DEPS SQLite::SQLite3 PkgConfig::XXHASH nlohmann_json::nlohmann_json)

basintwin_add_test(store LABEL unit DEPS basintwin::server_storage)
basintwin_add_test(lease_store LABEL unit DEPS basintwin::server_storage)
basintwin_add_test(read_pool LABEL unit DEPS basintwin::server_storage)
basintwin_add_test(calibration_store LABEL unit DEPS basintwin::server_storage)
basintwin_add_test(retention LABEL unit DEPS basintwin::server_storage)
