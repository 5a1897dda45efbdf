"""Tokens, addresses and unreachable servers, against a real server started with --tokens."""
from __future__ import annotations

import socket
import subprocess

import pytest

import granular_client as gc
from conftest import start_server, tiny_study

READER = "reader-" + "r" * 32
SUBMITTER = "submitter-" + "s" * 32


@pytest.fixture(scope="module")
def secured(tmp_path_factory):
    folder = tmp_path_factory.mktemp("secured")
    tokens = folder / "tokens"
    tokens.write_text(f"reader {READER}\nsubmitter {SUBMITTER}\n")
    tokens.chmod(0o600)
    server, address = start_server(folder / "server", "--tokens", str(tokens))
    yield address, folder
    server.stop()


def test_calls_need_a_known_token(secured):
    address, _ = secured
    with gc.Client(address, token="") as anonymous:
        with pytest.raises(gc.Unauthenticated):
            anonymous.studies()
    with gc.Client(address, token="x" * 40) as unknown:
        with pytest.raises(gc.Unauthenticated):
            unknown.studies()
    # Health is open: a load balancer has no token.
    with gc.Client(address, token="") as anonymous:
        assert anonymous.health() == "SERVING"


def test_roles(secured, tmp_path):
    address, _ = secured
    token_file = tmp_path / "submitter.token"
    token_file.write_text(f"  {SUBMITTER}  \nignored second line\n")
    with gc.Client(address, token_file=token_file) as submitter:
        study_id = submitter.submit(tiny_study("by token"))["study"]["id"]
    with gc.Client(address, token=READER) as reader:
        assert reader.study(study_id)["id"] == study_id
        with pytest.raises(gc.PermissionDenied) as e:
            reader.submit(tiny_study("by a reader"))
        assert e.value.method == "SubmitStudy"
        with pytest.raises(gc.PermissionDenied):
            reader.cancel(study_id)


def test_token_from_the_environment(secured, monkeypatch, tmp_path):
    address, _ = secured
    monkeypatch.setenv("GRANULAR_SERVER", address)
    monkeypatch.setenv("GRANULAR_TOKEN", READER)
    monkeypatch.delenv("GRANULAR_TOKEN_FILE", raising=False)
    with gc.Client() as c:
        assert c.server == address
        c.studies()
    empty = tmp_path / "empty.token"
    empty.write_text("\n")
    monkeypatch.setenv("GRANULAR_TOKEN_FILE", str(empty))
    with pytest.raises(ValueError, match="empty"):
        gc.Client()


def test_a_token_is_not_sent_in_clear_beyond_loopback():
    with pytest.raises(ValueError, match="unencrypted"):
        gc.Client("192.0.2.10:50051", token=READER)
    with pytest.raises(ValueError, match="unencrypted"):
        gc.Client("example.org:50051", token=READER)
    gc.Client("[::1]:50051", token=READER).close()
    gc.Client("localhost:50051", token=READER).close()


def test_bad_addresses_and_files(tmp_path):
    with pytest.raises(ValueError, match="99999"):
        gc.Client("127.0.0.1:99999")
    with pytest.raises(ValueError, match="cannot read the CA"):
        gc.Client("127.0.0.1:50051", tls_ca=tmp_path / "missing.crt")
    not_pem = tmp_path / "ca.crt"
    not_pem.write_text("hello")
    with pytest.raises(ValueError, match="no PEM"):
        gc.Client("127.0.0.1:50051", tls_ca=not_pem)
    with pytest.raises(ValueError, match="timeout"):
        gc.Client("127.0.0.1:50051", timeout=0)


def test_an_unreachable_server_is_unavailable():
    with socket.socket() as s:  # a port nobody listens on once closed
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with gc.Client(f"127.0.0.1:{port}", timeout=2) as c:
        with pytest.raises(gc.Unavailable) as e:
            c.health()
        assert isinstance(e.value, ConnectionError)


def _openssl(*args: str, cwd) -> None:
    subprocess.run(["openssl", *args], cwd=cwd, check=True, capture_output=True)


def test_tls_with_a_token(tmp_path):
    # A throw-away CA and a certificate for 127.0.0.1, as docs/service.md sets one up.
    _openssl("req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1",
             "-nodes", "-days", "2", "-subj", "/CN=test-ca", "-keyout", "ca.key", "-out",
             "ca.crt", cwd=tmp_path)
    _openssl("req", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes",
             "-subj", "/CN=localhost", "-keyout", "server.key", "-out", "server.csr", cwd=tmp_path)
    (tmp_path / "san.ext").write_text("subjectAltName=IP:127.0.0.1,DNS:localhost\n")
    _openssl("x509", "-req", "-in", "server.csr", "-CA", "ca.crt", "-CAkey", "ca.key",
             "-CAcreateserial", "-days", "2", "-extfile", "san.ext", "-out", "server.crt",
             cwd=tmp_path)
    tokens = tmp_path / "tokens"
    tokens.write_text(f"reader {READER}\n")
    tokens.chmod(0o600)
    server, address = start_server(tmp_path / "server", "--tls-cert", str(tmp_path / "server.crt"),
                                   "--tls-key", str(tmp_path / "server.key"), "--tokens",
                                   str(tokens))
    try:
        with gc.Client(address, token=READER, tls_ca=tmp_path / "ca.crt") as c:
            assert c.studies() == []
        with gc.Client(address, tls_ca=tmp_path / "ca.crt") as no_token:
            with pytest.raises(gc.Unauthenticated):
                no_token.studies()
        with gc.Client(address, token=READER, timeout=3) as plaintext:
            with pytest.raises(gc.Unavailable):
                plaintext.studies()
    finally:
        server.stop()
