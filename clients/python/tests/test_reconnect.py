"""A watch outlives a restart of the server: it waits, then carries on to the study's end."""
from __future__ import annotations

import socket
import threading
import time

import pytest

import granular_client as gc
from conftest import Process, program, start_server, tiny_study, wait_for_file


def test_watch_waits_for_a_restarted_server(tmp_path):
    server, address = start_server(tmp_path / "server")
    worker = Process([str(program("worker")), "serve", "--server", address, "--slots", "2",
                      "--work", str(tmp_path / "worker")], tmp_path / "worker.log")
    try:
        with gc.Client(address, timeout=10) as c:
            study_id = c.submit(tiny_study("restart", targetStrain=0.15))["study"]["id"]
            events: list[dict] = []
            first_event = threading.Event()
            outcome: dict = {}

            def progress(event):
                events.append(event)
                first_event.set()

            def watch():
                try:
                    outcome["final"] = c.watch(study_id, progress=progress, timeout=300)
                except Exception as e:  # reported by the assertion below
                    outcome["error"] = e

            thread = threading.Thread(target=watch)
            thread.start()
            assert first_event.wait(60)
            assert not events[-1]["final"]  # the study is still going when the server stops
            server.stop()  # SIGTERM: the stream ends, the watch retries
            seen_before = len(events)
            (tmp_path / "server" / "port").unlink()
            server = Process([str(program("server")), "--listen", address, "--port-file",
                              str(tmp_path / "server" / "port"), "--data",
                              str(tmp_path / "server")], tmp_path / "server-2.log")
            wait_for_file(tmp_path / "server" / "port", server, "the restarted granular-server")
            thread.join(300)
            assert not thread.is_alive()
            assert "error" not in outcome, outcome.get("error")
            assert outcome["final"]["state"] == "SUCCEEDED"
            assert len(events) > seen_before and events[-1]["final"]
    finally:
        worker.stop()
        server.stop()


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_watch_of_an_unreachable_server_gives_up():
    with gc.Client(f"127.0.0.1:{_closed_port()}", timeout=2) as c:
        with pytest.raises(gc.Unavailable):
            c.watch("st-0123456789abcdef", reconnect=False)
        # It went on trying for retry_for before it gave up (a lower bound only: how long the
        # attempts take is the machine's business).
        start = time.monotonic()
        with pytest.raises(gc.Unavailable):
            c.watch("st-0123456789abcdef", retry_for=1.5)
        assert time.monotonic() - start >= 1.5
        # The watch's own timeout first: it says the server was lost.
        with pytest.raises(gc.DeadlineExceeded) as e:
            c.watch("st-0123456789abcdef", timeout=1.0)
        assert "lost" in str(e.value)


class _Proxy:
    """A TCP relay to the server whose connections can be frozen: kept open, passing nothing on
    ever again, as those to a host that died without closing them. New connections relay."""

    def __init__(self, target: str):
        host, port = target.rsplit(":", 1)
        self._target = (host, int(port))
        self._listener = socket.create_server(("127.0.0.1", 0))
        self.address = f"127.0.0.1:{self._listener.getsockname()[1]}"
        self._frozen: set[int] = set()
        self._count = 0
        self.connections = 0
        threading.Thread(target=self._accept, daemon=True).start()

    def freeze(self):
        self._frozen.update(range(self._count))

    def _accept(self):
        while True:
            try:
                a, _ = self._listener.accept()
            except OSError:
                return
            b = socket.create_connection(self._target)
            number, self._count = self._count, self._count + 1
            self.connections += 1
            for src, dst in ((a, b), (b, a)):
                threading.Thread(target=self._pipe, args=(number, src, dst), daemon=True).start()

    def _pipe(self, number, src, dst):
        while True:
            try:
                data = src.recv(65536)
            except OSError:
                return
            if not data:
                return
            if number in self._frozen:
                continue  # swallowed: the other end hears nothing, and nothing is closed
            try:
                dst.sendall(data)
            except OSError:
                return

    def close(self):
        self._listener.close()


def test_a_silent_connection_is_dropped_and_dialled_again(service, client):
    # A study watched through a relay whose connection freezes after the first event: without
    # a limit on the silence the watch would wait forever; with it, it dials a new connection
    # and follows the study to its end.
    study_id = client.submit(tiny_study("silence", sizeSpans=[0.2], targetStrain=0.1))[
        "study"]["id"]
    proxy = _Proxy(service)
    events: list[float] = []
    try:
        with gc.Client(proxy.address, timeout=10) as c:
            def progress(event):
                events.append(time.monotonic())
                if len(events) == 1:
                    proxy.freeze()

            final = c.watch(study_id, progress=progress, silence=2.0, timeout=120)
        assert final["state"] == "SUCCEEDED"
        assert proxy.connections >= 2
        assert max(b - a for a, b in zip(events, events[1:])) >= 2.0
    finally:
        proxy.close()


def test_a_token_goes_with_the_stream(tmp_path):
    token = "reader-" + "q" * 32
    submitter = "submitter-" + "p" * 32
    tokens = tmp_path / "tokens"
    tokens.write_text(f"reader {token}\nsubmitter {submitter}\n")
    tokens.chmod(0o600)
    server, address = start_server(tmp_path / "server", "--tokens", str(tokens))
    try:
        with gc.Client(address, token=submitter) as c:
            study_id = c.submit(tiny_study("streamed"))["study"]["id"]
        with gc.Client(address, token=token) as c:
            events = c.events(study_id)
            first = next(events)
            events.close()
            assert first["study"]["id"] == study_id and first["final"] is False
        with gc.Client(address, token="") as anonymous:
            with pytest.raises(gc.Unauthenticated):
                next(anonymous.events(study_id))
    finally:
        server.stop()
