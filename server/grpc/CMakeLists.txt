# basintwin::server_grpc: the gRPC transport (basintwin.v1.Runs, CaseCatalog and
# WorkerService with the callback API, health checking, reflection) over the service core.
basintwin_add_library(basintwin_server_grpc ALIAS server_grpc
  SOURCES status.cpp auth.cpp runs_service.cpp catalog_service.cpp grpc_server.cpp
          worker_service.cpp calibrations_service.cpp
  DEPS basintwin::server_api basintwin::server_core basintwin::server_net basintwin::server_common
       basintwin::proto gRPC::grpc++ gRPC::grpc++_reflection Boost::headers)

basintwin_add_test(status LABEL unit DEPS basintwin::server_grpc)
basintwin_add_test(runs_service LABEL unit DEPS basintwin::server_grpc basintwin::server_executor)
