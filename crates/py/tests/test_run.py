"""tiltsim.run and tiltsim.read_log: a software-in-the-loop run from Python and its MCAP
log read back, checked against facts that do not come from the code under test: hover
statics (the rotors carry the weight, the altitude holds), the logging rate of the
scenario file, determinism, the Rust error text for bad scenarios, and the log opened
with the official MCAP reader (PyPI ``mcap``, ``mcap.reader.make_reader``) decoded here
with ``json`` per the channels' encodings.

The runs use a copy of ``assets/scenarios/evtol_hover.toml`` shortened to 2 s and logged
at 50 Hz (instead of the default 100 Hz) so that the spacing check means something.
"""

from __future__ import annotations

import doctest
import json
import math
import sys
from pathlib import Path
from typing import Any, Dict, List

import numpy as np
import pytest

import tiltsim
from log_format import LOG_FORMAT, PROTOBUF_TOPICS, SCHEMAS

G0 = 9.80665
DURATION_S = 2.0
LOG_RATE_HZ = 50.0
ALTITUDE_M = 50.0


def load_toml(text: str) -> Dict[str, Any]:
    """`text` parsed by the standard library's TOML reader (Python 3.11+, else tomli)."""
    try:
        import tomllib
    except ImportError:
        tomllib = pytest.importorskip("tomli")
    return tomllib.loads(text)


def hover_text(root: Path, **replace: str) -> str:
    """The eVTOL hover scenario, 2 s long, logged at 50 Hz, with an absolute aircraft
    path (so the copy can live anywhere); `replace` maps old text to new."""
    text = (root / "assets" / "scenarios" / "evtol_hover.toml").read_text()
    aircraft = (root / "assets" / "aircraft" / "evtol_8prop.toml").as_posix()
    edits = {
        'aircraft = "../aircraft/evtol_8prop.toml"': f'aircraft = "{aircraft}"',
        "duration_s = 10.0": f"duration_s = {DURATION_S}",
        "to_s = 5.0": f"to_s = {DURATION_S}",
        **replace,
    }
    for old, new in edits.items():
        assert old in text, f"evtol_hover.toml no longer holds {old!r}"
        text = text.replace(old, new)
    return f"{text}\n[logging]\nrate_hz = {LOG_RATE_HZ}\n"


