# Benchmarks (Google Benchmark). Figures are recorded in bench/RESULTS.md with the machine
# and the date; no test asserts on wall time. Run: ./scripts/dev bench
function(basintwin_add_bench name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  add_executable(${name}_bench ${name}_bench.cpp)
  basintwin_target_defaults(${name}_bench)
  target_link_libraries(${name}_bench PRIVATE ${ARG_DEPS} benchmark::benchmark_main)
  set_target_properties(${name}_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
endfunction()

basintwin_add_bench(dispersion DEPS basintwin::waves)
basintwin_add_bench(waves DEPS basintwin::waves)
basintwin_add_bench(mooring DEPS basintwin::mooring)
basintwin_add_bench(slack DEPS basintwin::mooring)
basintwin_add_bench(analysis DEPS basintwin::analysis basintwin::io)
basintwin_add_bench(server_store DEPS basintwin::server_storage)
basintwin_add_bench(floater DEPS basintwin::sim)
basintwin_add_bench(driver DEPS basintwin::sim)
basintwin_add_bench(run_cost DEPS basintwin::sim)
basintwin_add_bench(calibration DEPS basintwin::calibration)

# server_load_bench has its own main (a load generator against the server test bed process);
# it prints a markdown table rather than Google Benchmark output.
add_executable(server_load_bench server_load_bench.cpp)
basintwin_target_defaults(server_load_bench)
target_link_libraries(server_load_bench PRIVATE basintwin::proto basintwin::testing
  basintwin::testing_upload gRPC::grpc++)
set_target_properties(server_load_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
add_dependencies(server_load_bench basintwin-server-testbed)

# workers_bench (own main): the worker protocol's cost against the local executor, with the
# test bed as server and worker processes.
add_executable(workers_bench workers_bench.cpp)
basintwin_target_defaults(workers_bench)
target_link_libraries(workers_bench PRIVATE basintwin::proto basintwin::testing gRPC::grpc++)
set_target_properties(workers_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
add_dependencies(workers_bench basintwin-server-testbed)

# fetch_bench (own main): a stored 30-channel run fetched through the core in-process and over
# gRPC from the server test bed, idle and while uploads and decompositions are written.
add_executable(fetch_bench fetch_bench.cpp)
basintwin_target_defaults(fetch_bench)
target_link_libraries(fetch_bench PRIVATE basintwin::server_core basintwin::server_executor basintwin::proto basintwin::testing
  basintwin::testing_upload gRPC::grpc++)
set_target_properties(fetch_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
add_dependencies(fetch_bench basintwin-server-testbed)
