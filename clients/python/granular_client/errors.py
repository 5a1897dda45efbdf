"""Errors of the granular service as Python exceptions.

The server sends a google.rpc.Status in the `grpc-status-details-bin` trailer with details
(docs/service.md): BadRequest for INVALID_ARGUMENT (the field, e.g. "study.size_spans[1]"),
ResourceInfo for NOT_FOUND, PreconditionFailure for FAILED_PRECONDITION. They are decoded here
so that `except granular_client.InvalidArgument as e: e.field` works without touching trailers.
"""
from __future__ import annotations

from dataclasses import dataclass

import grpc

from granular_client._proto.vendor.google.rpc import error_details_pb2, status_pb2

_DETAILS_KEY = "grpc-status-details-bin"


@dataclass(frozen=True)
class FieldViolation:
    field: str
    description: str


@dataclass(frozen=True)
class Resource:
    type: str
    name: str
    description: str


@dataclass(frozen=True)
class Precondition:
    type: str
    subject: str
    description: str


class GranularError(Exception):
    """A call to the granular service failed.

    Attributes: `code` (grpc.StatusCode), `message` (the server's message), `method` (the RPC,
    e.g. "SubmitStudy"), `violations` (BadRequest field violations), `resource` (ResourceInfo
    or None), `preconditions` (PreconditionFailure violations).
    """

    def __init__(self, code: grpc.StatusCode, message: str, method: str = "",
                 violations: tuple[FieldViolation, ...] = (), resource: Resource | None = None,
                 preconditions: tuple[Precondition, ...] = ()):
        self.code = code
        self.message = message
        self.method = method
        self.violations = tuple(violations)
        self.resource = resource
        self.preconditions = tuple(preconditions)
        where = f"{method}: " if method else ""
        super().__init__(f"{where}{code.name}: {message}")

    @property
    def field(self) -> str | None:
        """The first bad field named by the server (BadRequest), or None."""
        return self.violations[0].field or None if self.violations else None


class InvalidArgument(GranularError, ValueError):
    """The request was refused; `field` names the bad field (e.g. "study.size_spans[1]")."""


class NotFound(GranularError, LookupError):
    """No such study, run or frame; `resource` says which."""


class AlreadyExists(GranularError):
    pass


class FailedPrecondition(GranularError):
    """The call does not fit the resource's state (e.g. a run without an archive yet)."""


class Unauthenticated(GranularError, PermissionError):
    """No token, or one the server does not know."""


class PermissionDenied(GranularError, PermissionError):
    """The token's role may not make this call (e.g. a reader submitting)."""


class ResourceExhausted(GranularError):
    """A limit was reached: a page size, a message size, the server's capacity."""


class Unavailable(GranularError, ConnectionError):
    """The server cannot be reached (down, wrong address, TLS mismatch)."""


class DeadlineExceeded(GranularError, TimeoutError):
    """The call took longer than the client's timeout."""


_BY_CODE = {
    grpc.StatusCode.INVALID_ARGUMENT: InvalidArgument,
    grpc.StatusCode.OUT_OF_RANGE: InvalidArgument,
    grpc.StatusCode.NOT_FOUND: NotFound,
    grpc.StatusCode.ALREADY_EXISTS: AlreadyExists,
    grpc.StatusCode.FAILED_PRECONDITION: FailedPrecondition,
    grpc.StatusCode.UNAUTHENTICATED: Unauthenticated,
    grpc.StatusCode.PERMISSION_DENIED: PermissionDenied,
    grpc.StatusCode.RESOURCE_EXHAUSTED: ResourceExhausted,
    grpc.StatusCode.UNAVAILABLE: Unavailable,
    grpc.StatusCode.DEADLINE_EXCEEDED: DeadlineExceeded,
}


def _decode_details(blob: bytes):
    violations: list[FieldViolation] = []
    resource: Resource | None = None
    preconditions: list[Precondition] = []
    try:
        status = status_pb2.Status.FromString(blob)
    except Exception:  # a trailer we cannot read must not hide the error itself
        return violations, resource, preconditions
    for detail in status.details:
        # By the type's name in the Any: the client's copies of these messages have a package
        # of their own (generate_stubs.py), and the same wire format.
        kind = detail.type_url.rsplit("/", 1)[-1]
        try:
            if kind == "google.rpc.BadRequest":
                bad = error_details_pb2.BadRequest.FromString(detail.value)
                violations += [FieldViolation(v.field, v.description)
                               for v in bad.field_violations]
            elif kind == "google.rpc.ResourceInfo":
                info = error_details_pb2.ResourceInfo.FromString(detail.value)
                resource = Resource(info.resource_type, info.resource_name, info.description)
            elif kind == "google.rpc.PreconditionFailure":
                pre = error_details_pb2.PreconditionFailure.FromString(detail.value)
                preconditions += [Precondition(v.type, v.subject, v.description)
                                  for v in pre.violations]
        except Exception:  # one unreadable detail: keep the others
            continue
    return violations, resource, preconditions


def from_rpc_error(error: grpc.RpcError, method: str = "") -> GranularError:
    """The GranularError subclass for a failed call, with the server's details decoded."""
    code = error.code() if hasattr(error, "code") else grpc.StatusCode.UNKNOWN
    message = error.details() if hasattr(error, "details") else str(error)
    trailers = error.trailing_metadata() if hasattr(error, "trailing_metadata") else None
    violations, resource, preconditions = [], None, []
    for key, value in trailers or ():
        if key == _DETAILS_KEY and isinstance(value, bytes):
            violations, resource, preconditions = _decode_details(value)
    cls = _BY_CODE.get(code, GranularError)
    return cls(code, message or "", method, tuple(violations), resource, tuple(preconditions))
