#!/usr/bin/env python3
"""Read a backdrive LCM log from Python (docs/telemetry.md, "Reading a log from
Python or MATLAB").

    lcm-gen --python --ppath /tmp/bd_py telemetry/lcmtypes/*.lcm
    PYTHONPATH=/tmp/bd_py python3 docs/examples/read_log.py out/demo.lcmlog

Debian 12 packages LCM's C, C++ and Java bindings but not its Python module, so
the event log is read here with a few lines of `struct` (the format is LCM's:
magic 0xEDA1DA01, event number, timestamp in µs, channel and data lengths, all
big-endian, then the channel name and the message). The messages are decoded by
the classes lcm-gen generates from the project's .lcm files. Prints one JSON
object: the number of BD_STATE messages, the duration, the mean hand position
and the last tick's commanded torque. tests/sim/test_replay.cpp runs it.
"""
import json
import struct
import sys

from backdrive_lcm import lcmt_robot_state

MAGIC = 0xEDA1DA01


def events(path):
    """(timestamp_us, channel, data) of every whole event; stops at a cut last event."""
    with open(path, "rb") as f:
        while True:
            header = f.read(28)
            if len(header) < 28:
                return
            magic, _eventnum, timestamp, channel_len, data_len = struct.unpack(">IqqII", header)
            if magic != MAGIC:
                raise ValueError(f"{path}: not an LCM event at byte {f.tell() - 28}")
            channel = f.read(channel_len).decode("ascii", "replace")
            data = f.read(data_len)
            if len(data) < data_len:
                return
            yield timestamp, channel, data


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: read_log.py LOG")
    states = [lcmt_robot_state.decode(data) for _, channel, data in events(sys.argv[1]) if channel == "BD_STATE"]
    if not states:
        sys.exit(f"{sys.argv[1]}: no BD_STATE messages")
    n_task = states[0].num_task
    mean_x = [sum(s.x[i] for s in states) / len(states) for i in range(n_task)]
    print(json.dumps({
        "states": len(states),
        "duration_s": states[-1].time_s - states[0].time_s,
        "mean_x": mean_x,
        "last_tick": states[-1].tick,
        "last_tau_commanded": list(states[-1].tau_commanded),
        "last_raw_joint_position": list(states[-1].measurement.joint_position),
    }))


if __name__ == "__main__":
    main()
