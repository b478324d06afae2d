"""What the tests expect of a tiltsim MCAP log (``sim_cli::log_mcap``, log format 3): the
schema name of each standard channel and which of them are protobuf (``/tf`` and
``/pose`` with Foxglove's schemas); ``/events`` is JSON."""

LOG_FORMAT = "3"

SCHEMAS = {
    "/state": "tiltsim.State",
    "/forces": "tiltsim.Forces",
    "/actuators": "tiltsim.Actuators",
    "/sensors": "tiltsim.Sensors",
    "/controller": "tiltsim.Controller",
    "/pilot": "tiltsim.Pilot",
    "/events": "tiltsim.Event",
    "/tf": "foxglove.FrameTransform",
    "/pose": "foxglove.PoseInFrame",
}

PROTOBUF_TOPICS = frozenset(SCHEMAS) - {"/events"}
