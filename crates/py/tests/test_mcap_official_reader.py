"""A tiltsim MCAP run log opened with the official MCAP reader (PyPI ``mcap``).

Skipped unless the environment variable ``TILTSIM_MCAP_SAMPLE`` names a log, e.g. the
synthetic one::

    cargo run -p sim-cli --example mcap_sample -- /tmp/sample.mcap
    TILTSIM_MCAP_SAMPLE=/tmp/sample.mcap pytest crates/py/tests/test_mcap_official_reader.py

(``cargo test -p sim-cli --test mcap_log`` also runs this file against a fresh sample when
``python3`` has ``mcap`` and ``pytest``.) Checks the channels, schema names and encodings,
message counts against the summary's statistics, the metadata records and a few values;
for the synthetic log (metadata ``run.generator == "synthetic"``) the values are checked
against the formulas of ``sim_cli::log_mcap::synthetic_state``.

Log format 3: ``/state``, ``/forces``, ``/actuators``, ``/sensors``, ``/pilot``,
``/controller``, ``/tf`` and ``/pose`` are protobuf (decoded here with
``mcap-protobuf-support``, PyPI ``mcap-protobuf-support``; ``/tf`` and ``/pose`` with
Foxglove's schemas, whose time is a ``google.protobuf.Timestamp``), ``/events`` JSON.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any, Dict, Iterator, List, Tuple

import pytest
from log_format import LOG_FORMAT, PROTOBUF_TOPICS, SCHEMAS

SAMPLE = os.environ.get("TILTSIM_MCAP_SAMPLE", "")

pytestmark = pytest.mark.skipif(
    not SAMPLE, reason="TILTSIM_MCAP_SAMPLE does not name a tiltsim MCAP log"
)

Decoded = Tuple[str, int, Dict[str, Any]]


@pytest.fixture(scope="module")
def sample() -> Path:
    path = Path(SAMPLE)
    assert path.is_file(), f"TILTSIM_MCAP_SAMPLE={SAMPLE}: no such file"
    return path


def _reader(f: Any) -> Any:
    from mcap.reader import make_reader  # the official reader; required when SAMPLE is set

    return make_reader(f)


@pytest.fixture(scope="module")
def summary(sample: Path) -> Any:
    with sample.open("rb") as f:
        s = _reader(f).get_summary()
    assert s is not None, "the log has no summary: its writer did not finish it"
    return s


def _decoded(schema: Any, channel: Any, data: bytes, decoders: Dict[int, Any]) -> Dict[str, Any]:
    """A message as a dict: JSON parsed, protobuf through the official decoder."""
    if channel.message_encoding == "json":
        return json.loads(data)
    from google.protobuf.json_format import MessageToDict
    from mcap_protobuf.decoder import DecoderFactory

    if channel.id not in decoders:
        decoders[channel.id] = DecoderFactory().decoder_for(channel.message_encoding, schema)
    return MessageToDict(
        decoders[channel.id](data),
        preserving_proto_field_name=True,
        always_print_fields_with_no_presence=True,
    )


@pytest.fixture(scope="module")
def messages(sample: Path) -> List[Decoded]:
    decoders: Dict[int, Any] = {}

    def decoded() -> Iterator[Decoded]:
        with sample.open("rb") as f:
            for schema, channel, message in _reader(f).iter_messages():
                yield channel.topic, message.log_time, _decoded(
                    schema, channel, message.data, decoders
                )

    return list(decoded())


@pytest.fixture(scope="module")
def metadata(sample: Path) -> Dict[str, Dict[str, str]]:
    with sample.open("rb") as f:
        return {m.name: dict(m.metadata) for m in _reader(f).iter_metadata()}


def test_channels_and_schemas(summary: Any) -> None:
    topics = {ch.topic: ch for ch in summary.channels.values()}
    for topic, name in SCHEMAS.items():
        assert topic in topics, f"no channel {topic}"
        schema = summary.schemas[topics[topic].schema_id]
        assert schema.name == name
    from google.protobuf.descriptor_pb2 import FileDescriptorSet

    for ch in topics.values():
        schema = summary.schemas[ch.schema_id]
        if ch.topic in PROTOBUF_TOPICS:
            assert schema.encoding == "protobuf", ch.topic
            assert ch.message_encoding == "protobuf", ch.topic
            files = FileDescriptorSet.FromString(schema.data).file
            declared = {f"{fd.package}.{m.name}" for fd in files for m in fd.message_type}
            assert schema.name in declared, ch.topic
            # Every file a file imports comes before it in the set.
            names = [fd.name for fd in files]
            for k, fd in enumerate(files):
                assert set(fd.dependency) <= set(names[:k]), (ch.topic, fd.name)
        else:
            assert schema.encoding == "jsonschema", ch.topic
            assert ch.message_encoding == "json", ch.topic
            body = json.loads(schema.data)
            assert body["type"] == "object" and "properties" in body, ch.topic
    (state_file,) = FileDescriptorSet.FromString(
        summary.schemas[topics["/state"].schema_id].data
    ).file
    state = next(m for m in state_file.message_type if m.name == "State")
    assert {"time_s", "pos_ned_m", "q_nb", "rotor_speed_revps"} <= {f.name for f in state.field}


def test_counts_match_the_statistics(summary: Any, messages: List[Decoded]) -> None:
    counted: Dict[str, int] = {}
    for topic, _t, _m in messages:
        counted[topic] = counted.get(topic, 0) + 1
    stats = summary.statistics
    assert stats.message_count == len(messages)
    for cid, ch in summary.channels.items():
        assert stats.channel_message_counts.get(cid, 0) == counted.get(ch.topic, 0), ch.topic
    # /tf and /pose come with every /state message.
    assert counted["/state"] > 0
    assert counted["/tf"] == counted["/pose"] == counted["/state"]


def test_metadata(metadata: Dict[str, Dict[str, str]]) -> None:
    assert {"tiltsim", "scenario", "aircraft", "run"} <= set(metadata)
    assert metadata["tiltsim"]["log_format"] == LOG_FORMAT
    assert metadata["tiltsim"]["version"]
    assert {"path", "text"} <= set(metadata["scenario"])
    assert {"path", "text"} <= set(metadata["aircraft"])


def test_values(messages: List[Decoded], metadata: Dict[str, Dict[str, str]]) -> None:
    from google.protobuf.timestamp_pb2 import Timestamp

    states = [(t, m) for topic, t, m in messages if topic == "/state"]
    tfs = {t: m for topic, t, m in messages if topic == "/tf"}
    poses = {t: m for topic, t, m in messages if topic == "/pose"}
    synthetic = metadata.get("run", {}).get("generator") == "synthetic"
    for log_time, m in states[:: max(1, len(states) // 50)]:
        assert m["time_s"] == pytest.approx(log_time * 1e-9, abs=1e-9)
        assert math.fsum(q * q for q in m["q_nb"]) == pytest.approx(1.0, abs=1e-9)
        tf = tfs[log_time]
        assert (tf["parent_frame_id"], tf["child_frame_id"]) == ("world", "base_link")
        # google.protobuf.Timestamp, in the proto3 JSON mapping an RFC 3339 string.
        stamp = Timestamp()
        stamp.FromJsonString(tf["timestamp"])
        assert stamp.seconds * 10**9 + stamp.nanos == log_time
        pose = poses[log_time]
        assert pose["timestamp"] == tf["timestamp"] and pose["frame_id"] == "world"
        assert pose["pose"] == {"position": tf["translation"], "orientation": tf["rotation"]}
        n, e, d = m["pos_ned_m"]
        tr = tf["translation"]
        assert (tr["x"], tr["y"], tr["z"]) == pytest.approx((e, n, -d))
        w, x, y, z = m["q_nb"]
        s = math.sqrt(0.5)
        rot = tf["rotation"]
        expected = (s * (x + y), s * (x - y), s * (w - z), s * (w + z))
        assert (rot["x"], rot["y"], rot["z"], rot["w"]) == pytest.approx(expected)
        if synthetic:
            t = m["time_s"]
            assert m["pos_ned_m"] == pytest.approx(
                [10 * math.sin(t), 5 * math.cos(t), -100 - t], abs=1e-12
            )
            assert m["rotor_speed_revps"][3] == pytest.approx(53 + math.sin(t), abs=1e-12)
            assert m["yaw_rad"] == pytest.approx(0.5 * math.sin(0.5 * t), abs=1e-12)
    if synthetic:
        kinds = [m["kind"] for topic, _t, m in messages if topic == "/events"]
        assert kinds == ["info", "criterion"]