@pytest.fixture(scope="module")
def scenario(root: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("scenario") / "evtol_hover_short.toml"
    path.write_text(hover_text(root))
    return path


@pytest.fixture(scope="module")
def log_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("log") / "hover.mcap"


@pytest.fixture(scope="module")
def result(scenario: Path, log_path: Path) -> tiltsim.RunResult:
    return tiltsim.run(scenario, seed=7, log=log_path)


@pytest.fixture(scope="module")
def log(result: tiltsim.RunResult, log_path: Path) -> tiltsim.Log:
    return tiltsim.read_log(log_path)


@pytest.fixture(scope="module")
def evtol(root: Path) -> tiltsim.Aircraft:
    return tiltsim.Aircraft(root / "assets" / "aircraft" / "evtol_8prop.toml")


# --- the run ----------------------------------------------------------------------------


def test_result_shape(result: tiltsim.RunResult, evtol: tiltsim.Aircraft) -> None:
    r = result
    n = round(DURATION_S * LOG_RATE_HZ) + 1
    assert r.names[0] == "time" and list(r.signals) == r.names
    assert len(r) == n and r.time.shape == (n,)
    for name, values in r.signals.items():
        assert isinstance(values, np.ndarray), name
        assert values.dtype == np.float64 and values.shape == (n,), name
        assert np.all(np.isfinite(values)), name
    assert r.time is r.signals["time"] or np.array_equal(r.time, r.signals["time"])
    assert np.array_equal(r["altitude_m"], r.signals["altitude_m"])
    assert "roll_deg" in r and "no_such_signal" not in r
    with pytest.raises(KeyError) as e:
        r["no_such_signal"]
    message = e.value.args[0]  # str(KeyError) quotes its message
    assert message.startswith('unknown signal "no_such_signal"; the run\'s signals are: time, ')
    rotors = evtol.rotor_count
    for i in range(1, rotors + 1):
        assert f"thrust_n_{i}" in r and f"tilt_deg_{i}" in r
    table = r.to_numpy()
    assert table.shape == (n, len(r.names)) and table.dtype == np.float64
    assert np.array_equal(table[:, r.names.index("pitch_deg")], r["pitch_deg"])


def test_time_spacing_is_the_logging_rate(result: tiltsim.RunResult, scenario: Path) -> None:
    assert scenario.read_text().endswith(f"[logging]\nrate_hz = {LOG_RATE_HZ}\n")
    rate = LOG_RATE_HZ
    t = result.time
    assert t[0] == 0.0
    assert t[-1] == pytest.approx(DURATION_S, abs=1e-12)
    np.testing.assert_allclose(np.diff(t), 1.0 / rate, rtol=0, atol=1e-9)
    assert result.simulated_s == pytest.approx(DURATION_S, abs=1e-9)
    assert result.steps == round(DURATION_S / 1e-3)  # the default plant step, 1 ms


def test_hover_holds_its_point(result: tiltsim.RunResult, evtol: tiltsim.Aircraft) -> None:
    r = result
    # Trimmed hover with frozen inputs: over 2 s the altitude, attitude and position hold.
    np.testing.assert_allclose(r["altitude_m"], ALTITUDE_M, atol=1e-3)
    np.testing.assert_allclose(r["climb_rate_mps"], 0.0, atol=1e-3)
    np.testing.assert_allclose(r["down_m"], -r["altitude_m"], atol=1e-6)
    for angle in ("roll_deg", "pitch_deg"):
        assert np.max(np.abs(r[angle])) < 0.05, angle
    for name in ("north_m", "east_m", "airspeed_mps", "ground_speed_mps"):
        assert np.max(np.abs(r[name])) < 1e-2, name
    np.testing.assert_allclose(r["load_factor"], 1.0, atol=1e-3)
    # Statics: the rotors, tilted up to the vertical, carry the weight.
    rotors = range(1, evtol.rotor_count + 1)
    thrust = sum(r[f"thrust_n_{i}"] for i in rotors)
    np.testing.assert_allclose(thrust, evtol.mass_kg * G0, rtol=5e-3)
    for i in rotors:
        np.testing.assert_allclose(r[f"tilt_deg_{i}"], evtol.hover_tilts_deg[i - 1], atol=1e-6)
        # Open loop: the commands stay at the trim.
        cmd = r[f"rotor_speed_cmd_revps_{i}"]
        assert np.all(cmd == cmd[0])


def test_verdict_and_criteria(result: tiltsim.RunResult) -> None:
    r = result
    assert r.passed is True and r.verdict == "PASS" and r.divergence is None
    assert r.seed == 7 and r.name == "eVTOL hover, frozen trim inputs"
    assert [c["signal"] for c in r.criteria] == ["altitude_m", "roll_deg", "pitch_deg"]
    for c in r.criteria:
        assert set(c) == {
            "name",
            "signal",
            "passed",
            "margin",
            "worst_value",
            "worst_time_s",
            "bounds",
        }
        assert c["passed"] is True and c["margin"] > 0, c
        assert 0.0 <= c["worst_time_s"] <= DURATION_S
        assert c["name"] and c["bounds"]
    # worst_value is the signal at the worst sample, margin the distance to the bound.
    alt = r.criteria[0]
    i = int(np.argmin(np.abs(r.time - alt["worst_time_s"])))
    assert alt["worst_value"] == r["altitude_m"][i]
    deviation = np.abs(r["altitude_m"] - r["altitude_m"][0])
    assert alt["margin"] == pytest.approx(0.05 - np.max(deviation), abs=1e-12)
    roll = r.criteria[1]
    i = int(np.argmax(np.abs(r["roll_deg"])))
    assert roll["worst_value"] == r["roll_deg"][i]
    assert roll["margin"] == pytest.approx(0.5 - abs(r["roll_deg"][i]), abs=1e-12)
    assert [e for e in r.events if e["kind"] == "failure"] == []
    assert r.summary_json["result"] == "PASS" and r.summary_json["seed"] == 7
    assert r.summary_json["criteria"][0]["signal"] == "altitude_m"


def test_summary_and_repr(result: tiltsim.RunResult) -> None:
    text = result.summary()
    assert text == str(result)
    assert text.startswith("eVTOL hover, frozen trim inputs (seed 7): PASS")
    assert "criterion" in text and "altitude_m" in text
    assert f"log {result.log_path}" in text
    rep = repr(result)
    assert rep.startswith("RunResult(name='eVTOL hover, frozen trim inputs', seed=7, ")
    assert "verdict=PASS" in rep and "criteria=3/3 met" in rep
    assert f"samples={len(result)}" in rep


def test_determinism(result: tiltsim.RunResult, scenario: Path, log: tiltsim.Log) -> None:
    again = tiltsim.run(scenario, seed=7)
    assert again.log is None and again.log_path is None
    assert again.names == result.names
    for name in result.names:
        assert np.array_equal(again[name], result[name]), name
    assert again.criteria == result.criteria
    # The seed drives the sensor noise only; the open-loop controller ignores the
    # sensors, so another seed flies the same trajectory but logs other sensor samples.
    other = tiltsim.run(scenario, seed=8, log=Path(log.path).with_name("seed8.mcap"))
    assert other.seed == 8
    for name in result.names:
        assert np.array_equal(other[name], result[name]), name
    ours = log.channel("/sensors")
    theirs = tiltsim.read_log(other.log_path).channel("/sensors")
    assert ours.keys() == theirs.keys()
    noisy = [k for k in ours if k != "time" and not np.array_equal(ours[k], theirs[k])]
    assert noisy, "another seed should give other sensor noise"


def test_scenario_as_dict(result: tiltsim.RunResult, scenario: Path) -> None:
    d = load_toml(scenario.read_text())
    r = tiltsim.run(d, seed=7)
    assert r.scenario_path == "<dict>"
    for name in result.names:
        assert np.array_equal(r[name], result[name]), name


def test_a_diverging_run_returns_with_the_divergence(root: Path, tmp_path: Path) -> None:
    # A 3000 m/s wind drives the airspeed far outside anything physical: the run stops
    # with the time and the state named, and still finishes its log.
    storm = {
        "name": "storm",
        "aircraft": root / "assets" / "aircraft" / "uam_6rotor.toml",  # a path-like
        "duration_s": 1.0,
        "initial": {"altitude_m": 1000.0},
        "wind": {"steady_ned_mps": [3000.0, 0, 0]},
    }
    r = tiltsim.run(storm, log=tmp_path / "storm.mcap")
    assert r.passed is False and r.verdict == "DIVERGED"
    d = r.divergence
    assert d is not None
    assert set(d) == {"time_s", "state", "value", "reason", "message"}
    assert 0.0 < d["time_s"] < 1.0 and d["state"] and d["reason"]
    assert d["message"].startswith(f"diverged at t = {d['time_s']:.3f} s: {d['state']} = ")
    assert r.simulated_s < 1.0 and r.time[-1] <= d["time_s"] + 1e-12
    assert any(e["kind"] == "failure" and e["text"] == d["message"] for e in r.events)
    assert "DIVERGED" in r.summary() and d["message"] in r.summary()
    assert r.summary_json["divergence"]["state"] == d["state"]
    log = tiltsim.read_log(tmp_path / "storm.mcap")
    assert log.status["complete"]
    assert d["state"] in log.metadata["outcome"]["divergence"]
    assert len(log.channel("/state")["time"]) == len(r)


def test_scenario_errors_name_file_key_and_reason(root: Path, tmp_path: Path) -> None:
    # A criterion window beyond the run.
    bad = tmp_path / "bad_window.toml"
    bad.write_text(hover_text(root, **{f"to_s = {DURATION_S}": "to_s = 5.0"}))
    with pytest.raises(tiltsim.ConfigError) as e:
        tiltsim.run(bad)
    assert str(e.value) == (
        f"{bad}: criterion[0].to_s: must lie within [0, {DURATION_S:g}], got 5"
    )
    # A criterion on a signal the run does not have.
    bad = tmp_path / "bad_signal.toml"
    bad.write_text(hover_text(root, **{'signal = "roll_deg"': 'signal = "roll_rad"'}))
    with pytest.raises(tiltsim.ConfigError, match=r"criterion\[1\]\.signal: unknown signal"):
        tiltsim.run(bad)
    # An unknown key (serde's own message).
    bad = tmp_path / "bad_key.toml"
    bad.write_text(hover_text(root, **{"altitude_m = 50.0": "altitude_ft = 164.0"}))
    with pytest.raises(tiltsim.ConfigError) as e:
        tiltsim.run(bad)
    assert str(e.value).startswith(str(bad)) and "altitude_ft" in str(e.value)
    # The same errors from a dict name the dict.
    d = load_toml(hover_text(root))
    d["controller"] = {"kind": "pid"}
    with pytest.raises(tiltsim.ConfigError, match=r'^<dict>: controller\.kind: unknown controller "pid"'):
        tiltsim.run(d)
    d = load_toml(hover_text(root))
    d["duration_s"] = None
    with pytest.raises(tiltsim.ConfigError, match=r"^<dict>: duration_s: None has no TOML form"):
        tiltsim.run(d)
    # A missing file is a FileError; bad arguments are TypeError / ValueError.
    with pytest.raises(tiltsim.FileError, match="no_such.toml"):
        tiltsim.run(tmp_path / "no_such.toml")
    with pytest.raises(TypeError, match="^scenario must be a path"):
        tiltsim.run(42)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="^seed must be an int or None"):
        tiltsim.run(tmp_path / "x.toml", seed=1.5)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^seed must lie within"):
        tiltsim.run(tmp_path / "x.toml", seed=-1)
    assert issubclass(tiltsim.ConfigError, tiltsim.TiltsimError)


