# basintwin::io: time-series tables and the project's CSV format (DESIGN.md section 2).
basintwin_add_library(basintwin_io ALIAS io
  SOURCES csv.cpp)

basintwin_add_test(csv LABEL unit DEPS basintwin::io)
