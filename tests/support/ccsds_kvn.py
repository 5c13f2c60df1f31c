"""A strict reader of CCSDS OEM 3.0 (502.0-B-3) and AEM 2.0 (504.0-B-2) KVN files, written from
the standards' tables for the tests: every keyword in its table's order, mandatory ones present,
COMMENT lines only where the standard allows them (after the version line, after META_START, at
the start of the data), nothing between META_STOP and DATA_START (AEM) but blank lines, epochs in
the standard's formats and increasing within START_TIME..STOP_TIME, frames from the SANA list.
It raises KvnError naming the line; on success it returns the segments with their data."""

import re
from dataclasses import dataclass, field
from datetime import datetime, timedelta

# SANA's celestial-body reference frames that the ODM/ADM standards name (Annex B of 502.0-B-3);
# MOD ("mean of date") is not among them: accepted only when the caller allows it.
STANDARD_FRAMES = {"EME2000", "GCRF", "ICRF", "ITRF2000", "ITRF-93", "ITRF-97", "ITRF", "MCI", "TDR", "TEME", "TOD",
                   "ICRF3", "ITRF2005", "ITRF2008", "ITRF2014", "ITRF2020", "J2000"}
TIME_SYSTEMS = {"GMST", "GPS", "MET", "MRT", "SCLK", "TAI", "TCB", "TDB", "TCG", "TT", "UT1", "UTC"}
EPOCH = re.compile(r"^\d{4}-(\d{2}-\d{2}|\d{3})T\d{2}:\d{2}:\d{2}(\.\d+)?Z?$")
NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")


class KvnError(ValueError):
    pass


@dataclass
class Segment:
    metadata: dict
    comments: list = field(default_factory=list)
    data: list = field(default_factory=list)  # (datetime, [floats])


def parse_epoch(text, where):
    if not EPOCH.match(text):
        raise KvnError(f"{where}: {text!r} is not a CCSDS epoch")
    text = text.rstrip("Z")
    date, clock = text.split("T")
    if len(date) == 8:  # YYYY-DDD
        day = datetime.strptime(date, "%Y-%j")
    else:
        day = datetime.strptime(date, "%Y-%m-%d")
    hms, _, fraction = clock.partition(".")
    h, m, s = (int(v) for v in hms.split(":"))
    return day + timedelta(hours=h, minutes=m, seconds=s + (float("0." + fraction) if fraction else 0.0))


class _Lines:
    def __init__(self, text):
        self.items = [(n + 1, line.strip()) for n, line in enumerate(text.split("\n"))]
        self.at = 0

    def skip_blank(self):
        while self.at < len(self.items) and not self.items[self.at][1]:
            self.at += 1

    def peek(self):
        self.skip_blank()
        return self.items[self.at] if self.at < len(self.items) else (None, None)

    def take(self):
        item = self.peek()
        self.at += 1
        return item


def _keyword(line):
    if line.startswith("COMMENT"):
        return "COMMENT", line[7:].strip()
    if " = " not in line and "=" not in line:
        return None, None
    key, _, value = line.partition("=")
    return key.strip(), value.strip()


def _comments(lines):
    out = []
    while True:
        n, line = lines.peek()
        if line is None or not line.startswith("COMMENT"):
            return out
        out.append(lines.take()[1][7:].strip())


def _block(lines, order, mandatory, stop):
    """Keywords of `order` in that order (each once), until `stop`; returns them as a dict."""
    values = {}
    position = 0
    while True:
        n, line = lines.take()
        if line is None:
            raise KvnError(f"end of file before {stop}")
        if line == stop:
            break
        key, value = _keyword(line)
        if key is None:
            raise KvnError(f"line {n}: {line!r} is not KEY = value")
        if key == "COMMENT":
            raise KvnError(f"line {n}: COMMENT is allowed only at the start of a section")
        if key not in order:
            raise KvnError(f"line {n}: {key} is not a keyword of this section")
        index = order.index(key)
        if index < position or key in values:
            raise KvnError(f"line {n}: {key} out of the standard's order")
        if not value:
            raise KvnError(f"line {n}: {key} has no value")
        position = index
        values[key] = value
    missing = [k for k in mandatory if k not in values]
    if missing:
        raise KvnError(f"{stop}: missing {', '.join(missing)}")
    return values


