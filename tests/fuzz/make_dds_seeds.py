#!/usr/bin/env python3
"""Writes the seed corpus of dds_sample_fuzz.cpp: serialized samples of the IDL types in idl/ as
they travel in a DATA submessage (4-byte encapsulation header, then CDR), little and big endian,
XCDR1 and XCDR2, valid and out-of-range values, plus truncated and corrupted copies.
Usage: tests/fuzz/make_dds_seeds.py tests/fuzz/corpus/dds_sample"""
import math
import struct
import sys
from pathlib import Path

# First byte of a fuzz input: the type (dds_sample_fuzz.cpp, modulo 6).
COMMAND, ROS2_BATTERY, PX4_BATTERY, STATE, EVENT, DECISION = range(6)
HEADER = [("i32", "sec"), ("u32", "nanosec"), ("str", "frame_id")]
FIELDS = {
    COMMAND: HEADER + [("u64", "command_id"), ("str", "kind"), ("str", "profile"),
                       ("f64", "ate_target_m"), ("str", "origin")],
    ROS2_BATTERY: HEADER + [("f32", n) for n in ("voltage", "temperature", "current", "charge",
                                                  "capacity", "design_capacity", "percentage")]
    + [("u8", "status"), ("u8", "health"), ("u8", "technology"), ("bool", "present"),
       ("seqf32", "cell_voltage"), ("seqf32", "cell_temperature"), ("str", "location"),
       ("str", "serial_number")],
    PX4_BATTERY: [("u64", "timestamp"), ("bool", "connected")]
    + [("f32", n) for n in ("voltage_v", "voltage_filtered_v", "current_a", "current_filtered_a",
                            "current_average_a", "discharged_mah", "remaining", "scale",
                            "time_remaining_s", "temperature")]
    + [("u8", "cell_count"), ("u8", "source"), ("u8", "priority")]
    + [("u16", n) for n in ("capacity", "cycle_count", "average_time_to_empty", "serial_number",
                            "manufacture_date", "state_of_health", "max_error")]
    + [("u8", "id"), ("u16", "interface_error"), ("f32x14", "voltage_cell_v"),
       ("f32", "max_cell_voltage_delta"), ("bool", "is_powering_off"), ("bool", "is_required"),
       ("u8", "warning"), ("u8", "faults")],
    STATE: HEADER + [("f64", "t_s"), ("str", "active_profile"), ("str", "forced_profile")]
    + [("f64", n) for n in ("tau_intensity", "tau_depth", "battery_soc")] + [("bool", "battery_fallback")]
    + [("f64", "energy_used_j"), ("f64", "ate_target_m")]
    + [("bool", n) for n in ("out_of_envelope", "slam_stalled", "gating_paused", "running")]
    + [("u64", "c%d" % k) for k in range(13)] + [("u32", "q%d" % k) for k in range(4)],
    EVENT: HEADER + [("u64", "sequence_number"), ("str", "kind"), ("f64", "t_s"), ("i64", "frame_index"),
                     ("str", "from_profile"), ("str", "to_profile"), ("str", "reason")]
    + [("f64", n) for n in ("di", "dd", "bi", "bd")]
    + [("str", "apply_cost"), ("str", "command"), ("u64", "command_id"), ("str", "command_origin")],
    DECISION: HEADER + [("i64", "frame_index"), ("u64", "sequence_number"), ("bool", "kept"),
                        ("str", "reason")]
    + [("f64", "d%d" % k) for k in range(7)] + [("str", "profile")]
    + [("f64", n) for n in ("decision_latency_ms", "gate_measure", "gate_tau", "keep_fraction")],
}
SIZES = {"i32": 4, "u32": 4, "u64": 8, "i64": 8, "f64": 8, "f32": 4, "u8": 1, "bool": 1, "u16": 2}
CODES = {"i32": "i", "u32": "I", "u64": "Q", "i64": "q", "f64": "d", "f32": "f", "u8": "B",
         "bool": "?", "u16": "H"}


def encode(kind, values, little=True, xcdr=1):
    """CDR of one sample: alignment relative to the payload start, 8-byte types aligned to 4 in XCDR2."""
    end = "<" if little else ">"
    out = bytearray()

    def put(code, size, value):
        align = min(size, 4) if xcdr == 2 else size
        out.extend(b"\0" * (-len(out) % align))
        out.extend(struct.pack(end + code, value))

    for ftype, name in FIELDS[kind]:
        value = values.get(name)
        if ftype == "str":
            data = (value or "").encode() + b"\0"
            put("I", 4, len(data))
            out.extend(data)
        elif ftype == "seqf32":
            seq = value or []
            put("I", 4, len(seq))
            for v in seq:
                put("f", 4, v)
        elif ftype == "f32x14":
            for v in (value or [0.0] * 14):
                put("f", 4, v)
        else:
            put(CODES[ftype], SIZES[ftype], value if value is not None else 0)
    encapsulation = {(1, False): 0, (1, True): 1, (2, False): 6, (2, True): 7}[(xcdr, little)]
    return bytes([kind]) + struct.pack(">H", encapsulation) + b"\0\0" + bytes(out)


