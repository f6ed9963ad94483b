# The web dashboard's tests (docs/dashboard.md). `./scripts/dev build` installs the npm
# packages (npm ci) and builds web-dashboard/dist before CTest runs these.
#  - dashboard_unit (label unit): vitest over the pure TypeScript modules (URL state, CSV,
#    event merging, SSE parsing, ...), no browser.
#  - browser_* (label browser): node scripts that start the real basintwin-server on
#    loopback serving web-dashboard/dist and drive Debian's chromium headless with
#    playwright-core. Screenshots go to build/test-artifacts/.
find_program(BASINTWIN_NODE node)
if(NOT BASINTWIN_NODE)
  message(WARNING "node not found: the dashboard tests are not registered (./scripts/dev install brings it)")
  return()
endif()

set(dashboard_dir ${PROJECT_SOURCE_DIR}/web-dashboard)
add_test(NAME dashboard_unit
         COMMAND ${BASINTWIN_NODE} ${dashboard_dir}/node_modules/vitest/vitest.mjs run --reporter=verbose
         WORKING_DIRECTORY ${dashboard_dir})
set_tests_properties(dashboard_unit PROPERTIES LABELS unit TIMEOUT 300)

set(browser_env
    "BASINTWIN_BIN_DIR=${CMAKE_BINARY_DIR}/bin"
    "BASINTWIN_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
    "BASINTWIN_ARTIFACT_DIR=${CMAKE_BINARY_DIR}/test-artifacts")
foreach(name runs_live pair_page submit_errors view_state compare_upload failures signin calibration_page)
  add_test(NAME browser_${name}
           COMMAND ${BASINTWIN_NODE} --test-reporter=spec ${CMAKE_CURRENT_SOURCE_DIR}/${name}.test.mjs)
  # One browser at a time: each test runs a server, a simulation and chromium on a
  # machine of two cores.
  set_tests_properties(browser_${name} PROPERTIES LABELS browser TIMEOUT 300
                       RESOURCE_LOCK basintwin_browser ENVIRONMENT "${browser_env}")
endforeach()
