# basintwin::io: time-series tables, the project's CSV format and the channel names
# (docs/conventions.md).
basintwin_add_library(basintwin_io ALIAS io
  SOURCES csv.cpp channels.cpp)

basintwin_add_test(csv LABEL unit DEPS basintwin::io)
basintwin_add_test(channels LABEL unit DEPS basintwin::io)