def test_to_pandas(result: tiltsim.RunResult) -> None:
    # scripts/python-tests installs pandas, so this runs there; a skip elsewhere is shown.
    pytest.importorskip("pandas")
    df = result.to_pandas()
    assert df.index.name == "time" and len(df) == len(result)
    assert list(df.columns) == result.names[1:]
    assert np.array_equal(df.index.to_numpy(), result["time"])
    for name in result.names[1:]:
        assert np.array_equal(df[name].to_numpy(), result[name]), name


def test_to_pandas_without_pandas(
    result: tiltsim.RunResult, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "pandas", None)  # makes `import pandas` fail
    with pytest.raises(ImportError, match=r"RunResult\.to_pandas\(\) needs pandas"):
        result.to_pandas()


def test_outputs_written(scenario: Path, tmp_path: Path) -> None:
    r = tiltsim.run(scenario, out=tmp_path / "out")
    assert r.files is not None
    assert set(r.files) == {"csv", "json", "svg", "png"}
    csv = np.genfromtxt(r.files["csv"], delimiter=",", names=True)
    assert np.allclose(csv["altitude_m"], r["altitude_m"])
    assert json.loads(Path(r.files["json"]).read_text())["result"] == "PASS"


# --- the log, read back by tiltsim.read_log ----------------------------------------------


