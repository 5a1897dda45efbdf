"""A watch outlives a restart of the server: it waits, then carries on to the study's end."""
from __future__ import annotations

import threading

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
