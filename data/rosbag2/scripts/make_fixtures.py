#!/usr/bin/env python3
"""Writes the ROS 2 bag fixtures of taskframe-data-rosbag2 with independent
writers (the Python `rosbags` and `mcap` packages), so that the Rust reader is
tested against someone else's bytes.

    pip install rosbags mcap numpy
    python3 data/rosbag2/scripts/make_fixtures.py      # from the repository root

Outputs (committed; tests never run Python):
  examples/data/wiping-bag/{low,high}/   rosbag2 directories (metadata.yaml +
      MCAP, written by rosbags.rosbag2.Writer) made number for number from the
      CSV recordings in examples/data/wiping/{low,high}, with trial.toml.
  data/rosbag2/tests/data/*.mcap         single MCAP files (written by mcap's
      Writer with zstd / lz4 / no chunk compression, CDR payloads serialized
      by rosbags): the low recording compressed, a kinematics bag (JointState,
      PoseStamped from a forward kinematics computed here with numpy from the
      URDF, TF), and bad inputs.
"""
import math
import re
import shutil
import xml.etree.ElementTree as ET
from decimal import Decimal
from pathlib import Path

import numpy as np
from mcap.writer import CompressionType, Writer as McapWriter
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

ROOT = Path(__file__).resolve().parents[3]
TS = get_typestore(Stores.ROS2_HUMBLE)
START_NS = 1_700_000_000_123_456_789  # the bags' starting time (ns since the epoch)

Time = TS.types['builtin_interfaces/msg/Time']
Header = TS.types['std_msgs/msg/Header']
Point = TS.types['geometry_msgs/msg/Point']
Quaternion = TS.types['geometry_msgs/msg/Quaternion']
Pose = TS.types['geometry_msgs/msg/Pose']
PoseStamped = TS.types['geometry_msgs/msg/PoseStamped']
Vector3 = TS.types['geometry_msgs/msg/Vector3']
Wrench = TS.types['geometry_msgs/msg/Wrench']
WrenchStamped = TS.types['geometry_msgs/msg/WrenchStamped']
Transform = TS.types['geometry_msgs/msg/Transform']
TransformStamped = TS.types['geometry_msgs/msg/TransformStamped']
TFMessage = TS.types['tf2_msgs/msg/TFMessage']
JointState = TS.types['sensor_msgs/msg/JointState']
F64 = TS.types['std_msgs/msg/Float64MultiArray']
F32 = TS.types['std_msgs/msg/Float32MultiArray']
Layout = TS.types['std_msgs/msg/MultiArrayLayout']
Dim = TS.types['std_msgs/msg/MultiArrayDimension']

POSE_T = 'geometry_msgs/msg/PoseStamped'
WRENCH_T = 'geometry_msgs/msg/WrenchStamped'
F64_T = 'std_msgs/msg/Float64MultiArray'
F32_T = 'std_msgs/msg/Float32MultiArray'
JS_T = 'sensor_msgs/msg/JointState'
TF_T = 'tf2_msgs/msg/TFMessage'


def stamp(ns):
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def header(ns, frame):
    return Header(stamp=stamp(ns), frame_id=frame)


def t_ns(cell):
    """Exact nanoseconds of a CSV time cell (at most 9 decimals)."""
    v = Decimal(cell) * 1_000_000_000
    assert v == v.to_integral_value(), cell
    return int(v)


def read_csv(path):
    lines = path.read_text().strip().splitlines()
    head = lines[0].split(',')
    rows = [l.split(',') for l in lines[1:]]
    return head, rows


def pose_msg(ns, frame, p, q=(1.0, 0.0, 0.0, 0.0)):
    return PoseStamped(
        header=header(ns, frame),
        pose=Pose(position=Point(x=p[0], y=p[1], z=p[2]),
                  orientation=Quaternion(x=q[1], y=q[2], z=q[3], w=q[0])))


def wrench_msg(ns, frame, f, tq=(0.0, 0.0, 0.0)):
    return WrenchStamped(
        header=header(ns, frame),
        wrench=Wrench(force=Vector3(x=f[0], y=f[1], z=f[2]),
                      torque=Vector3(x=tq[0], y=tq[1], z=tq[2])))


def array_msg(cls, names, values, dtype):
    layout = Layout(dim=[Dim(label='channels', size=len(names), stride=len(names))], data_offset=0)
    return cls(layout=layout, data=np.array(values, dtype=dtype))


