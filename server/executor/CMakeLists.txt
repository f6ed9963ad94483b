# basintwin::server_executor: the Boost.Asio worker pool that runs queued runs on the
# injected engine (server/core/interfaces.hpp), plus the server's log lines.
basintwin_add_library(basintwin_server_executor ALIAS server_executor
  SOURCES executor.cpp log.cpp
  DEPS basintwin::server_storage Boost::headers Threads::Threads)

# The test uses the core's test engine (server/core/test_doubles.hpp), hence server_core.
basintwin_add_test(executor LABEL unit DEPS basintwin::server_executor basintwin::server_core)
