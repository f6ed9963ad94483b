# basintwin::server_bridge: the real engine and analysis behind the service core's
# interfaces (RunEngine, PairAnalyzer, CatalogSource), and the summary JSON shared with the
# offline decompose tool.
basintwin_add_library(basintwin_server_bridge ALIAS server_bridge
  SOURCES engine_adapter.cpp summary_json.cpp calibration_engine.cpp
  DEPS basintwin::engine basintwin::calibration basintwin::server_cfd basintwin::server_core
       nlohmann_json::nlohmann_json)
