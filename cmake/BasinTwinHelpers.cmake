# Per-target build settings shared by every BasinTwin target. No global flags.

# basintwin_target_defaults(TARGET): C++20, warnings on, sanitizers when asked.
function(basintwin_target_defaults target)
  target_compile_features(${target} PUBLIC cxx_std_20)
  set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  if(BASINTWIN_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(BASINTWIN_SANITIZE)
    target_compile_options(${target} PUBLIC -fsanitize=address,undefined -fno-omit-frame-pointer)
    target_link_options(${target} PUBLIC -fsanitize=address,undefined)
  endif()
endfunction()

# basintwin_add_library(NAME ALIAS SOURCES ... [DEPS ...]): a static library with the
# project defaults, its folder's parent as the public include root, and an alias
# basintwin::ALIAS.
function(basintwin_add_library name)
  cmake_parse_arguments(ARG "" "ALIAS" "SOURCES;DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  add_library(basintwin::${ARG_ALIAS} ALIAS ${name})
  basintwin_target_defaults(${name})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  if(ARG_DEPS)
    target_link_libraries(${name} PUBLIC ${ARG_DEPS})
  endif()
endfunction()

# basintwin_add_test(foo LABEL unit [DEPS ...]): builds foo_test.cpp in the current
# folder into the executable foo_test, registers it with CTest under the label and
# gives it the shared helpers (basintwin::testing) and GoogleTest's main.
# Labels: unit, integration, browser, reliability (run by default) and soak (skipped by
# default: long soaks and fuzz runs; see docs/development.md).
# ARGS are passed to the test executable (e.g. a --gtest_filter leaving out what a variant
# below runs on its own).
function(basintwin_add_test name)
  cmake_parse_arguments(ARG "" "LABEL;TIMEOUT" "DEPS;SOURCES;ARGS" ${ARGN})
  if(NOT BASINTWIN_BUILD_TESTS)
    return()
  endif()
  if(NOT ARG_LABEL)
    message(FATAL_ERROR "basintwin_add_test(${name}): LABEL is required")
  endif()
  add_executable(${name}_test ${name}_test.cpp ${ARG_SOURCES})
  basintwin_target_defaults(${name}_test)
  target_link_libraries(${name}_test PRIVATE basintwin::testing ${ARG_DEPS} GTest::gtest_main)
  set_target_properties(${name}_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  add_test(NAME ${name} COMMAND ${name}_test --gtest_color=no ${ARG_ARGS})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  set_tests_properties(${name} PROPERTIES LABELS "${ARG_LABEL}" TIMEOUT ${ARG_TIMEOUT}
                       ENVIRONMENT "BASINTWIN_BIN_DIR=${CMAKE_BINARY_DIR}/bin;BASINTWIN_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()

# basintwin_add_test_variant(name TEST foo LABEL soak [TIMEOUT s] [ARGS ...] [SKIPPABLE]): one
# more CTest entry on the executable of basintwin_add_test(foo ...), with its own label,
# timeout and arguments (e.g. a long variant of a test under the label soak). SKIPPABLE: the
# entry runs one GoogleTest test that may GTEST_SKIP (a missing system file, say); CTest then
# reports the entry as skipped, not passed. Only for an entry of one test: the skip would
# hide the others' results.
function(basintwin_add_test_variant name)
  cmake_parse_arguments(ARG "SKIPPABLE" "TEST;LABEL;TIMEOUT" "ARGS" ${ARGN})
  if(NOT BASINTWIN_BUILD_TESTS)
    return()
  endif()
  if(NOT ARG_TEST OR NOT ARG_LABEL)
    message(FATAL_ERROR "basintwin_add_test_variant(${name}): TEST and LABEL are required")
  endif()
  add_test(NAME ${name} COMMAND ${ARG_TEST}_test --gtest_color=no ${ARG_ARGS})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  set_tests_properties(${name} PROPERTIES LABELS "${ARG_LABEL}" TIMEOUT ${ARG_TIMEOUT}
                       ENVIRONMENT "BASINTWIN_BIN_DIR=${CMAKE_BINARY_DIR}/bin;BASINTWIN_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  if(ARG_SKIPPABLE)
    set_tests_properties(${name} PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
  endif()
endfunction()

# basintwin_embed_files(OUT_VAR NAMESPACE ns FILES a.json b.json): generates a C++ source
# defining ns::embedded_files() (the text of each file keyed by its path relative to the
# current folder's data/) and stores its path in OUT_VAR, to be added to a library's sources.
function(basintwin_embed_files out_var)
  cmake_parse_arguments(ARG "" "NAMESPACE" "FILES" ${ARGN})
  string(REPLACE "::" "_" stem "${ARG_NAMESPACE}")
  set(output ${CMAKE_CURRENT_BINARY_DIR}/embedded_${stem}.cpp)
  string(REPLACE ";" "|" file_list "${ARG_FILES}")
  add_custom_command(OUTPUT ${output}
    COMMAND ${CMAKE_COMMAND} -DOUTPUT=${output} -DNAMESPACE=${ARG_NAMESPACE}
            -DBASE=${CMAKE_CURRENT_SOURCE_DIR}/data "-DFILES=${file_list}"
            -P ${PROJECT_SOURCE_DIR}/cmake/EmbedFiles.cmake
    DEPENDS ${ARG_FILES} ${PROJECT_SOURCE_DIR}/cmake/EmbedFiles.cmake
    COMMENT "Embedding data files for ${ARG_NAMESPACE}"
    VERBATIM)
  set(${out_var} ${output} PARENT_SCOPE)
endfunction()
