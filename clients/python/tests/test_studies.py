"""Submitting, watching, reading results and series, frames and pictures through the Python
client, against a real server and worker; the values are checked against the C++ CLI's."""
from __future__ import annotations

import csv
import io
import json
import xml.etree.ElementTree as ET

import grpc
import pytest

import granular_client as gc
from conftest import cli, start_server, tiny_study
from google.protobuf import json_format

from granular_client import convert
from granular_client._proto.granular.v1 import service_pb2, service_pb2_grpc


def test_health(client):
    assert client.health() == "SERVING"


def test_watch_reports_progress_until_the_study_ends(client, finished_study):
    study_id, events = finished_study
    assert events, "the progress callback was never called"
    assert events[-1]["final"] is True
    assert all(not e["final"] for e in events[:-1])
    last = events[-1]
    assert last["study"]["id"] == study_id
    assert last["study"]["counts"]["succeeded"] == 2
    assert [r["state"] for r in last["runs"]] == ["SUCCEEDED", "SUCCEEDED"]
    # Each run's strain only grows from event to event (but for round-off: the last event says
    # the target itself), and ends at the target.
    for k in range(2):
        strains = [e["runs"][k]["strain"] for e in events]
        assert all(b >= a - 1e-12 for a, b in zip(strains, strains[1:])), strains
        assert strains[-1] == pytest.approx(0.06, abs=1e-9)


def test_study_and_runs_records(client, finished_study):
    study_id, _ = finished_study
    record = client.study(study_id)
    assert record["state"] == "SUCCEEDED"
    assert record["study"]["case"] == "A"
    assert record["study"]["particles"] == 60
    assert record["study"]["size_spans"] == [0, 0.5]
    assert isinstance(record["create_time_ms"], int)
    runs = client.runs(study_id)
    assert [r["size_span"] for r in runs] == [0, 0.5]
    assert all(r["state"] == "SUCCEEDED" and r["seed"] == 1 for r in runs)
    assert client.run(runs[1]["id"]) == runs[1]
    assert client.runs(study_id, filter="state=FAILED") == []
    assert study_id in [s["id"] for s in client.studies()]


def test_results_equal_the_clis(client, service, finished_study):
    # The CLI prints the reply in protobuf's JSON form; read back into the message and
    # converted the same way, every field of every result must be equal, bit for bit.
    study_id, _ = finished_study
    results = client.results(study_id)
    from_cli = json.loads(cli(service, "results", study_id, "--json"))
    assert len(results) == len(from_cli["results"]) == 2
    reply = json_format.ParseDict(from_cli, service_pb2.GetResultsResponse())
    assert results == [convert.to_dict(r) for r in reply.results]
    first = results[0]
    assert first["shape_case"] == "A" and first["rows"] > 0
    assert isinstance(first["details"], dict) and isinstance(first["seed"], int)
    assert set(first["q_over_p"]) == {"mean", "std"}
    assert client.pending(study_id) == []


def test_results_dataframe(client, finished_study):
    pandas = pytest.importorskip("pandas")
    study_id, _ = finished_study
    frame = client.results_dataframe(study_id)
    assert isinstance(frame, pandas.DataFrame)
    rows = [convert.flatten_result(r) for r in client.results(study_id)]
    assert frame.to_dict("records") == rows
    assert {"q_over_p_mean", "q_over_p_std", "solid_fraction_mean", "size_span"} <= set(
        frame.columns)
    assert "details" not in frame.columns


def test_series_equal_the_clis_csv(client, service, finished_study):
    study_id, _ = finished_study
    run = client.runs(study_id)[0]
    series = client.series(run["id"])
    rows = list(csv.DictReader(io.StringIO(cli(service, "series", run["id"]))))
    assert len(series["strain"]) == len(rows) > 5
    assert all(len(v) == len(rows) for v in series.values())
    assert series["strain"] == sorted(series["strain"])
    assert series["strain"][-1] == pytest.approx(0.06, abs=1e-9)
    # Every column the CSV has, every row (the CSV's own names for three of them).
    names = {"sigma_xx": "sxx", "sigma_yy": "syy", "sigma_xy": "sxy"}
    compared = 0
    for column in rows[0]:
        mine = series[names.get(column, column)]
        for k, row in enumerate(rows):
            assert mine[k] == pytest.approx(float(row[column]), rel=1e-12, abs=1e-300), (
                column, k)
        compared += 1
    assert compared >= 18
    # Small pages give the same rows.
    assert client.series(run["id"], page_size=3) == series
    pandas = pytest.importorskip("pandas")
    frame = client.series_dataframe(run["id"])
    assert isinstance(frame, pandas.DataFrame)
    assert frame.to_dict("list") == series


