# fuzz/: fuzz targets for the parsers and the analysis that take outside input (issue 9; see
# docs/development.md, "Fuzzing"). With BASINTWIN_LIBFUZZER=ON (clang only; `./scripts/dev
# fuzz`) they link with libFuzzer for coverage-guided runs; otherwise with the standalone
# mutation driver, and CTest runs each for a bounded number of inputs (label reliability).
option(BASINTWIN_LIBFUZZER "Link the fuzz targets with clang's libFuzzer" OFF)

set(fuzz_deps_csv basintwin::io)
set(fuzz_deps_case basintwin::cases)
set(fuzz_deps_floater basintwin::floaters nlohmann_json::nlohmann_json)
set(fuzz_deps_decompose basintwin::analysis)

foreach(target csv case floater decompose)
  add_executable(${target}_fuzz ${target}_fuzz.cpp)
  basintwin_target_defaults(${target}_fuzz)
  target_include_directories(${target}_fuzz PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${target}_fuzz PRIVATE ${fuzz_deps_${target}})
  set_target_properties(${target}_fuzz PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  if(BASINTWIN_LIBFUZZER)
    target_compile_options(${target}_fuzz PRIVATE -fsanitize=fuzzer)
    target_link_options(${target}_fuzz PRIVATE -fsanitize=fuzzer)
  else()
    target_sources(${target}_fuzz PRIVATE standalone_driver.cpp)
    if(BASINTWIN_BUILD_TESTS)
      # Bounded: 200,000 mutated inputs or 90 s, whichever comes first, from a fixed seed, so a
      # CI failure replays exactly. Crash inputs land in build/fuzz/artifacts.
      file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz/artifacts)
      add_test(NAME fuzz_${target}
               COMMAND ${target}_fuzz --runs 200000 --max-seconds 90 --seed 1
                       ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target}
                       ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${target}
               WORKING_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz/artifacts)
      set_tests_properties(fuzz_${target} PROPERTIES LABELS reliability TIMEOUT 300)
    endif()
  endif()
endforeach()
