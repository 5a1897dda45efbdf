"""granular_client: the Python client of granular-server's StudyService.

    import granular_client as gc
    with gc.Client("127.0.0.1:50051") as c:
        sid = c.submit("docs/examples/small-study-A.json")["study"]["id"]
        c.watch(sid, progress=lambda e: print(e["study"]["counts"]))
        for r in c.results(sid):
            print(r["size_span"], r["q_over_p"]["mean"])

Documented in docs/python-client.md; the API is proto/granular/v1/service.proto.
"""
try:
    import grpc as _grpc  # noqa: F401
    import google.protobuf as _protobuf  # noqa: F401
except ModuleNotFoundError as e:
    raise ImportError(f"granular_client needs grpcio and protobuf ({e}): on Debian, "
                      "apt-get install python3-grpcio python3-protobuf, and use /usr/bin/python3 "
                      "or a venv made with --system-site-packages") from e
try:
    from granular_client._proto.granular.v1 import service_pb2 as _stubs  # noqa: F401
except ModuleNotFoundError as e:  # a source tree where the stubs were never generated
    if not (e.name or "").startswith("granular_client._proto"):
        raise
    raise ImportError("granular_client's gRPC stubs are missing: run "
                      "`python3 clients/python/generate_stubs.py` in the repository (or "
                      "install the package with pip, which generates them)") from e

from granular_client.client import (DEFAULT_SERVER, MAX_MESSAGE_BYTES, WATCH_RETRY_SECONDS,
                                    WATCH_SILENCE_SECONDS, Client)
from granular_client.errors import (AlreadyExists, DeadlineExceeded, FailedPrecondition,
                                    FieldViolation, GranularError, InvalidArgument, NotFound,
                                    PermissionDenied, Precondition, Resource, ResourceExhausted,
                                    Unauthenticated, Unavailable)

__version__ = "0.1.0"

__all__ = [
    "Client", "DEFAULT_SERVER", "MAX_MESSAGE_BYTES", "WATCH_RETRY_SECONDS",
    "WATCH_SILENCE_SECONDS", "GranularError", "InvalidArgument",
    "NotFound", "AlreadyExists", "FailedPrecondition", "Unauthenticated", "PermissionDenied",
    "ResourceExhausted", "Unavailable", "DeadlineExceeded", "FieldViolation", "Resource",
    "Precondition", "__version__",
]
