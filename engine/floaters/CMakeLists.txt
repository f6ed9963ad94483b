# basintwin::floaters: the floater schema (members, mass properties, damping, mooring lines),
# its JSON reader with Froude scaling, and the built-in floaters in data/ compiled into the
# library (docs/floater.md).
set(BASINTWIN_FLOATER_DATA
  ${CMAKE_CURRENT_SOURCE_DIR}/data/oc4-deepcwind-1to50.json
  ${CMAKE_CURRENT_SOURCE_DIR}/data/tetrasub-1to40.json
)
basintwin_embed_files(embedded NAMESPACE basintwin::floaters::data FILES ${BASINTWIN_FLOATER_DATA})

basintwin_add_library(basintwin_floaters ALIAS floaters
  SOURCES floater_spec.cpp floater_parser.cpp catalog.cpp ${embedded}
  DEPS basintwin::body basintwin::hydro basintwin::mooring basintwin::io nlohmann_json::nlohmann_json)
install(FILES ${BASINTWIN_FLOATER_DATA} DESTINATION share/basintwin/floaters)
basintwin_add_test(floater_parser LABEL unit DEPS basintwin::floaters)