def test_read_log_matches_the_run(result: tiltsim.RunResult, log: tiltsim.Log) -> None:
    assert log.status["complete"] and log.status["truncated"] is None
    assert set(SCHEMAS) <= set(log.topics) and "/state" in log
    assert result.log is not None and result.log_path == log.path
    assert log.status["messages"] == result.log["total_messages"]
    assert log.status["expected_messages"] == result.log["messages"]
    state = log.channel("/state")
    n = len(result)
    assert result.log["messages"]["/state"] == n
    assert log.channel_info("/state")["messages"] == n
    np.testing.assert_allclose(state["time"], result.time, atol=1e-9)
    np.testing.assert_allclose(state["time_s"], result.time, atol=1e-12)
    assert np.array_equal(state["pos_ned_m[2]"], result["down_m"])
    np.testing.assert_allclose(np.degrees(state["roll_rad"]), result["roll_deg"], atol=1e-12)
    np.testing.assert_allclose(np.degrees(state["pitch_rad"]), result["pitch_deg"], atol=1e-12)
    assert np.array_equal(state["rotor_speed_revps[0]"], result["rotor_speed_revps_1"])
    info = log.channel_info("/state")
    assert (info["schema_name"], info["schema_encoding"], info["message_encoding"]) == (
        "tiltsim.State",
        "protobuf",
        "protobuf",
    )
    assert log.metadata["scenario"]["text"] == result.scenario_text
    assert log.metadata["run"]["seed"] == "7"
    assert log.metadata["run"]["controller"] == "open_loop"
    events = log.text("/events")
    assert "criterion" in events["kind"]
    table = log.trajectory()
    assert list(table)[0] == "time" and len(table["time"]) == n
    assert repr(log).startswith("Log(path=") and "complete" in repr(log)
    with pytest.raises(KeyError) as e:
        log.channel("/nope")
    assert e.value.args[0] == (
        f'{log.path}: no channel "/nope"; the log\'s topics are: /actuators, /controller, '
        "/events, /forces, /pilot, /pose, /sensors, /state, /tf"
    )


