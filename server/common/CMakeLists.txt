# basintwin::server_common: what every server room may use and that knows nothing of runs:
# the log line writer and the pool for posted background work.
basintwin_add_library(basintwin_server_common ALIAS server_common
  SOURCES log.cpp work_pool.cpp
  DEPS Boost::headers Threads::Threads)
