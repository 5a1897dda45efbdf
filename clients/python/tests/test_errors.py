"""Error details decoded from the trailer the server sends (google.rpc.Status with Any
details), checked on trailers built here byte for byte as the server builds them."""
from __future__ import annotations

import grpc
from google.protobuf import any_pb2

import granular_client as gc
from granular_client._proto.vendor.google.rpc import error_details_pb2, status_pb2
from granular_client.errors import from_rpc_error


class _Failed(grpc.RpcError):
    def __init__(self, code, details, trailers):
        super().__init__()
        self._code, self._details, self._trailers = code, details, trailers

    def code(self):
        return self._code

    def details(self):
        return self._details

    def trailing_metadata(self):
        return self._trailers


def _packed(type_name: str, message) -> any_pb2.Any:
    return any_pb2.Any(type_url=f"type.googleapis.com/{type_name}",
                       value=message.SerializeToString())


def test_precondition_failures_are_decoded():
    failure = error_details_pb2.PreconditionFailure()
    failure.violations.add(type="LEASE", subject="run-0123456789abcdef",
                           description="the lease is held by worker w2")
    status = status_pb2.Status(code=9, message="not your lease")
    status.details.append(_packed("google.rpc.PreconditionFailure", failure))
    error = from_rpc_error(_Failed(grpc.StatusCode.FAILED_PRECONDITION, "not your lease",
                                   (("grpc-status-details-bin", status.SerializeToString()),)),
                           "Heartbeat")
    assert isinstance(error, gc.FailedPrecondition)
    assert error.preconditions == (gc.Precondition("LEASE", "run-0123456789abcdef",
                                                   "the lease is held by worker w2"),)
    assert error.method == "Heartbeat" and "not your lease" in str(error)


def test_every_detail_is_read_and_an_unknown_or_broken_one_is_skipped():
    bad = error_details_pb2.BadRequest()
    bad.field_violations.add(field="study.particles", description="must be in [50, 200000]")
    info = error_details_pb2.ResourceInfo(resource_type="study", resource_name="st-1")
    status = status_pb2.Status(code=3)
    status.details.append(any_pb2.Any(type_url="type.googleapis.com/google.rpc.Help",
                                      value=b"\x0a\x03abc"))
    status.details.append(any_pb2.Any(type_url="type.googleapis.com/google.rpc.BadRequest",
                                      value=b"\xff\xff"))
    status.details.append(_packed("google.rpc.BadRequest", bad))
    status.details.append(_packed("google.rpc.ResourceInfo", info))
    error = from_rpc_error(_Failed(grpc.StatusCode.INVALID_ARGUMENT, "bad study",
                                   (("grpc-status-details-bin", status.SerializeToString()),)))
    assert isinstance(error, gc.InvalidArgument) and isinstance(error, ValueError)
    assert error.field == "study.particles"
    assert error.resource == gc.Resource("study", "st-1", "")


def test_a_missing_or_unreadable_trailer_still_gives_the_error():
    for trailers in (None, (), (("grpc-status-details-bin", b"\xff\x00\x01"),)):
        error = from_rpc_error(_Failed(grpc.StatusCode.NOT_FOUND, "no such run", trailers))
        assert isinstance(error, gc.NotFound) and isinstance(error, LookupError)
        assert error.violations == () and error.resource is None and error.field is None
    unknown = from_rpc_error(_Failed(grpc.StatusCode.DATA_LOSS, "lost", None))
    assert type(unknown) is gc.GranularError and unknown.code == grpc.StatusCode.DATA_LOSS
