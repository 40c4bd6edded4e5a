#!/usr/bin/env python3
"""Independent check of a tethermc MCAP trace with the PyPI `mcap` reader (CRCs validated).

Decodes every message, checks that each /state message has all its fields (numbers, the phase a
string), each /events message a time and a kind, each /accelerometer message a time, its
along and across readings and the target (numbers), and each /microg message (one per run) a
spectrum (f_hz and the PSDs of x and z, rectangular and Hann, lists of one length) and its band
columns (numbers or null), that log times are the simulation time in nanoseconds and never
decrease, and that the summary agrees with what was read. Prints the counts as one JSON object;
exits 1 on any problem, listing them on stderr.

Usage: check_mcap.py FILE.mcap
"""

import json
import math
import sys

from mcap.reader import make_reader

STATE_NUMBERS = [
    "t_s", "theta_deg", "eps_m", "l1_m", "l2_m", "l1_rate_m_s", "l2_rate_m_s",
    "lc1_m", "lc2_m", "ld1_m", "ld2_m", "tension1_n", "tension2_n",
    "accel_lab_x_g", "accel_lab_z_g", "accel_lab_g",
    "m1_x_m", "m1_z_m", "m2_x_m", "m2_z_m", "m3_x_m", "m3_z_m",
    "accel_along_g", "accel_across_g", "crawl_m", "crawl_speed_m_s", "g_target_g",
]
READING_NUMBERS = ["t_s", "along_g", "across_g", "target_g"]
EVENT_KINDS = {"phase_change", "slack_onset", "slack_end"}
TOPICS = ("/state", "/events", "/microg", "/accelerometer")
MICROG_BANDS = [
    "residual_accel_mean_g", "residual_accel_qs_rms_g", "residual_accel_vib_rms_g",
    "residual_accel_rms_e4_g", "residual_accel_rms_e3_g", "residual_accel_rms_e2_g",
    "residual_accel_rms_e1_g",
]


def is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def check_state(msg):
    missing = [k for k in STATE_NUMBERS if not is_number(msg.get(k))]
    if missing:
        return f"fields missing or not finite numbers: {missing}"
    if not isinstance(msg.get("phase"), str):
        return f"phase is not a string: {msg.get('phase')!r}"
    return None


def check_reading(msg):
    missing = [k for k in READING_NUMBERS if not is_number(msg.get(k))]
    if missing:
        return f"fields missing or not finite numbers: {missing}"
    return None


def check_event(msg):
    if not is_number(msg.get("t_s")):
        return f"t_s missing or not a number: {msg.get('t_s')!r}"
    kind = msg.get("kind")
    if kind not in EVENT_KINDS:
        return f"unknown kind {kind!r}"
    if kind == "phase_change":
        if not (isinstance(msg.get("from"), str) and isinstance(msg.get("to"), str)):
            return f"phase change without from/to strings: {msg}"
    elif msg.get("tether") not in (1, 2):
        return f"{kind} without tether 1 or 2: {msg}"
    return None


def check_microg(msg):
    if not is_number(msg.get("t_s")):
        return f"t_s missing or not a number: {msg.get('t_s')!r}"
    names = ("f_hz", "psd_x_g2_hz", "psd_z_g2_hz", "psd_hann_x_g2_hz", "psd_hann_z_g2_hz")
    lists = [msg.get(k) for k in names]
    if not all(isinstance(v, list) and all(is_number(x) for x in v) for v in lists):
        return f"{', '.join(names)} are not lists of numbers"
    if len({len(v) for v in lists}) != 1 or len(lists[0]) != msg.get("samples", 0) // 2 + 1:
        return f"spectrum lists of lengths {[len(v) for v in lists]} for {msg.get('samples')} samples"
    bad = [k for k in MICROG_BANDS if k not in msg or not (msg[k] is None or is_number(msg[k]))]
    if bad:
        return f"band columns missing or not numbers: {bad}"
    return None


def check(path):
    problems = []
    counts = {topic: 0 for topic in TOPICS}
    kinds = {}
    last_log_ns = {}
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        if summary is None:
            return {}, ["no summary section"]
        channels = {c.topic: c for c in summary.channels.values()}
        for topic in TOPICS:
            c = channels.get(topic)
            if c is None:
                problems.append(f"channel {topic} missing")
                continue
            schema = summary.schemas.get(c.schema_id)
            if c.message_encoding != "json" or schema is None or schema.encoding != "jsonschema":
                problems.append(f"{topic}: not json messages with a jsonschema schema")
            else:
                json.loads(schema.data)
        compressions = sorted({ci.compression for ci in summary.chunk_indexes})

        for _schema, channel, message in reader.iter_messages(log_time_order=False):
            topic = channel.topic
            where = f"{topic} message {message.sequence}"
            try:
                msg = json.loads(message.data)
            except ValueError as e:
                problems.append(f"{where}: not JSON: {e}")
                continue
            if not isinstance(msg, dict):
                problems.append(f"{where}: not a JSON object")
                continue
            if topic == "/state":
                problem = check_state(msg)
            elif topic == "/events":
                problem = check_event(msg)
                kinds[msg.get("kind")] = kinds.get(msg.get("kind"), 0) + 1
            elif topic == "/microg":
                problem = check_microg(msg)
            elif topic == "/accelerometer":
                problem = check_reading(msg)
            else:
                problem = f"unexpected channel {topic}"
            counts[topic] = counts.get(topic, 0) + 1
            if problem:
                problems.append(f"{where}: {problem}")
                continue
            if message.log_time != round(msg["t_s"] * 1e9) or message.publish_time != message.log_time:
                problems.append(f"{where}: log time {message.log_time} ns != t_s {msg['t_s']} s")
            if message.log_time < last_log_ns.get(topic, 0):
                problems.append(f"{where}: log time decreases")
            last_log_ns[topic] = message.log_time

        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    if "run" not in metadata:
        problems.append("metadata record 'run' missing")
    stats = summary.statistics
    if stats is not None:
        for topic, c in channels.items():
            stated = stats.channel_message_counts.get(c.id, 0)
            if stated != counts.get(topic, 0):
                problems.append(f"{topic}: summary says {stated} messages, read {counts.get(topic, 0)}")
    result = {
        "state": counts["/state"],
        "events": counts["/events"],
        "microg": counts["/microg"],
        "accelerometer": counts["/accelerometer"],
        "event_kinds": kinds,
        "chunks": len(summary.chunk_indexes),
        "compression": compressions,
        "metadata": {name: len(m) for name, m in sorted(metadata.items())},
    }
    return result, problems


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    try:
        result, problems = check(sys.argv[1])
    except Exception as e:  # a reader error (bad CRC, truncated file) is a finding too
        print(f"{sys.argv[1]}: cannot read: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    print(json.dumps(result, sort_keys=True))
    for p in problems:
        print(f"{sys.argv[1]}: {p}", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