def _header(lines, message):
    n, line = lines.take()
    key, value = _keyword(line or "")
    if key != f"CCSDS_{message}_VERS":
        raise KvnError(f"line {n}: the file must open with CCSDS_{message}_VERS")
    comments = _comments(lines)
    values = {}
    order = ["CLASSIFICATION", "CREATION_DATE", "ORIGINATOR", "MESSAGE_ID"]
    position = 0
    while lines.peek()[1] not in (None, "META_START"):
        n, line = lines.take()
        k, v = _keyword(line)
        if k not in order or order.index(k) < position or k in values:
            raise KvnError(f"line {n}: {line!r} does not belong in the header here")
        position = order.index(k)
        values[k] = v
    for k in ("CREATION_DATE", "ORIGINATOR"):
        if k not in values:
            raise KvnError(f"header: missing {k}")
    parse_epoch(values["CREATION_DATE"], "CREATION_DATE")
    return value, comments, values


def _check_frame(name, where, allow_mod):
    if name in STANDARD_FRAMES or (allow_mod and name == "MOD"):
        return
    raise KvnError(f"{where}: {name} is not a SANA reference frame")


def _check_span(segment, where):
    meta = segment.metadata
    start, stop = parse_epoch(meta["START_TIME"], "START_TIME"), parse_epoch(meta["STOP_TIME"], "STOP_TIME")
    previous = None
    for epoch, _ in segment.data:
        if epoch < start or epoch > stop:
            raise KvnError(f"{where}: epoch {epoch} outside START_TIME..STOP_TIME")
        if previous is not None and epoch <= previous:
            raise KvnError(f"{where}: epochs must increase ({epoch} after {previous})")
        previous = epoch
    if not segment.data:
        raise KvnError(f"{where}: no data lines")


def _data_line(line, n, count):
    fields = line.split()
    if len(fields) not in count:
        raise KvnError(f"line {n}: {len(fields) - 1} values, expected {' or '.join(str(c - 1) for c in count)}")
    epoch = parse_epoch(fields[0], f"line {n}")
    for f in fields[1:]:
        if not NUMBER.match(f):
            raise KvnError(f"line {n}: {f!r} is not a number")
    return epoch, [float(f) for f in fields[1:]]


OEM_METADATA = ["OBJECT_NAME", "OBJECT_ID", "CENTER_NAME", "REF_FRAME", "REF_FRAME_EPOCH", "TIME_SYSTEM", "START_TIME",
                "USEABLE_START_TIME", "USEABLE_STOP_TIME", "STOP_TIME", "INTERPOLATION", "INTERPOLATION_DEGREE"]
OEM_MANDATORY = ["OBJECT_NAME", "OBJECT_ID", "CENTER_NAME", "REF_FRAME", "TIME_SYSTEM", "START_TIME", "STOP_TIME"]


def _message(text, name, version, metadata_order, mandatory, read_segment):
    """Header, then segments of META_START .. META_STOP and what `read_segment` reads after it."""
    lines = _Lines(text)
    found, header_comments, header = _header(lines, name)
    if found != version:
        raise KvnError(f"CCSDS_{name}_VERS = {found}, expected {version}")
    segments = []
    while lines.peek()[1] is not None:
        n, line = lines.take()
        if line != "META_START":
            raise KvnError(f"line {n}: expected META_START, found {line!r}")
        comments = _comments(lines)
        meta = _block(lines, metadata_order, mandatory, "META_STOP")
        if meta["TIME_SYSTEM"] not in TIME_SYSTEMS:
            raise KvnError(f"TIME_SYSTEM {meta['TIME_SYSTEM']} is not a CCSDS time system")
        segment = read_segment(lines, meta, comments)
        _check_span(segment, f"segment {len(segments) + 1}")
        segments.append(segment)
    if not segments:
        raise KvnError("no segment")
    return {"header": header, "comments": header_comments, "segments": segments}


