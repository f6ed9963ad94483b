# basintwin::server_http: the HTTP/JSON gateway (Boost.Beast) over the service core, with
# server-sent events and the dashboard's static files. It shares server/api's conversions
# with the gRPC transport, so the two map records to the same basintwin.v1 messages.
basintwin_add_library(basintwin_server_http ALIAS server_http
  SOURCES http_server.cpp router.cpp event_queue.cpp series_json.cpp
  DEPS basintwin::server_api basintwin::server_core basintwin::server_net Boost::headers
       nlohmann_json::nlohmann_json OpenSSL::SSL OpenSSL::Crypto)

basintwin_add_test(event_queue LABEL unit DEPS basintwin::server_http)
basintwin_add_test(series_json LABEL unit DEPS basintwin::server_http basintwin::proto)
basintwin_add_test(router LABEL unit DEPS basintwin::server_http basintwin::server_executor)
