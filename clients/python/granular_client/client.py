"""`Client`: the StudyService of a granular-server, from Python.

Every method is one or a few calls of the service (proto/granular/v1/service.proto) and returns
plain Python values (convert.py): dicts with the .proto field names, enum values by short name
("RUNNING", "A"). Paged lists are read to the end. Failures raise the exceptions of errors.py.
"""
from __future__ import annotations

import ipaddress
import json
import os
import pathlib
import threading
import time
import uuid
from typing import Any, Callable, Iterator, Mapping

import grpc

from granular_client import convert
from granular_client.errors import GranularError, Unavailable, from_rpc_error
from granular_client._proto.granular.v1 import service_pb2, service_pb2_grpc
from granular_client._proto.vendor.grpc.health.v1 import health_pb2

DEFAULT_SERVER = "127.0.0.1:50051"
SERVER_ENV = "GRANULAR_SERVER"
TOKEN_ENV = "GRANULAR_TOKEN"
TOKEN_FILE_ENV = "GRANULAR_TOKEN_FILE"
TLS_CA_ENV = "GRANULAR_TLS_CA"

# gRPC's default receive limit is 4 MiB; a page of a long run's series (up to 100 000 rows) or
# the picture of a large sample is more. The server bounds what it sends, so a generous ceiling
# here only lifts the default. Same value as the C++ CLI.
MAX_MESSAGE_BYTES = 256 * 1024 * 1024

# gRPC waits up to 120 s between attempts to reach a server that went away; a watch should see
# a restarted server within seconds.
_MAX_RECONNECT_BACKOFF_MS = 5000

# The server resends a watched study's state every 10 s even when nothing changed, so a stream
# silent for much longer is taken as lost (a host that died without closing the connection
# would otherwise hold a watch forever: gRPC clients send no keepalive by default).
WATCH_SILENCE_SECONDS = 30.0
# How long a watch goes on trying to reach a server it lost, as `granular watch --retry-for`.
WATCH_RETRY_SECONDS = 300.0
_RETRIED = (grpc.StatusCode.UNAVAILABLE, grpc.StatusCode.CANCELLED)
_HEALTH_CHECK = "/grpc.health.v1.Health/Check"

def _env(name: str) -> str | None:
    value = os.environ.get(name)
    return value if value else None


def _is_loopback(target: str) -> bool:
    # As the C++ clients decide (access/server_security.cpp): HOST before the last colon,
    # brackets taken off; "localhost" or a numeric loopback address only, since a name may
    # resolve anywhere. Targets with a scheme (ipv4:, dns:) are not taken as loopback.
    host = target.rsplit(":", 1)[0] if ":" in target else target
    if len(host) >= 2 and host[0] == "[" and host[-1] == "]":
        host = host[1:-1]
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _read_token_file(path: str) -> str:
    try:
        text = pathlib.Path(path).read_text(encoding="utf-8")
    except OSError as e:
        raise ValueError(f"cannot read the token file {path}: {e.strerror}") from e
    token = text.split("\n", 1)[0].strip(" \t\r")
    if not token:
        raise ValueError(f"the token file {path} is empty")
    return token


def _check_server(address: str, source: str) -> str:
    # A port that is not one would be wrapped by gRPC (99999 dials 34463); refuse it here.
    if address.startswith("unix:") or ":" not in address:
        return address
    port = address.rsplit(":", 1)[1]
    if port.isascii() and port.isdigit() and not (len(port) <= 5 and 1 <= int(port) <= 65535):
        raise ValueError(f"{source} {address}: port {port} is not in 1..65535")
    return address


class _BearerToken(grpc.AuthMetadataPlugin):
    def __init__(self, token: str):
        self._metadata = (("authorization", "Bearer " + token),)

    def __call__(self, context, callback):
        callback(self._metadata, None)


class _TokenInterceptor(grpc.UnaryUnaryClientInterceptor, grpc.UnaryStreamClientInterceptor):
    """Adds the token on a plaintext loopback channel, where gRPC's call credentials (which
    need a secure channel) cannot be used."""

    def __init__(self, token: str):
        self._header = ("authorization", "Bearer " + token)

    def _with_token(self, details):
        metadata = list(details.metadata or []) + [self._header]
        return _CallDetails(details.method, details.timeout, metadata, details.credentials,
                            getattr(details, "wait_for_ready", None),
                            getattr(details, "compression", None))

    def intercept_unary_unary(self, continuation, details, request):
        return continuation(self._with_token(details), request)

    def intercept_unary_stream(self, continuation, details, request):
        return continuation(self._with_token(details), request)


