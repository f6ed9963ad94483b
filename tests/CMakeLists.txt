# Integration, end-to-end and browser tests. Unit tests sit beside the code they test.
add_subdirectory(integration)
add_subdirectory(reliability)
add_subdirectory(browser)
add_subdirectory(slurm)
add_subdirectory(workers)
add_subdirectory(mooring)

# The documentation stands on the repository alone: no reference to documents outside it,
# every relative link of README.md and docs/*.md resolves (scripts/check-docs).
add_test(NAME docs_stand_alone COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-docs)
set_tests_properties(docs_stand_alone PROPERTIES LABELS unit TIMEOUT 60)
# every include of engine/, client-cli/ and server/<room>/ points down the layers of
# docs/development.md (scripts/check-layers).
add_test(NAME layers COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-layers)
set_tests_properties(layers PROPERTIES LABELS unit TIMEOUT 60)
# every tracked C++ file is as clang-format 14 writes it with
# the committed .clang-format (scripts/check-format).
add_test(NAME format COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-format)
set_tests_properties(format PROPERTIES LABELS unit TIMEOUT 120)
