# basintwin-server: the long-running service (serve) and its offline tools
# (simulate, decompose, cases, mooring-stiffness, calibrate, tank), all in one binary.
# Rooms from the bottom up; a room uses only rooms above it in this list (docs/development.md,
# "Layers"; the layers test fails on an include that points up).
add_subdirectory(common)
add_subdirectory(storage)
add_subdirectory(net)
add_subdirectory(core)
add_subdirectory(executor)
add_subdirectory(slurm)
add_subdirectory(cfd)
add_subdirectory(bridge)
add_subdirectory(calibration)
add_subdirectory(api)
add_subdirectory(grpc)
add_subdirectory(http)
add_subdirectory(offline)
add_subdirectory(app)