def main(folder):
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    nan, inf = math.nan, math.inf
    seeds = {
        "command_force": (COMMAND, {"command_id": 7, "kind": "force_profile", "profile": "fast", "origin": "gs-1"}),
        "command_force_unknown_profile": (COMMAND, {"kind": "force_profile", "profile": "nosuch"}),
        "command_release_with_profile": (COMMAND, {"kind": "release_profile", "profile": "fast"}),
        "command_ate": (COMMAND, {"kind": "set_ate_target", "ate_target_m": 0.05}),
        "command_ate_nan": (COMMAND, {"kind": "set_ate_target", "ate_target_m": nan}),
        "command_ate_minus_inf": (COMMAND, {"kind": "set_ate_target", "ate_target_m": -inf}),
        "command_ate_inf": (COMMAND, {"kind": "set_ate_target", "ate_target_m": inf}),
        "command_pause": (COMMAND, {"kind": "pause_gating", "sec": -1, "nanosec": 0xffffffff}),
        "command_resume": (COMMAND, {"kind": "resume_gating", "command_id": 2**64 - 1}),
        "command_unknown_kind": (COMMAND, {"kind": "self_destruct"}),
        "ros2_battery_percentage": (ROS2_BATTERY, {"present": 1, "percentage": 0.6, "voltage": 11.1,
                                                   "cell_voltage": [3.7, 3.7, 3.7], "location": "slot0"}),
        "ros2_battery_charge": (ROS2_BATTERY, {"present": 1, "percentage": nan, "charge": 1.0, "capacity": 2.0}),
        "ros2_battery_out_of_range": (ROS2_BATTERY, {"present": 1, "percentage": 60.0}),
        "ros2_battery_absent": (ROS2_BATTERY, {"present": 0, "percentage": -5.0}),
        "px4_battery": (PX4_BATTERY, {"timestamp": 123456789, "connected": 1, "remaining": 0.4, "voltage_v": 15.2}),
        "px4_battery_unknown": (PX4_BATTERY, {"connected": 1, "remaining": -1.0}),
        "px4_battery_out_of_range": (PX4_BATTERY, {"connected": 1, "remaining": 1.5}),
        "state": (STATE, {"t_s": 12.5, "active_profile": "fast", "battery_soc": nan, "ate_target_m": inf,
                          "running": 1, "c0": 100, "q1": 8}),
        "event_switch": (EVENT, {"kind": "profile_switch", "from_profile": "fast", "to_profile": "accurate",
                                 "frame_index": -1, "apply_cost": "live"}),
        "event_command": (EVENT, {"kind": "command_rejected", "command": "force_profile", "reason": "x"}),
        "event_unknown_kind": (EVENT, {"kind": "zzz", "command": "zzz"}),
        "decision": (DECISION, {"frame_index": 3, "kept": 1, "reason": "intensity_divergence", "profile": "fast",
                                "d0": 0.1, "gate_measure": nan}),
        "decision_unknown_reason": (DECISION, {"reason": "???", "sec": 2**31 - 1}),
    }
    count = 0
    for name, (kind, values) in seeds.items():
        for little in (True, False):
            for xcdr in (1, 2):
                if not little and xcdr == 2 and not name.startswith("command"):
                    continue  # one big-endian XCDR2 family is enough
                data = encode(kind, values, little, xcdr)
                suffix = ("le" if little else "be") + str(xcdr)
                (folder / f"{name}_{suffix}.bin").write_bytes(data)
                count += 1
    # Malformed: truncated, a string length past the end, a missing NUL, an unknown encapsulation.
    good = encode(COMMAND, {"kind": "force_profile", "profile": "fast"})
    (folder / "bad_truncated.bin").write_bytes(good[: len(good) // 2])
    long_len = bytearray(good)
    long_len[5 + 8:5 + 12] = struct.pack("<I", 0x7FFFFFFF)
    (folder / "bad_string_length.bin").write_bytes(bytes(long_len))
    (folder / "bad_no_nul.bin").write_bytes(good[:-1] + b"X")
    (folder / "bad_encapsulation.bin").write_bytes(bytes([COMMAND]) + b"\x00\x02\x00\x00" + good[5:])
    (folder / "bad_too_short.bin").write_bytes(bytes([ROS2_BATTERY]) + b"\x00\x01")
    huge_seq = bytearray(encode(ROS2_BATTERY, {"present": 1, "percentage": 0.5}))
    (folder / "bad_sequence_length.bin").write_bytes(bytes(huge_seq[:-12]) + struct.pack("<I", 0x40000000))
    print(f"make_dds_seeds: {count + 6} seeds in {folder}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "tests/fuzz/corpus/dds_sample")
