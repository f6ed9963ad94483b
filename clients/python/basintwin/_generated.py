"""The Python code protoc generates from proto/basintwin/v1/*.proto at build time.

CMake (clients/python/CMakeLists.txt) writes it to ``<build>/python/basintwin/v1/``, never
into the source tree. That folder has no ``__init__.py``: ``basintwin/__init__.py`` extends
the package path with every ``basintwin`` folder on ``sys.path``, so with
``PYTHONPATH=<build>/python:clients/python`` the generated ``basintwin.v1`` sits beside the
hand-written modules (docs/python.md).
"""

try:
    from basintwin.v1 import (calibration_pb2, calibration_pb2_grpc, catalog_pb2,
                              catalog_pb2_grpc, runs_pb2, runs_pb2_grpc)
except ImportError as error:  # pragma: no cover - the message is the point
    raise ImportError(
        "basintwin: the generated gRPC code (basintwin.v1.runs_pb2, ...) is not importable "
        f"({error}). Build it with `./scripts/dev build` (or `cmake --build build --target "
        "basintwin_python`) and put the build's python folder first on the path: "
        "PYTHONPATH=build/python:clients/python /usr/bin/python3 ...") from error

__all__ = ["calibration_pb2", "calibration_pb2_grpc", "catalog_pb2", "catalog_pb2_grpc",
           "runs_pb2", "runs_pb2_grpc"]
