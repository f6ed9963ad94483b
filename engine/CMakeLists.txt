# The engine: a pure library (Eigen, the standard library, and nlohmann-json for the case
# files only; no gRPC, SQLite or Asio).
# One static library per module, each in its own folder; basintwin::engine is all of them.
add_subdirectory(waves)
add_subdirectory(io)
add_subdirectory(cfd)
add_subdirectory(analysis)
add_subdirectory(cases)
add_subdirectory(sim)
add_subdirectory(mooring)
add_subdirectory(body)
add_subdirectory(hydro)
add_subdirectory(floaters)

add_library(basintwin_engine INTERFACE)
add_library(basintwin::engine ALIAS basintwin_engine)
target_link_libraries(basintwin_engine INTERFACE
  basintwin::waves
  basintwin::io
  basintwin::analysis
  basintwin::cases
  basintwin::mooring
  basintwin::sim
  basintwin::cfd
)
