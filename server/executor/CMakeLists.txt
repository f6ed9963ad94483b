# basintwin::server_executor: the run backends behind RunExecutor (the local Boost.Asio pool
# running the injected engine of server/core/interfaces.hpp; remote workers).
basintwin_add_library(basintwin_server_executor ALIAS server_executor
  SOURCES executor.cpp workers_executor.cpp runs_text.cpp
  DEPS basintwin::server_core basintwin::server_common basintwin::server_storage Boost::headers
       Threads::Threads)

# The test uses the core's test engine (server/core/test_doubles.hpp).
basintwin_add_test(executor LABEL unit DEPS basintwin::server_executor)
