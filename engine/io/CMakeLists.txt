# basintwin::io: time-series tables, the project's CSV format, the channel names
# (docs/conventions.md), and the JSON reader of the case and floater schemas (json_reader.hpp).
basintwin_add_library(basintwin_io ALIAS io
  SOURCES csv.cpp channels.cpp json_reader.cpp
  DEPS nlohmann_json::nlohmann_json)

basintwin_add_test(csv LABEL unit DEPS basintwin::io)
basintwin_add_test(channels LABEL unit DEPS basintwin::io)
basintwin_add_test(json_reader LABEL unit DEPS basintwin::io)