def read_oem(text, allow_mod=False):
    def segment(lines, meta, comments):
        _check_frame(meta["REF_FRAME"], "REF_FRAME", allow_mod)
        if meta["REF_FRAME"] == "MOD" and "REF_FRAME_EPOCH" not in meta:
            raise KvnError("REF_FRAME MOD needs REF_FRAME_EPOCH")
        if ("INTERPOLATION" in meta) != ("INTERPOLATION_DEGREE" in meta):
            raise KvnError("INTERPOLATION and INTERPOLATION_DEGREE go together")
        if "INTERPOLATION" in meta and (meta["INTERPOLATION"] not in ("HERMITE", "LAGRANGE", "LINEAR")
                                        or not meta["INTERPOLATION_DEGREE"].isdigit()):
            raise KvnError("INTERPOLATION must be HERMITE, LAGRANGE or LINEAR with a whole degree")
        out = Segment(meta, comments + _comments(lines))
        while lines.peek()[1] not in (None, "META_START"):
            n, line = lines.take()
            if line.startswith("COMMENT"):
                raise KvnError(f"line {n}: COMMENT inside the ephemeris data")
            if line == "COVARIANCE_START":
                raise KvnError(f"line {n}: covariance is not expected from orbitlab")
            out.data.append(_data_line(line, n, (7, 10)))
        return out

    return _message(text, "OEM", "3.0", OEM_METADATA, OEM_MANDATORY, segment)


AEM_METADATA = ["OBJECT_NAME", "OBJECT_ID", "CENTER_NAME", "REF_FRAME_A", "REF_FRAME_B", "TIME_SYSTEM", "START_TIME",
                "USEABLE_START_TIME", "USEABLE_STOP_TIME", "STOP_TIME", "ATTITUDE_TYPE", "EULER_ROT_SEQ", "ANGVEL_FRAME",
                "INTERPOLATION_METHOD", "INTERPOLATION_DEGREE"]
AEM_MANDATORY = ["OBJECT_NAME", "OBJECT_ID", "REF_FRAME_A", "REF_FRAME_B", "TIME_SYSTEM", "START_TIME", "STOP_TIME",
                 "ATTITUDE_TYPE"]
AEM_VALUES = {"QUATERNION": 5, "QUATERNION/DERIVATIVE": 9, "QUATERNION/ANGVEL": 8, "EULER_ANGLE": 4,
              "EULER_ANGLE/DERIVATIVE": 7, "EULER_ANGLE/ANGVEL": 7, "SPIN": 5, "SPIN/NUTATION": 8, "SPIN/NUTATION_MOM": 8}


def read_aem(text, allow_mod=False):
    def segment(lines, meta, comments):
        body = [f for f in (meta["REF_FRAME_A"], meta["REF_FRAME_B"]) if re.match(r"^SC_BODY_\d+$", f)]
        if len(body) != 1:
            raise KvnError("exactly one of REF_FRAME_A / REF_FRAME_B must be SC_BODY_n")
        other = meta["REF_FRAME_B"] if body[0] == meta["REF_FRAME_A"] else meta["REF_FRAME_A"]
        _check_frame(other, "REF_FRAME_A", allow_mod)
        if meta["ATTITUDE_TYPE"] not in AEM_VALUES:
            raise KvnError(f"ATTITUDE_TYPE {meta['ATTITUDE_TYPE']} is not one of 504.0-B-2's")
        n, line = lines.take()
        if line != "DATA_START":
            raise KvnError(f"line {n}: only blank lines may follow META_STOP before DATA_START, found {line!r}")
        out = Segment(meta, comments + _comments(lines))
        while True:
            n, line = lines.take()
            if line is None:
                raise KvnError("end of file before DATA_STOP")
            if line == "DATA_STOP":
                return out
            if line.startswith("COMMENT"):
                raise KvnError(f"line {n}: COMMENT inside the attitude data")
            epoch, values = _data_line(line, n, (AEM_VALUES[meta["ATTITUDE_TYPE"]],))
            if meta["ATTITUDE_TYPE"].startswith("QUATERNION") and abs(sum(v * v for v in values[:4]) - 1) > 1e-9:
                raise KvnError(f"line {n}: the quaternion is not a unit quaternion")
            out.data.append((epoch, values))

    return _message(text, "AEM", "2.0", AEM_METADATA, AEM_MANDATORY, segment)
