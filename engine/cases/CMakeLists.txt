# basintwin::cases: the case catalogue (basins, gauges, the paper's test matrix) and the
# case schema shared with user-defined cases (docs/cases.md). The data files in data/ are
# compiled into the library and installed to share/basintwin/.
set(BASINTWIN_CASE_DATA
  ${CMAKE_CURRENT_SOURCE_DIR}/data/basins/dhi-deep-water-basin.json
  ${CMAKE_CURRENT_SOURCE_DIR}/data/cases/paper-matrix.json
)
basintwin_embed_files(embedded NAMESPACE basintwin::cases::data FILES ${BASINTWIN_CASE_DATA})

basintwin_add_library(basintwin_cases ALIAS cases
  SOURCES case_parser.cpp derived.cpp catalog.cpp explicit_fields.cpp ${embedded}
  DEPS basintwin::waves basintwin::floaters basintwin::io basintwin::tank nlohmann_json::nlohmann_json)
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/data/basins/dhi-deep-water-basin.json
        DESTINATION share/basintwin/basins)
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/data/cases/paper-matrix.json
        DESTINATION share/basintwin/cases)

basintwin_add_test(case_parser LABEL unit DEPS basintwin::cases)
basintwin_add_test(catalog LABEL unit DEPS basintwin::cases)
basintwin_add_test(driver_schema LABEL unit DEPS basintwin::cases)
basintwin_add_test(solver_schema LABEL unit DEPS basintwin::cases)
basintwin_add_test(explicit_fields LABEL unit DEPS basintwin::cases)
