# basintwin::server_api: the basintwin.v1 messages and the core's records and requests,
# converted in both directions; the one mapping the gRPC transport and the HTTP/JSON gateway
# share.
basintwin_add_library(basintwin_server_api ALIAS server_api
  SOURCES convert.cpp summary.cpp series_wire.cpp
  DEPS basintwin::server_core basintwin::proto)

basintwin_add_test(summary LABEL unit DEPS basintwin::server_api basintwin::server_bridge)
basintwin_add_test(series_wire LABEL unit DEPS basintwin::server_api basintwin::server_storage)
