"""Property tests of every reader: given arbitrary bytes or near-valid text, each returns a result
or raises InputError, nothing else; a pose log it returns is finite and strictly increasing.

Each test has a fixed, small example budget (derandomized in tests/conftest.py) so that the suite
stays fast; raise ``FUZZ_EXAMPLES`` locally for a longer search.
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Callable
from functools import reduce
from pathlib import Path
from typing import Any

import numpy as np
from hypothesis import event, given, settings
from hypothesis import strategies as st

from curvitrack.configbase import load_config
from curvitrack.control.mpc_config import MPCConfig
from curvitrack.errors import InputError
from curvitrack.io.nmea import NmeaConfig, read_nmea
from curvitrack.io.poselog import POSE_COLUMNS, PoseLog, read_pose_log
from curvitrack.io.sensor_logs import SENSOR_COLUMNS, SensorLog, read_sensor_log
from curvitrack.io.vessel_tables import KVLCC2_COLUMNS, USV_COLUMNS, read_kvlcc2, read_usv_csv
from curvitrack.studies.chase_study import ChaseStudyConfig

FUZZ_EXAMPLES = int(os.environ.get("CURVITRACK_FUZZ_EXAMPLES", "30"))
fuzz = settings(max_examples=FUZZ_EXAMPLES)

#: cells that reach every branch of the table reader: numbers, non-numbers, empty, huge.
cells = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10**20), 10**20).map(str),
    st.sampled_from(["", "nan", "inf", "-inf", "1e300", "-1e308", "x", " 1 ", '"2"', "1,5"]),
    st.text(max_size=6),
)
#: BOMs, separators and line ends as real files have them.
prefixes = st.sampled_from(["", "\ufeff"])
line_ends = st.sampled_from(["\n", "\r\n", "\r"])


def csv_text(columns: tuple[str, ...]) -> st.SearchStrategy[str]:
    """A header of ``columns`` (sometimes shuffled, cut or extended) and rows of random cells."""
    header = st.one_of(
        st.just(list(columns)),
        st.permutations(list(columns)),
        st.lists(st.sampled_from([*columns, "extra", ""]), max_size=len(columns) + 2),
    )
    rows = st.lists(st.lists(cells, max_size=len(columns) + 2), max_size=12)
    return st.builds(
        lambda bom, names, body, end: bom + end.join(",".join(row) for row in [names, *body]) + end,
        prefixes,
        header,
        rows,
        line_ends,
    )


def raw_or(text: st.SearchStrategy[str]) -> st.SearchStrategy[bytes]:
    """Arbitrary bytes, or ``text`` in UTF-8 (the near-valid files reach the deeper code)."""
    return st.one_of(
        st.binary(max_size=600), text.map(lambda s: s.encode("utf-8", "surrogatepass"))
    )


def read_bytes_with(reader: Callable[[Path], Any], content: bytes, suffix: str = ".csv") -> Any:
    """Write ``content`` to a fresh file and read it; InputError is a valid outcome (None)."""
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"input{suffix}"
        path.write_bytes(content)
        try:
            return reader(path)
        except InputError as error:
            assert str(error).strip(), "an InputError must say what is wrong"
            return None


def check_pose_log(log: PoseLog) -> None:
    """What every returned pose log guarantees."""
    for name in POSE_COLUMNS:
        assert np.all(np.isfinite(getattr(log, name))), name
    assert np.all(np.diff(log.t) > 0)
    assert np.all(np.abs(log.heading) <= math.pi + 1e-12)


@fuzz
@given(raw_or(csv_text(POSE_COLUMNS)), st.booleans())
def test_pose_log_reader(content, skip_bad):
    log = read_bytes_with(lambda path: read_pose_log(path, skip_bad=skip_bad), content)
    if log is not None:
        assert len(log) > 0
        check_pose_log(log)


@fuzz
@given(st.sampled_from(sorted(SENSOR_COLUMNS)).flatmap(lambda k: st.tuples(
    st.just(k), raw_or(csv_text(SENSOR_COLUMNS[k]))
)))  # fmt: skip
def test_sensor_log_reader(case):
    kind, content = case
    log = read_bytes_with(lambda path: read_sensor_log(path, kind), content)
    if isinstance(log, PoseLog):
        check_pose_log(log)
        assert np.all(log.extras["t_received"] >= log.t)
    elif isinstance(log, SensorLog):
        assert np.all(np.isfinite(np.column_stack([log[c] for c in SENSOR_COLUMNS[kind]])))
    else:
        assert log is None


def nmea_sentence(body: str) -> str:
    checksum = reduce(lambda acc, char: acc ^ ord(char), body, 0)
    return f"${body}*{checksum:02X}"


#: NMEA-like lines: sentences with valid checksums and random fields, broken ones, noise.
nmea_fields = st.one_of(
    st.sampled_from(["", "0", "1", "4", "A", "V", "N", "E", "M", "T", "123519.00", "235959.99"]),
    st.sampled_from(["4807.038", "01131.000", "9000.000", "18000.000", "-1", "1e300", "nan"]),
    st.text(alphabet="0123456789.-+eE", max_size=8),
)
nmea_lines = st.one_of(
    st.builds(
        lambda kind, fields: nmea_sentence(",".join([kind, *fields])),
        st.sampled_from(["GPGGA", "GNGGA", "GPHDT", "GPRMC", "GPVTG", "GPGSA", "XXGGA"]),
        st.lists(nmea_fields, max_size=15),
    ),
    st.text(max_size=40),
)


@fuzz
@given(
    raw_or(st.lists(nmea_lines, max_size=30).map("\n".join)),
    st.sampled_from([None, "auto", 12.5]),
    st.sampled_from(["gps", "rtk-fixed"]),
)
def test_nmea_reader(content, offset, min_fix):
    config = NmeaConfig(min_fix=min_fix)
    result = read_bytes_with(
        lambda path: read_nmea(path, heading_offset=offset, config=config), content, ".nmea"
    )
    if result is not None:
        check_pose_log(result.log)
        assert result.summary()


@fuzz
@given(raw_or(csv_text((*USV_COLUMNS, "speed"))))
def test_usv_table_reader(content):
    result = read_bytes_with(read_usv_csv, content)
    if result is not None:
        check_pose_log(result.log)
        assert result.summary()


kvlcc2_rows = st.lists(
    st.lists(cells.filter(lambda c: "," not in c), min_size=len(KVLCC2_COLUMNS) - 1, max_size=12),
    max_size=10,
)


@fuzz
@given(
    raw_or(
        st.builds(
            lambda head, rows: head + "\n".join("\t".join(row) for row in rows),
            st.sampled_from(["time x0 y0\nunits\n", "", "one line\n"]),
            kvlcc2_rows,
        )
    ),
    st.sampled_from(["auto", "skip", "uniform"]),
)
def test_kvlcc2_reader(content, repeated_time):
    result = read_bytes_with(lambda path: read_kvlcc2(path, repeated_time=repeated_time), content)
    if result is not None:
        check_pose_log(result.log)
        assert result.summary()


#: TOML-ish documents: tables and keys of the real configs with values of every TOML type.
toml_values = st.one_of(
    st.integers(-(10**6), 10**6).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(
        lambda x: (
            "nan" if math.isnan(x) else ("inf" if x > 0 else "-inf") if math.isinf(x) else repr(x)
        )
    ),
    st.sampled_from(['"fast"', '"daqp"', "true", "[1, 2]", "{ a = 1 }", '"x"', "1979-05-27"]),
)
toml_keys = st.sampled_from(
    ["constraints", "solver", "dt_p", "control_horizon", "attempts", "speed", "seed", "vessel",
     "methods", "min_fix", "offset_min_speed", "unknown", "chase", "mission"]
)  # fmt: skip
toml_text = st.lists(
    st.one_of(
        st.builds(lambda k, v: f"{k} = {v}", toml_keys, toml_values),
        st.builds(lambda k: f"[{k}]", toml_keys),
        st.text(max_size=20),
    ),
    max_size=8,
).map("\n".join)


@fuzz
@given(
    raw_or(toml_text), st.sampled_from([MPCConfig, NmeaConfig, ChaseStudyConfig])
)  # fmt: skip
def test_toml_config_reader(content, model):
    config = read_bytes_with(lambda path: load_config(model, path), content, ".toml")
    assert config is None or isinstance(config, model)


#: a deck pose message's values: finite, or what a broken detector publishes.
pose_values = st.one_of(
    st.floats(-1e3, 1e3, allow_nan=False), st.sampled_from([math.nan, math.inf, -math.inf])
)


@fuzz
@given(
    st.sampled_from([".bag", ".mcap"]),
    st.lists(  # (stamp step [s], x, y, z, heading): zero and negative steps repeat / go back
        st.tuples(st.sampled_from([0.0, -0.05, 0.033, 1.0]), *[pose_values] * 4), max_size=8
    ),
    st.one_of(st.just(1.0), st.floats(0.0, 1.0)),  # where the file is cut (1: whole)
    st.lists(st.tuples(st.floats(0.0, 1.0), st.integers(0, 255)), max_size=3),  # bytes set
)
def test_bag_reader(suffix, poses, keep, flips):
    from curvitrack.io.bags import BagWriter, read_bag_poses

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"run{suffix}"
        t = 5.0
        with BagWriter(path) as writer:
            for step, *pose in poses:
                t = max(0.0, t + step)
                writer.pose("/deck_pose", t, pose)
        content = bytearray(path.read_bytes())
        for where, value in flips:
            content[min(int(where * len(content)), len(content) - 1)] = value
        path.write_bytes(bytes(content[: max(1, int(keep * len(content)))]))
        log = read_bytes_with(lambda p: read_bag_poses(p, "/deck_pose"), path.read_bytes(), suffix)
    event("poses read" if log is not None else "InputError")
    if log is not None:
        assert len(log) > 0
        check_pose_log(log)