def recording_messages(trial_dir):
    """(topic, type, log_ns, msg) of a CSV recording, in time order per topic."""
    out = []
    _, rows = read_csv(trial_dir / 'motion.csv')
    for r in rows:
        ns = START_NS + t_ns(r[0])
        out.append(('/tool/pose', POSE_T, ns, pose_msg(ns, 'task', [float(v) for v in r[1:4]])))
    _, rows = read_csv(trial_dir / 'force.csv')
    for r in rows:
        ns = START_NS + t_ns(r[0])
        out.append(('/ft/wrench', WRENCH_T, ns, wrench_msg(ns, 'task', [float(v) for v in r[1:4]])))
    head, rows = read_csv(trial_dir / 'emg.csv')
    for r in rows:
        ns = START_NS + t_ns(r[0])
        out.append(('/emg', F64_T, ns, array_msg(F64, head[1:], [float(v) for v in r[1:]], np.float64)))
    out.sort(key=lambda m: m[2])  # arrival order, as ros2 bag record writes
    return out, head[1:]


def write_rosbag2(path, messages):
    if path.exists():
        shutil.rmtree(path)
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conns = {}
        for topic, typ, ns, msg in messages:
            if topic not in conns:
                conns[topic] = w.add_connection(topic, typ, typestore=TS)
            w.write(conns[topic], ns, TS.serialize_cdr(msg, typ))


def write_mcap(path, messages, compression=CompressionType.ZSTD, chunk_size=1 << 16,
               payload=None):
    """Single MCAP file with ros2msg schemas and CDR payloads. `payload`
    may replace the bytes of a message: payload(topic, index, bytes) -> bytes."""
    with open(path, 'wb') as f:
        w = McapWriter(f, compression=compression, chunk_size=chunk_size)
        w.start(profile='ros2', library='make_fixtures.py (python mcap)')
        schemas, chans, counts = {}, {}, {}
        for topic, typ, ns, msg in messages:
            if typ not in schemas:
                schemas[typ] = w.register_schema(
                    name=typ, encoding='ros2msg',
                    data=TS.generate_msgdef(typ, ros_version=2)[0].encode())
            if topic not in chans:
                chans[topic] = w.register_channel(topic=topic, message_encoding='cdr',
                                                  schema_id=schemas[typ])
            k = counts.get(topic, 0)
            counts[topic] = k + 1
            data = bytes(TS.serialize_cdr(msg, typ))
            if payload is not None:
                data = payload(topic, k, data)
            w.add_message(channel_id=chans[topic], log_time=ns, publish_time=ns,
                          sequence=k, data=data)
        w.finish()


def manifest(trial_dir, bag_table):
    """The CSV trial's manifest with a [bag] table added."""
    text = (trial_dir / 'trial.toml').read_text()
    return text.rstrip('\n') + '\n\n' + bag_table


WIPING_BAG = '''[bag]
path = "bag"                    # rosbag2 directory: metadata.yaml + bag_0.mcap
pose = "/tool/pose"             # geometry_msgs/msg/PoseStamped
wrench = "/ft/wrench"           # geometry_msgs/msg/WrenchStamped
emg = "/emg"                    # std_msgs/msg/Float64MultiArray, one sample per message
emg_channels = [{chans}]
orientation = false             # the demonstration is translational (as motion.csv: x, y, z)
torque = false                  # as force.csv: fx, fy, fz
'''


# ---- forward kinematics of a URDF chain (numpy; independent of the Rust model)

def rpy_matrix(r, p, y):
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def axis_angle(axis, q):
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(q) * k + (1 - math.cos(q)) * k @ k


def urdf_chain(path, base, tip):
    root = ET.parse(path).getroot()
    by_child = {j.find('child').get('link'): j for j in root.findall('joint')}
    chain, link = [], tip
    while link != base:
        j = by_child[link]
        o = j.find('origin')
        xyz = [float(v) for v in (o.get('xyz', '0 0 0') if o is not None else '0 0 0').split()]
        rpy = [float(v) for v in (o.get('rpy', '0 0 0') if o is not None else '0 0 0').split()]
        ax = j.find('axis')
        axis = [float(v) for v in (ax.get('xyz') if ax is not None else '1 0 0').split()]
        chain.append((j.get('name'), j.get('type'), np.array(xyz), rpy_matrix(*rpy), axis))
        link = j.find('parent').get('link')
    return chain[::-1]