class _CallDetails(grpc.ClientCallDetails):
    def __init__(self, method, timeout, metadata, credentials, wait_for_ready, compression):
        self.method = method
        self.timeout = timeout
        self.metadata = metadata
        self.credentials = credentials
        self.wait_for_ready = wait_for_ready
        self.compression = compression


def _frame_selector(index: int | None, strain: float | None):
    if index is not None and strain is not None:
        raise ValueError("give a frame's index or its strain, not both")
    selector = service_pb2.FrameSelector()
    if index is not None:
        selector.index = int(index)
    elif strain is not None:
        selector.strain = float(strain)
    else:
        selector.last = True
    return selector


class Client:
    """A connection to a granular-server's StudyService.

    server: "HOST:PORT"; default $GRANULAR_SERVER, else 127.0.0.1:50051.
    token / token_file: a bearer token (default $GRANULAR_TOKEN_FILE, else $GRANULAR_TOKEN).
    tls_ca: the server's CA certificate file (PEM) for TLS (default $GRANULAR_TLS_CA); without
        one the channel is plaintext, and a token is refused for a server beyond loopback.
    timeout: seconds for each unary call (watches have none).

    Use as a context manager, or call close().
    """

    def __init__(self, server: str | None = None, *, token: str | None = None,
                 token_file: str | os.PathLike[str] | None = None,
                 tls_ca: str | os.PathLike[str] | None = None, timeout: float = 30.0,
                 max_message_bytes: int = MAX_MESSAGE_BYTES):
        if server:
            self.server = _check_server(server, "server")
        elif _env(SERVER_ENV):
            self.server = _check_server(_env(SERVER_ENV), SERVER_ENV)
        else:
            self.server = DEFAULT_SERVER
        if token is None:
            if token_file is not None:
                token = _read_token_file(os.fspath(token_file))
            elif _env(TOKEN_FILE_ENV):
                token = _read_token_file(_env(TOKEN_FILE_ENV))
            else:
                token = _env(TOKEN_ENV)
        ca_path = os.fspath(tls_ca) if tls_ca is not None else _env(TLS_CA_ENV)
        if timeout <= 0:
            raise ValueError(f"timeout must be > 0 seconds (got {timeout})")
        self.timeout = float(timeout)
        options = [
            ("grpc.max_receive_message_length", int(max_message_bytes)),
            ("grpc.max_send_message_length", int(max_message_bytes)),
            ("grpc.max_reconnect_backoff_ms", _MAX_RECONNECT_BACKOFF_MS),
        ]
        if ca_path:
            try:
                ca_pem = pathlib.Path(ca_path).read_bytes()
            except OSError as e:
                raise ValueError(f"cannot read the CA certificate file {ca_path}: "
                                 f"{e.strerror}") from e
            if b"-----BEGIN CERTIFICATE-----" not in ca_pem:
                raise ValueError(f"the CA certificate file {ca_path} holds no PEM certificate")
            credentials = grpc.ssl_channel_credentials(root_certificates=ca_pem)
            if token:
                credentials = grpc.composite_channel_credentials(
                    credentials, grpc.metadata_call_credentials(_BearerToken(token)))

            def dial():
                return grpc.secure_channel(self.server, credentials, options=options)
        else:
            # A token in the clear beyond this machine could be read on the way and reused.
            if token and not _is_loopback(self.server):
                raise ValueError(f"the token would travel unencrypted to {self.server}: give "
                                 f"the server's CA (tls_ca= or ${TLS_CA_ENV})")

            def dial():
                channel = grpc.insecure_channel(self.server, options=options)
                return grpc.intercept_channel(channel, _TokenInterceptor(token)) if token else \
                    channel
        self._dial = dial
        self._use(dial())

    def _use(self, channel) -> None:
        self._channel = channel
        self._stub = service_pb2_grpc.StudyServiceStub(channel)
        # Called by its method path: the client's copy of the health messages has a package of
        # its own (generate_stubs.py), which a generated stub would put in the path.
        self._health_check = channel.unary_unary(
            _HEALTH_CHECK, request_serializer=health_pb2.HealthCheckRequest.SerializeToString,
            response_deserializer=health_pb2.HealthCheckResponse.FromString)

    def _redial(self) -> None:
        # A silent stream says the connection itself is dead (a host gone without closing it);
        # gRPC would keep sending calls down it, so a new channel makes a new connection.
        old = self._channel
        self._use(self._dial())
        old.close()

    # --- plumbing ---------------------------------------------------------------------------

    def close(self) -> None:
        self._channel.close()

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"Client({self.server!r})"

    def _call(self, method: str, request, timeout: float | None = None):
        try:
            return getattr(self._stub, method)(request, timeout=timeout or self.timeout)
        except grpc.RpcError as e:
            raise from_rpc_error(e, method) from None

    # --- the service ------------------------------------------------------------------------

    def health(self) -> str:
        """The server's health: "SERVING", or "NOT_SERVING" while its store is stuck."""
        try:
            reply = self._health_check(health_pb2.HealthCheckRequest(), timeout=self.timeout)
        except grpc.RpcError as e:
            raise from_rpc_error(e, "Health.Check") from None
        return health_pb2.HealthCheckResponse.ServingStatus.Name(reply.status)

    def submit(self, study: Mapping[str, Any] | str | os.PathLike[str], *,
               request_id: str | None = None) -> dict[str, Any]:
        """Submits a study: a dict (the study file's JSON form, lowerCamelCase or .proto
        names), a path to a study file, or the JSON text itself.

        Returns {"study": the study record, "runs": its first runs, "run_count": how many,
        "existed": whether request_id was seen before}. request_id defaults to a fresh one;
        giving the same one again returns the first study and creates nothing.
        """
        text = self._study_text(study)
        request = service_pb2.SubmitStudyRequest(study_json=text,
                                                 request_id=request_id or uuid.uuid4().hex)
        return convert.to_dict(self._call("SubmitStudy", request))

    @staticmethod
    def _study_text(study) -> str:
        if isinstance(study, Mapping):
            # numpy scalars (a seed from np.arange, say) as the Python numbers they hold.
            return json.dumps(study, default=lambda v: v.item() if hasattr(v, "item") else
                              _not_json(v))
        if isinstance(study, (str, os.PathLike)):
            text = os.fspath(study)
            if isinstance(study, str) and text.lstrip().startswith("{"):
                return text
            try:
                return pathlib.Path(text).read_text(encoding="utf-8")
            except OSError as e:
                raise ValueError(f"cannot read the study file {text}: {e.strerror}") from e
        raise TypeError(f"a study is a dict, a file path or JSON text (got {type(study).__name__})")

    def study(self, study_id: str) -> dict[str, Any]:
        """The study record: id, the study with its defaults, state, run counts."""
        return convert.to_dict(self._call("GetStudy", service_pb2.GetStudyRequest(id=study_id)))

    def studies(self, filter: str = "", *, page_size: int = 200) -> list[dict[str, Any]]:
        """Every study (newest first), e.g. filter="state=RUNNING" or "name=paper-A"."""
        return list(self._pages("ListStudies", "studies",
                                lambda token: service_pb2.ListStudiesRequest(
                                    page_size=page_size, page_token=token, filter=filter)))

    def run(self, run_id: str) -> dict[str, Any]:
        """The run record: state, attempts, progress_strain, last_error, worker..."""
        return convert.to_dict(self._call("GetRun", service_pb2.GetRunRequest(id=run_id)))

    def runs(self, study_id: str, filter: str = "", *,
             page_size: int = 1000) -> list[dict[str, Any]]:
        """Every run of a study, in study order, e.g. filter="state=FAILED"."""
        return list(self._pages("ListRuns", "runs",
                                lambda token: service_pb2.ListRunsRequest(
                                    study_id=study_id, page_size=page_size, page_token=token,
                                    filter=filter)))

    def _pages(self, method: str, field: str, make_request) -> Iterator[dict[str, Any]]:
        token = ""
        while True:
            reply = self._call(method, make_request(token))
            for item in getattr(reply, field):
                yield convert.to_dict(item)
            token = reply.next_page_token
            if not token:
                return

    def cancel(self, study_id: str) -> dict[str, Any]:
        """Cancels the study's runs that have not ended; returns the study record."""
        return convert.to_dict(self._call("CancelStudy",
                                          service_pb2.CancelStudyRequest(id=study_id)))

    def events(self, study_id: str, *,
               silence: float = WATCH_SILENCE_SECONDS) -> Iterator[dict[str, Any]]:
        """The study's progress events ({"study", "runs", "final"}) as the server sends them,
        until the final one. A stream that ends before it, or stays silent for `silence`
        seconds, raises Unavailable. Leaving the loop early leaves the stream open until the
        iterator is garbage-collected: call its close() to end it at once."""
        return self._events_until(study_id, None, silence)

    def watch(self, study_id: str, progress: Callable[[dict[str, Any]], None] | None = None, *,
              timeout: float | None = None, reconnect: bool = True,
              retry_for: float = WATCH_RETRY_SECONDS,
              silence: float = WATCH_SILENCE_SECONDS) -> dict[str, Any]:
        """Waits until the study ends and returns its final record.

        progress, if given, is called with every event ({"study", "runs": [per-run progress:
        state, phase, strain, target_strain, q_over_p, seconds_left...], "final"}).
        reconnect: a server that goes away (or a stream silent for `silence` seconds) is
        dialled again every half second, for up to `retry_for` seconds without an answer, as
        `granular watch` does; then the last Unavailable is raised. Without reconnect the
        first one is.
        timeout: seconds in all, then DeadlineExceeded.
        """
        deadline = None if timeout is None else time.monotonic() + timeout
        last_contact = time.monotonic()
        while True:
            events = self._events_until(study_id, deadline, silence)
            try:
                while True:
                    try:
                        event = next(events)
                    except GranularError as e:
                        if not reconnect or e.code not in _RETRIED:
                            raise
                        lost = e
                        if isinstance(e, _Silent):
                            self._redial()
                        break
                    last_contact = time.monotonic()
                    # Outside the try above: an error of the callback's own is not a lost
                    # stream.
                    if progress is not None:
                        progress(event)
                    if event["final"]:
                        return event["study"]
            finally:
                events.close()
            now = time.monotonic()
            if now - last_contact >= retry_for:
                raise lost
            if deadline is not None and now >= deadline:
                raise from_rpc_error(_Timeout(study_id, lost), "WatchStudy") from lost
            time.sleep(0.5)

    def _events_until(self, study_id: str, deadline: float | None, silence: float):
        left = None if deadline is None else max(0.001, deadline - time.monotonic())
        call = self._stub.WatchStudy(service_pb2.WatchStudyRequest(id=study_id), timeout=left)
        silent = threading.Event()
        timer: threading.Timer | None = None

        def arm():
            nonlocal timer
            timer = threading.Timer(silence, lambda: (silent.set(), call.cancel()))
            timer.daemon = True
            timer.start()

        final = False
        try:
            arm()
            for message in call:
                timer.cancel()  # the consumer's time does not count as the server's silence
                event = convert.to_dict(message)
                final = event["final"]
                yield event
                if final:
                    return
                arm()
        except grpc.RpcError as e:
            if silent.is_set():
                raise _Silent(grpc.StatusCode.UNAVAILABLE,
                              f"no event from {self.server} for {silence:g} s (the server "
                              "resends the state every 10 s): the connection is taken as lost",
                              "WatchStudy") from None
            if e.code() == grpc.StatusCode.DEADLINE_EXCEEDED:
                raise from_rpc_error(_Timeout(study_id), "WatchStudy") from None
            raise from_rpc_error(e, "WatchStudy") from None
        finally:
            if timer is not None:
                timer.cancel()
            call.cancel()
        if not final:
            raise Unavailable(grpc.StatusCode.UNAVAILABLE,
                              f"the stream from {self.server} ended before the study did",
                              "WatchStudy")

    def results(self, study_id: str) -> list[dict[str, Any]]:
        """The steady state of every succeeded run, in study order: solid_fraction, q_over_p,
        p, coordination, floating_fraction as {"mean", "std"}; the compression; the run's
        warnings; the solve's own checks; `details` (the worker's report, parsed)."""
        reply = self._call("GetResults", service_pb2.GetResultsRequest(study_id=study_id))
        return [convert.to_dict(r) for r in reply.results]

    def pending(self, study_id: str) -> list[dict[str, Any]]:
        """The runs of a study that have no result yet."""
        reply = self._call("GetResults", service_pb2.GetResultsRequest(study_id=study_id))
        return [convert.to_dict(r) for r in reply.pending]

    def results_dataframe(self, study_id: str):
        """results() as a pandas DataFrame, one row per run, {mean, std} pairs as NAME_mean and
        NAME_std columns (needs pandas)."""
        return convert.dataframe([convert.flatten_result(r) for r in self.results(study_id)])

    def series(self, run_id: str, *, page_size: int = 20000) -> dict[str, list]:
        """A run's time series, every row: {column: [values...]}, the columns of MetricRow
        (step, strain, time, solid_fraction, sxx, syy, sxy, p, q, q_over_p, coordination, ...)."""
        columns: dict[str, list] = {
            f.name: [] for f in service_pb2.MetricRow.DESCRIPTOR.fields}
        token = ""
        while True:
            reply = self._call("GetSeries", service_pb2.GetSeriesRequest(
                run_id=run_id, page_size=page_size, page_token=token))
            for row in reply.rows:
                for name, values in columns.items():
                    values.append(getattr(row, name))
            token = reply.next_page_token
            if not token:
                return columns

    def series_dataframe(self, run_id: str):
        """series() as a pandas DataFrame (needs pandas)."""
        return convert.dataframe(self.series(run_id))

    def frame(self, run_id: str, *, index: int | None = None, strain: float | None = None,
              what: str = "all", bins: int | None = None,
              class_width: float | None = None,
              from_strain: float | None = None) -> dict[str, Any]:
        """The microstructure of a stored frame (the last one unless index= or strain= says
        otherwise): {"frame_index", "frame_count", "strain", "step", "analysis": the analysis
        (stress, fabric, contact network, shape classes, orientation; docs/analysis.md)}.
        what: "all", "stress", "fabric", "classes" or "orientation".
        from_strain= asks for a window instead: every stored frame from that strain on,
        analysed together ("analysis" then holds the scalars' means and spreads and the pooled
        distributions; "window_frames" how many frames it took)."""
        if from_strain is not None:
            if index is not None or strain is not None:
                raise ValueError("give a frame (index or strain) or a window (from_strain), "
                                 "not both")
            request = service_pb2.QueryFrameRequest(run_id=run_id, what=what,
                                                    from_strain=float(from_strain))
        else:
            request = service_pb2.QueryFrameRequest(run_id=run_id,
                                                    frame=_frame_selector(index, strain),
                                                    what=what)
        if bins is not None:
            request.bins = int(bins)
        if class_width is not None:
            request.class_width = float(class_width)
        return convert.to_dict(self._call("QueryFrame", request))

    def picture(self, run_id: str, *, index: int | None = None, strain: float | None = None,
                colouring: str = "activity", hide_forces: bool = False,
                width_px: float | None = None,
                path: str | os.PathLike[str] | None = None) -> dict[str, Any]:
        """An SVG picture of a stored frame: {"svg", "frame_index", "strain"}; also written to
        `path` when given. colouring: "activity" (floating grains apart), "lambda" or "none"."""
        request = service_pb2.GetPictureRequest(run_id=run_id,
                                                frame=_frame_selector(index, strain),
                                                colouring=colouring, hide_forces=hide_forces)
        if width_px is not None:
            request.width_px = float(width_px)
        reply = convert.to_dict(self._call("GetPicture", request))
        if path is not None:
            pathlib.Path(path).write_text(reply["svg"], encoding="utf-8")
        return reply


class _Silent(Unavailable):
    """A watch's stream that stayed silent past its limit."""


def _not_json(value):
    raise TypeError(f"a study holds a {type(value).__name__}, which has no JSON form")


class _Timeout(grpc.RpcError):
    """The client's own deadline for a watch, in the shape from_rpc_error reads."""

    def __init__(self, study_id: str, lost: GranularError | None = None):
        super().__init__()
        self._study_id = study_id
        self._lost = lost

    def code(self):
        return grpc.StatusCode.DEADLINE_EXCEEDED

    def details(self):
        text = f"study {self._study_id} had not ended when the watch's timeout ran out"
        return text if self._lost is None else f"{text} (the server was lost: {self._lost})"

    def trailing_metadata(self):
        return ()