def test_read_log_of_a_cut_file(log: tiltsim.Log, tmp_path: Path) -> None:
    data = Path(log.path).read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) * 2 // 3])
    part = tiltsim.read_log(cut)
    assert not part.status["complete"] and part.status["truncated"]
    full, some = log.channel("/state"), part.channel("/state")
    k = len(some["time"])
    assert 0 < k < len(full["time"])
    for name, values in some.items():
        assert np.array_equal(values, full[name][:k]), name


def test_read_log_errors(tmp_path: Path) -> None:
    not_mcap = tmp_path / "not.mcap"
    not_mcap.write_text("a text file, not an MCAP log\n" * 4)
    with pytest.raises(tiltsim.FileError, match=r"not\.mcap: MCAP log: not an MCAP file"):
        tiltsim.read_log(not_mcap)
    with pytest.raises(tiltsim.FileError, match="missing.mcap"):
        tiltsim.read_log(tmp_path / "missing.mcap")


# --- the log, opened with the official MCAP reader ---------------------------------------


def _proto_message(schema: Any) -> Any:
    """The descriptor (``DescriptorProto``) a protobuf channel's schema names."""
    from google.protobuf.descriptor_pb2 import FileDescriptorSet

    files = FileDescriptorSet.FromString(schema.data).file
    found = [m for fd in files for m in fd.message_type if f"{fd.package}.{m.name}" == schema.name]
    assert len(found) == 1, schema.name
    return found[0]


@pytest.fixture(scope="module")
def official(log_path: Path, result: tiltsim.RunResult) -> Dict[str, Any]:
    """Summary, metadata and every message (topic, log time, schema, decoded message as a
    dict) of our log, read with ``mcap.reader.make_reader``: JSON parsed, protobuf through
    ``mcap-protobuf-support``'s decoder (every field, zeros included)."""
    from google.protobuf.json_format import MessageToDict
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    with log_path.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    messages: List[Any] = []
    factory = DecoderFactory()
    decoders: Dict[int, Any] = {}
    with log_path.open("rb") as f:
        for schema, channel, message in make_reader(f).iter_messages(log_time_order=True):
            if channel.topic in PROTOBUF_TOPICS:
                assert channel.message_encoding == "protobuf", channel.topic
                if channel.id not in decoders:
                    decoders[channel.id] = factory.decoder_for(channel.message_encoding, schema)
                decoded = MessageToDict(
                    decoders[channel.id](message.data),
                    preserving_proto_field_name=True,
                    always_print_fields_with_no_presence=True,
                )
            else:
                assert channel.message_encoding == "json", channel.topic
                decoded = json.loads(message.data)
            messages.append((channel.topic, message, schema, decoded))
    return {"summary": summary, "metadata": metadata, "messages": messages}


def test_official_reader_channels_and_schemas(official: Dict[str, Any]) -> None:
    summary = official["summary"]
    assert summary is not None
    topics = {ch.topic: ch for ch in summary.channels.values()}
    for topic, name in SCHEMAS.items():
        assert topic in topics, topic
        schema = summary.schemas[topics[topic].schema_id]
        assert schema.name == name
    for ch in topics.values():
        schema = summary.schemas[ch.schema_id]
        if ch.topic in PROTOBUF_TOPICS:
            assert schema.encoding == "protobuf" and ch.message_encoding == "protobuf", ch.topic
            assert _proto_message(schema).field, ch.topic
        else:
            assert schema.encoding == "jsonschema" and ch.message_encoding == "json", ch.topic
            body = json.loads(schema.data)
            assert body["type"] == "object" and body["properties"], ch.topic


def test_official_reader_counts(
    official: Dict[str, Any], result: tiltsim.RunResult, log: tiltsim.Log
) -> None:
    summary = official["summary"]
    stats = summary.statistics
    counted: Dict[str, int] = {}
    for topic, *_ in official["messages"]:
        counted[topic] = counted.get(topic, 0) + 1
    assert stats.message_count == len(official["messages"])
    assert result.log is not None
    assert stats.message_count == result.log["total_messages"]
    assert stats.chunk_count == result.log["chunks"]
    for cid, ch in summary.channels.items():
        n = stats.channel_message_counts.get(cid, 0)
        assert n == counted.get(ch.topic, 0) == result.log["messages"][ch.topic], ch.topic
        assert n == log.channel_info(ch.topic)["messages"], ch.topic
    # One /state (and /tf, /pose, /sensors, ...) message per logged sample.
    for topic in ("/state", "/tf", "/pose", "/actuators", "/sensors", "/pilot", "/forces"):
        assert counted[topic] == len(result), topic
    assert stats.message_start_time == 0
    assert stats.message_end_time == round(DURATION_S * 1e9)


