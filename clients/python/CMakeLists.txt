# The Python client (issue 12, docs/python.md). protoc and Debian's gRPC Python plugin
# generate basintwin/v1/*_pb2.py and *_pb2_grpc.py from the same protos as the C++ code,
# into ${CMAKE_BINARY_DIR}/python (never the source tree). With -I proto the generated
# modules import each other as basintwin.v1.*, which resolves beside the hand-written
# package in this folder: PYTHONPATH=${CMAKE_BINARY_DIR}/python:${CMAKE_CURRENT_SOURCE_DIR}.

# Debian's Python, which sees python3-grpcio, python3-protobuf and python3-numpy (a pyenv
# python3 earlier on PATH does not).
set(BASINTWIN_PYTHON /usr/bin/python3 CACHE FILEPATH "Python 3 that has Debian's grpcio and numpy")
find_program(BASINTWIN_GRPC_PYTHON_PLUGIN grpc_python_plugin
             PATHS /usr/bin REQUIRED DOC "protoc plugin of protobuf-compiler-grpc")

set(BASINTWIN_PYTHON_OUT ${CMAKE_BINARY_DIR}/python)
set(proto_root ${PROJECT_SOURCE_DIR}/proto)
# google.rpc's Status and BadRequest: the typed field of an error (errors.py reads them from
# the grpc-status-details-bin trailer).
set(proto_files basintwin/v1/calibration.proto basintwin/v1/catalog.proto basintwin/v1/runs.proto
                google/rpc/status.proto
                google/rpc/error_details.proto)
set(proto_sources)
set(generated)
foreach(proto IN LISTS proto_files)
  get_filename_component(stem ${proto} NAME_WE)
  get_filename_component(folder ${proto} DIRECTORY)
  list(APPEND proto_sources ${proto_root}/${proto})
  list(APPEND generated ${BASINTWIN_PYTHON_OUT}/${folder}/${stem}_pb2.py
                        ${BASINTWIN_PYTHON_OUT}/${folder}/${stem}_pb2.pyi
                        ${BASINTWIN_PYTHON_OUT}/${folder}/${stem}_pb2_grpc.py)
endforeach()

add_custom_command(
  OUTPUT ${generated}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${BASINTWIN_PYTHON_OUT}
  COMMAND protobuf::protoc -I ${proto_root}
          --python_out=${BASINTWIN_PYTHON_OUT} --pyi_out=${BASINTWIN_PYTHON_OUT}
          --grpc_out=${BASINTWIN_PYTHON_OUT}
          --plugin=protoc-gen-grpc=${BASINTWIN_GRPC_PYTHON_PLUGIN}
          ${proto_files}
  WORKING_DIRECTORY ${proto_root}
  DEPENDS ${proto_sources}
  COMMENT "Generating the Python gRPC code of basintwin.v1 and google.rpc into ${BASINTWIN_PYTHON_OUT}"
  VERBATIM)
add_custom_target(basintwin_python ALL DEPENDS ${generated})

if(NOT BASINTWIN_BUILD_TESTS)
  return()
endif()

# The Python tests run Debian's python3 -m unittest. Environment: the generated and the
# hand-written trees on PYTHONPATH, the binaries' folder (the integration tests start the
# real basintwin-server and call the real basintwin CLI), matplotlib headless and its
# cache in the build tree, no __pycache__ in the source tree.
set(python_test_env
  "PYTHONPATH=${BASINTWIN_PYTHON_OUT}:${CMAKE_CURRENT_SOURCE_DIR}"
  "BASINTWIN_BIN_DIR=${CMAKE_BINARY_DIR}/bin"
  "BASINTWIN_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
  "BASINTWIN_TEST_ARTIFACTS=${CMAKE_BINARY_DIR}/test-artifacts/python"
  "MPLBACKEND=Agg"
  "MPLCONFIGDIR=${BASINTWIN_PYTHON_OUT}/matplotlib"
  "PYTHONDONTWRITEBYTECODE=1")

# basintwin_add_python_test(NAME LABEL label TIMEOUT s MODULES m...): one CTest running the
# unittest modules of clients/python/tests.
function(basintwin_add_python_test name)
  cmake_parse_arguments(ARG "" "LABEL;TIMEOUT" "MODULES" ${ARGN})
  add_test(NAME ${name}
           COMMAND ${BASINTWIN_PYTHON} -m unittest -v ${ARG_MODULES}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(${name} PROPERTIES LABELS ${ARG_LABEL} TIMEOUT ${ARG_TIMEOUT}
                       ENVIRONMENT "${python_test_env}")
endfunction()

# No server: error-field parsing, chunk assembly, CSV, argument checks.
basintwin_add_python_test(python_client_unit LABEL unit TIMEOUT 60 MODULES test_offline)
# The real basintwin-server on loopback: the F11 pair against the CLI's CSV export, errors,
# uploads, tokens.
basintwin_add_python_test(python_client_server LABEL integration TIMEOUT 600
                          MODULES test_server)
# The worked examples (F14 surge figure): the script writes its PNG, the notebook runs in a
# real Jupyter kernel.
basintwin_add_python_test(python_client_example LABEL integration TIMEOUT 600
                          MODULES test_example)