def fk(chain, q):
    R, p = np.eye(3), np.zeros(3)
    k = 0
    for name, typ, xyz, rot, axis in chain:
        p = p + R @ xyz
        R = R @ rot
        if typ in ('revolute', 'continuous'):
            R = R @ axis_angle(axis, q[k])
            k += 1
    return p, R


def mat_quat(R):
    """Unit quaternion (w, x, y, z) of a rotation matrix, w >= 0."""
    w = math.sqrt(max(0.0, 1 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    x = math.sqrt(max(0.0, 1 + R[0, 0] - R[1, 1] - R[2, 2])) / 2
    y = math.sqrt(max(0.0, 1 - R[0, 0] + R[1, 1] - R[2, 2])) / 2
    z = math.sqrt(max(0.0, 1 - R[0, 0] - R[1, 1] + R[2, 2])) / 2
    x = math.copysign(x, R[2, 1] - R[1, 2])
    y = math.copysign(y, R[0, 2] - R[2, 0])
    z = math.copysign(z, R[1, 0] - R[0, 1])
    n = math.sqrt(w * w + x * x + y * y + z * z)
    return (w / n, x / n, y / n, z / n)


def tf_msg(ns, parent, child, p, q):
    return TransformStamped(
        header=header(ns, parent), child_frame_id=child,
        transform=Transform(translation=Vector3(x=p[0], y=p[1], z=p[2]),
                            rotation=Quaternion(x=q[1], y=q[2], z=q[3], w=q[0])))


def kinematics_messages():
    """2 s of an LWR 4+ moving all joints, at 100 Hz: JointState (names in
    reverse order plus an unrelated joint), the flange pose from the FK above
    as PoseStamped in the base frame and in the world frame, the same pose as
    TF (static world -> base, moving base -> tool, and an unrelated camera
    frame in the same TFMessage), a wrench with torques, and 2-channel
    Float32 EMG at 1 kHz."""
    chain = urdf_chain(ROOT / 'robots/model/urdf/lwr4plus.urdf', 'lwr_base_link', 'lwr_flange')
    names = [c[0] for c in chain if c[1] in ('revolute', 'continuous')]
    assert len(names) == 7
    R_wb = rpy_matrix(0.1, -0.2, 0.7)
    p_wb = np.array([0.5, -0.25, 0.8])
    q_wb = mat_quat(R_wb)
    out = []
    out.append(('/tf_static', TF_T, START_NS,
                TFMessage(transforms=[tf_msg(START_NS, 'world', 'lwr_base_link', p_wb, q_wb)])))
    for k in range(200):
        ns = START_NS + k * 10_000_000
        t = k * 0.01
        q = [0.3 * math.sin(1.1 * t + j) + 0.2 * j * (j % 2) for j in range(7)]
        q[3] -= 1.2  # elbow bent, away from the stretched singularity
        p, R = fk(chain, q)
        qt = mat_quat(R)
        pw = R_wb @ p + p_wb
        Rw = R_wb @ R
        qw = mat_quat(Rw)
        js = JointState(header=header(ns, ''), name=names[::-1] + ['gripper'],
                        position=np.array(q[::-1] + [0.04]),
                        velocity=np.zeros(8), effort=np.zeros(0))
        out.append(('/joint_states', JS_T, ns, js))
        out.append(('/tool/pose', POSE_T, ns, pose_msg(ns, 'lwr_base_link', p, qt)))
        out.append(('/tool/pose_world', POSE_T, ns, pose_msg(ns, 'world', pw, qw)))
        out.append(('/tf', TF_T, ns, TFMessage(transforms=[
            tf_msg(ns, 'world', 'camera', [1.0, 2.0, 3.0], (1.0, 0.0, 0.0, 0.0)),
            tf_msg(ns, 'lwr_base_link', 'tool', p, qt)])))
        out.append(('/ft/wrench', WRENCH_T, ns, wrench_msg(
            ns, 'tool', [math.sin(t), math.cos(t), -10 - t], [0.1 * t, -0.2, 0.3 * math.sin(t)])))
    for k in range(2000):
        ns = START_NS + k * 1_000_000
        out.append(('/emg32', F32_T, ns, array_msg(
            F32, ['A', 'B'], [0.01 * math.sin(0.05 * k), 0.02 * math.cos(0.03 * k)], np.float32)))
    out.sort(key=lambda m: m[2])
    return out


def small_messages(n=50):
    """A short synthetic recording for the bad-input cases."""
    out = []
    for k in range(n):
        ns = START_NS + k * 10_000_000
        t = k * 0.01
        out.append(('/tool/pose', POSE_T, ns, pose_msg(ns, 'task', [t, 2 * t, 0.0])))
        out.append(('/ft/wrench', WRENCH_T, ns, wrench_msg(ns, 'task', [0.0, 0.0, -5.0 - t])))
        out.append(('/emg', F64_T, ns, array_msg(F64, ['PM', 'LD'], [0.1 + t, 0.2], np.float64)))
    return out


def chunk_records(data):
    """(offset, length) of the Chunk records (opcode 0x06) of an MCAP file."""
    pos, out = 8, []
    while pos + 9 <= len(data):
        op = data[pos]
        n = int.from_bytes(data[pos + 1:pos + 9], 'little')
        if op == 0x06:
            out.append((pos, 9 + n))
        if op == 0x0F:  # footer
            break
        pos += 9 + n
    return out


def main():
    wiping = ROOT / 'examples/data/wiping'
    bag_root = ROOT / 'examples/data/wiping-bag'
    bag_root.mkdir(parents=True, exist_ok=True)
    for name in ('low', 'high'):
        msgs, chans = recording_messages(wiping / name)
        d = bag_root / name
        d.mkdir(exist_ok=True)
        write_rosbag2(d / 'bag', msgs)
        (d / 'trial.toml').write_text(manifest(
            wiping / name, WIPING_BAG.format(chans=', '.join(f'"{c}"' for c in chans))))
    rec = (wiping / 'recipe.toml').read_text()
    rec = rec.replace('plugin = "recorded"', 'plugin = "rosbag2"')
    rec = re.sub(r'^name = .*$', 'name = "wiping (small recording, ROS 2 bags)"', rec, count=1, flags=re.M)
    rec = re.sub(r'^# .*\n', '# The CSV recordings of ../wiping as ROS 2 bags (data/rosbag2/scripts/make_fixtures.py)\n', rec, count=1, flags=re.M)
    (bag_root / 'recipe.toml').write_text(rec)

    out = ROOT / 'data/rosbag2/tests/data'
    out.mkdir(parents=True, exist_ok=True)
    low, _ = recording_messages(wiping / 'low')
    write_mcap(out / 'wiping-low-zstd.mcap', low, CompressionType.ZSTD)
    write_mcap(out / 'wiping-low-lz4.mcap', low, CompressionType.LZ4)
    write_mcap(out / 'kinematics.mcap', kinematics_messages(), CompressionType.NONE)

    small = small_messages()
    write_mcap(out / 'small.mcap', small, CompressionType.ZSTD, chunk_size=1024)
    data = (out / 'small.mcap').read_bytes()
    chunks = chunk_records(data)
    assert len(chunks) >= 3, chunks
    off, n = chunks[1]
    (out / 'truncated.mcap').write_bytes(data[:off + n // 2])
    # header stamps out of order at /tool/pose message 5 (log times in order)
    bad = [list(m) for m in small]
    poses = [m for m in bad if m[0] == '/tool/pose']
    poses[5][3] = pose_msg(START_NS + 60_000_000, 'task', [0.05, 0.1, 0.0])
    write_mcap(out / 'unordered.mcap', [tuple(m) for m in bad], CompressionType.NONE)
    # NaN in /ft/wrench message 7
    bad = [list(m) for m in small]
    wr = [m for m in bad if m[0] == '/ft/wrench']
    wr[7][3] = wrench_msg(wr[7][2], 'task', [float('nan'), 0.0, -5.0])
    write_mcap(out / 'nan.mcap', [tuple(m) for m in bad], CompressionType.NONE)
    # /ft/wrench message 3 cut short (a CDR payload of 20 bytes)
    write_mcap(out / 'short.mcap', small, CompressionType.NONE,
               payload=lambda topic, k, d: d[:20] if (topic == '/ft/wrench' and k == 3) else d)
    print('fixtures written')


if __name__ == '__main__':
    main()