def test_official_reader_values(official: Dict[str, Any], result: tiltsim.RunResult) -> None:
    from google.protobuf.descriptor_pb2 import FieldDescriptorProto

    states = [(m, s, d) for topic, m, s, d in official["messages"] if topic == "/state"]
    assert len(states) == len(result)
    fields = _proto_message(states[0][1]).field
    declared = {f.name for f in fields}
    for i, (message, _schema, d) in enumerate(states):
        # Every message holds the fields its schema declares.
        assert set(d) == declared, i
        assert message.sequence == i
        assert message.log_time == message.publish_time == round(result.time[i] * 1e9)
        assert d["time_s"] == pytest.approx(result.time[i], abs=1e-12)
        assert d["pos_ned_m"][2] == result["down_m"][i]
        assert d["pos_ned_m"][0] == result["north_m"][i]
        assert math.degrees(d["roll_rad"]) == pytest.approx(result["roll_deg"][i], abs=1e-12)
        assert math.fsum(q * q for q in d["q_nb"]) == pytest.approx(1.0, abs=1e-12)
        speeds = d["rotor_speed_revps"]
        assert len(speeds) == len(d["tilt_rad"])
        for j, w in enumerate(speeds, start=1):
            assert w == result[f"rotor_speed_revps_{j}"][i]
            assert math.degrees(d["tilt_rad"][j - 1]) == pytest.approx(
                result[f"tilt_deg_{j}"][i], abs=1e-9
            )
    # /tf: Foxglove's world (ENU) from the state's NED position, stamped with the log time
    # (a google.protobuf.Timestamp, an RFC 3339 string in the proto3 JSON mapping).
    from google.protobuf.timestamp_pb2 import Timestamp

    tfs = [(m, d) for topic, m, _s, d in official["messages"] if topic == "/tf"]
    assert len(tfs) == len(result)
    for i, (message, d) in enumerate(tfs):
        assert (d["parent_frame_id"], d["child_frame_id"]) == ("world", "base_link")
        assert d["translation"]["y"] == result["north_m"][i]
        assert d["translation"]["z"] == -result["down_m"][i]
        stamp = Timestamp()
        stamp.FromJsonString(d["timestamp"])
        assert stamp.seconds * 10**9 + stamp.nanos == message.log_time, i
    # Every field is a double or a list of doubles, as its descriptor declares.
    for f in fields:
        value = states[0][2][f.name]
        assert f.type == FieldDescriptorProto.TYPE_DOUBLE, f.name
        if f.label == FieldDescriptorProto.LABEL_REPEATED:
            assert isinstance(value, list) and all(isinstance(x, float) for x in value), f.name
        else:
            assert isinstance(value, float), f.name


def test_official_reader_metadata(official: Dict[str, Any], result: tiltsim.RunResult) -> None:
    meta = official["metadata"]
    assert {"tiltsim", "scenario", "aircraft", "run"} <= set(meta)
    assert meta["tiltsim"]["log_format"] == LOG_FORMAT
    assert meta["tiltsim"]["version"] == tiltsim.__version__
    assert meta["scenario"]["text"] == result.scenario_text
    assert meta["scenario"]["path"] == result.scenario_path
    assert meta["run"]["seed"] == str(result.seed)
    assert meta["run"]["caller"] == "tiltsim.run (Python)"
    assert meta["outcome"]["passed"] == "true"
    assert float(meta["outcome"]["simulated_s"]) == pytest.approx(DURATION_S)
    assert int(meta["outcome"]["steps"]) == result.steps


# --- docs -------------------------------------------------------------------------------


@pytest.mark.parametrize("func", [tiltsim.run, tiltsim.read_log])
def test_docstring_examples_run(func: Any, root: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(root)
    doc = func.__doc__ or ""
    assert ">>>" in doc
    test = doctest.DocTestParser().get_doctest(doc, {}, func.__name__, None, 0)
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE)
    out: list[str] = []
    runner.run(test, out=out.append)
    assert runner.failures == 0, "".join(out)