def test_frames_by_index_and_strain(client, finished_study):
    study_id, _ = finished_study
    run_id = client.runs(study_id)[1]["id"]
    last = client.frame(run_id)
    count = last["frame_count"]
    assert count >= 2 and last["frame_index"] == count - 1
    assert set(last["analysis"]) >= {"stress", "fabric"}
    first = client.frame(run_id, index=0, what="stress")
    assert first["frame_index"] == 0 and first["strain"] <= last["strain"]
    nearest = client.frame(run_id, strain=last["strain"] + 1.0)
    assert nearest["frame_index"] == count - 1
    with pytest.raises(gc.InvalidArgument) as e:
        client.frame(run_id, index=count + 5)
    assert e.value.field == "frame.index" and str(count + 5) in e.value.message
    with pytest.raises(gc.InvalidArgument) as e:
        client.frame(run_id, bins=1)
    assert e.value.field == "bins"
    with pytest.raises(ValueError):
        client.frame(run_id, index=0, strain=0.1)
    # A window of the last two frames: their scalars' mean.
    window = client.frame(run_id, from_strain=client.frame(run_id, index=count - 2)["strain"])
    assert window["window_frames"] == 2 and window["frame_index"] == count - 2
    frames = [client.frame(run_id, index=k)["analysis"] for k in (count - 2, count - 1)]
    mean = sum(f["solid_fraction"] for f in frames) / 2
    assert window["analysis"]["scalars"]["solid_fraction"]["mean"] == pytest.approx(mean, rel=1e-12)
    with pytest.raises(gc.NotFound):
        client.frame(run_id, from_strain=last["strain"] + 1.0)
    with pytest.raises(ValueError):
        client.frame(run_id, index=0, from_strain=0.0)


def test_picture_is_svg(client, finished_study, tmp_path):
    study_id, _ = finished_study
    run_id = client.runs(study_id)[0]["id"]
    picture = client.picture(run_id, colouring="lambda", path=tmp_path / "frame.svg")
    root = ET.fromstring(picture["svg"])
    assert root.tag.endswith("svg")
    assert (tmp_path / "frame.svg").read_text() == picture["svg"]
    assert picture["strain"] == pytest.approx(client.frame(run_id)["strain"])


def test_a_bad_study_names_the_field(client):
    with pytest.raises(gc.InvalidArgument) as e:
        client.submit(tiny_study("bad span", sizeSpans=[0, 1.2]))
    assert e.value.field == "study.size_spans[1]"
    assert "1.2" in e.value.violations[0].description
    assert isinstance(e.value, ValueError)
    with pytest.raises(gc.InvalidArgument) as e:
        client.submit(tiny_study("unknown field", sizeSpan=[0]))
    assert "sizeSpan" in str(e.value)
    with pytest.raises(ValueError, match="cannot read the study file"):
        client.submit("/nonexistent/study.json")
    with pytest.raises(TypeError):
        client.submit(42)


def test_an_unknown_study_is_not_found(client):
    with pytest.raises(gc.NotFound) as e:
        client.study("st-0123456789abcdef")
    assert isinstance(e.value, LookupError)
    assert e.value.resource is not None
    assert "st-0123456789abcdef" in e.value.resource.name
    with pytest.raises(gc.NotFound):
        list(client.events("st-0123456789abcdef"))


def test_submit_is_idempotent_by_request_id(client, tmp_path):
    path = tmp_path / "study.json"
    path.write_text(json.dumps(tiny_study("idempotent", sizeSpans=[0.25], targetStrain=0.01)))
    first = client.submit(path, request_id="pytest-idempotent-1")
    again = client.submit(str(path), request_id="pytest-idempotent-1")
    assert first["existed"] is False and again["existed"] is True
    assert again["study"]["id"] == first["study"]["id"]
    assert first["run_count"] == 1 and len(first["runs"]) == 1
    client.watch(first["study"]["id"], timeout=300)


def test_cancel_ends_the_study(client):
    submitted = client.submit(tiny_study("to cancel", targetStrain=50.0))
    study_id = submitted["study"]["id"]
    record = client.cancel(study_id)
    assert record["cancel_requested"] is True
    final = client.watch(study_id, timeout=120)
    assert final["state"] == "CANCELLED"
    assert final["counts"]["cancelled"] == 2


def test_watch_timeout(client):
    submitted = client.submit(tiny_study("slow", sizeSpans=[0.1], targetStrain=50.0))
    study_id = submitted["study"]["id"]
    try:
        with pytest.raises(gc.DeadlineExceeded) as e:
            client.watch(study_id, timeout=0.5)
        assert study_id in str(e.value)
        assert isinstance(e.value, TimeoutError)
    finally:
        client.cancel(study_id)
        client.watch(study_id, timeout=120)


def test_a_reply_over_4_mib_is_read(tmp_path):
    # 70 studies with 64 KiB descriptions (the most a study may carry) listed in one page: a
    # reply of about 4.6 MB, beyond gRPC's default 4 MiB, which the client's ceiling lets
    # through where a default channel is refused. No worker: the runs stay queued.
    server, address = start_server(tmp_path / "server")
    try:
        with gc.Client(address) as c:
            for k in range(70):
                c.submit(tiny_study(f"large {k}", description="d" * 65536))
            studies = c.studies(page_size=100)
            assert len(studies) == 70
            assert all(len(s["study"]["description"]) == 65536 for s in studies)
        with grpc.insecure_channel(address) as plain:
            stub = service_pb2_grpc.StudyServiceStub(plain)
            with pytest.raises(grpc.RpcError) as e:
                stub.ListStudies(service_pb2.ListStudiesRequest(page_size=100), timeout=30)
            assert e.value.code() == grpc.StatusCode.RESOURCE_EXHAUSTED
    finally:
        server.stop()
