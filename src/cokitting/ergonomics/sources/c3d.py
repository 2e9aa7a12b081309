"""C3D optical motion capture through ezc3d: Plug-in Gait markers onto the pipeline's joints.

The marker-to-joint table (`TABLE`) takes the Plug-in Gait full-body set, with the medial
markers that extended protocols add at the elbow, knee and ankle. Joint centres, and what
they approximate:

* hips: Harrington et al. (J Biomech 2007) regression from the pelvis markers (ASIS, PSIS
  or SACR), in the pelvis frame: 0.24 PD + 9.9 mm back, 0.30 PW + 10.9 mm down,
  0.33 PW + 7.3 mm out (PW the ASIS width, PD the pelvis depth); SpineBase midway;
* shoulders: the acromion marker `SHOULDER_OFFSET_M` down the thorax's axis (Plug-in Gait's
  shoulder offset, here a constant: give the subject's if it differs much);
* elbow, knee, ankle: midway between the lateral and the medial marker; without the medial
  one, the lateral marker itself, marked ``inferred`` (it lies 3-5 cm lateral of the joint
  centre: the flexions read a few degrees off);
* wrist: midway between the wrist bar's markers (WRA radial, WRB ulnar); the thumb side is
  WRA and the hand's direction the finger marker FIN (on the back of the hand, so real
  flexion reads some degrees toward extension);
* trunk: SpineShoulder midway between C7 and CLAV, SpineMid between T10 and STRN, the head
  the centre of its four markers.

A marker missing in a frame (a gap: NaN, or a negative residual) makes the joints it
defines ``not_tracked`` there. Units are the file's POINT:UNITS; the vertical is the axis
along which the body stands (ankles to head, median over the recording) unless given.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Final

import numpy as np
import numpy.typing as npt

from cokitting.ergonomics.angles import SIDES, Joint, Side, Tracking, body_frames
from cokitting.ergonomics.humanmodel import UP
from cokitting.ergonomics.recording import Recording, RecordingError
from cokitting.ergonomics.sources.mapping import Points, Rule, Table, map_joints

FloatArray = npt.NDArray[np.float64]

UNITS: Final = {"mm": 0.001, "cm": 0.01, "m": 1.0}
SHOULDER_OFFSET_M: Final = 0.05
#: Harrington's regression (metres): back = a PD + b, down = c PW + d, out = e PW + f.
HARRINGTON: Final = (0.24, 0.0099, 0.30, 0.0109, 0.33, 0.0073)
#: Ankles to head, median over the recording: a person is this tall (metres).
BODY_RANGE_M: Final = (0.7, 2.2)

_MEDIAL: Final = {"elbow": "{S}MEL|{S}MEP", "knee": "{S}KNM|{S}MKN", "ankle": "{S}MED|{S}MMA"}


def _rules() -> tuple[Rule, ...]:
    rules = [
        Rule(Joint.SpineBase, ("LHJC", "RHJC"), note="midway between the hip joint centres"),
        Rule(Joint.SpineMid, ("T10", "STRN")),
        Rule(Joint.SpineShoulder, ("C7", "CLAV")),
        Rule(Joint.Head, ("LFHD", "RFHD", "LBHD", "RBHD")),
    ]
    for side in SIDES:
        s, arm = ("R", "Right") if side == "right" else ("L", "Left")

        def m(pattern: str, s: str = s) -> str:
            return pattern.replace("{S}", s)

        lateral = {"elbow": m("{S}ELB"), "knee": m("{S}KNE"), "ankle": m("{S}ANK")}
        for joint, part in (("Elbow", "elbow"), ("Knee", "knee"), ("Ankle", "ankle")):
            rules.append(
                Rule(
                    Joint[f"{joint}{arm}"],
                    (lateral[part], m(_MEDIAL[part])),
                    fallback=(lateral[part],),
                    note="lateral and medial markers; without the medial, the lateral (inferred)",
                )
            )
        rules += [
            Rule(Joint[f"Hip{arm}"], (f"{s}HJC",), note="Harrington's regression"),
            Rule(Joint[f"Shoulder{arm}"], (f"{s}SJC",), note="the acromion marker, offset down"),
            Rule(Joint[f"Wrist{arm}"], (m("{S}WRA"), m("{S}WRB"))),
            Rule(Joint[f"Hand{arm}"], (m("{S}WRA"), m("{S}WRB"), m("{S}FIN"))),
            Rule(Joint[f"HandTip{arm}"], (m("{S}FIN"),), note="the hand's direction"),
            Rule(Joint[f"Thumb{arm}"], (m("{S}WRA"),), note="the wrist's thumb side"),
            Rule(Joint[f"Foot{arm}"], (m("{S}TOE"),)),
        ]
    return tuple(rules)


TABLE: Final = Table("Plug-in Gait", _rules())
MARKER_SETS: Final = {"plug-in-gait": TABLE}


def _unit_rows(v: FloatArray) -> FloatArray:
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.asarray(v / np.linalg.norm(v, axis=-1, keepdims=True))


def _joint_centres(
    names: Sequence[str], positions: FloatArray, states: npt.NDArray[np.int64]
) -> tuple[list[str], list[FloatArray], list[npt.NDArray[np.int64]]]:
    """The hip and shoulder joint centres, as points computed from markers."""
    index = {name: k for k, name in enumerate(names)}

    def get(*options: str) -> tuple[FloatArray, npt.NDArray[np.int64]] | None:
        k = next((index[o] for o in options if o in index), None)
        return None if k is None else (positions[:, k], states[:, k])

    made_names: list[str] = []
    made: list[FloatArray] = []
    made_states: list[npt.NDArray[np.int64]] = []
    pelvis = [get("LASI"), get("RASI"), get("LPSI"), get("RPSI")]
    sacrum = get("SACR")
    if pelvis[0] and pelvis[1] and ((pelvis[2] and pelvis[3]) or sacrum):
        (lasi, s1), (rasi, s2) = pelvis[0], pelvis[1]
        if pelvis[2] and pelvis[3]:
            back = (pelvis[2][0] + pelvis[3][0]) / 2
            s3 = np.minimum(pelvis[2][1], pelvis[3][1])
        else:
            assert sacrum is not None
            back, s3 = sacrum
        origin = (lasi + rasi) / 2
        width = np.linalg.norm(rasi - lasi, axis=1)[:, None]
        right = _unit_rows(rasi - lasi)
        ahead = origin - back
        ahead = ahead - np.einsum("ni,ni->n", ahead, right)[:, None] * right
        depth = np.linalg.norm(ahead, axis=1)[:, None]
        forward = _unit_rows(ahead)
        up = np.cross(right, forward)
        a, b, c, d, e, f = HARRINGTON
        centre = origin - (a * depth + b) * forward - (c * width + d) * up
        state = np.minimum.reduce([s1, s2, s3])
        for label, sign in (("RHJC", 1.0), ("LHJC", -1.0)):
            made_names.append(label)
            made.append(centre + sign * (e * width + f) * right)
            made_states.append(state)
    trunk = [get("C7"), get("CLAV"), get("T10"), get("STRN")]
    if all(trunk):
        top = (trunk[0][0] + trunk[1][0]) / 2  # type: ignore[index]
        middle = (trunk[2][0] + trunk[3][0]) / 2  # type: ignore[index]
        axis = _unit_rows(top - middle)
        state = np.minimum.reduce([t[1] for t in trunk])  # type: ignore[index]
        for s in ("R", "L"):
            shoulder = get(f"{s}SHO")
            if shoulder is not None:
                made_names.append(f"{s}SJC")
                made.append(shoulder[0] - SHOULDER_OFFSET_M * axis)
                made_states.append(np.minimum(shoulder[1], state))
    return made_names, made, made_states


def read_c3d(
    path: Path,
    *,
    marker_set: str | None = None,
    units: str | None = None,
    up_axis: str | None = None,
    arm: Side | None = None,
) -> Recording:
    """A recording of a C3D file: every frame, no phases (`sources.marks` adds them)."""
    try:
        import ezc3d  # noqa: PLC0415
    except ImportError:
        raise RecordingError(f"{path}: C3D needs ezc3d: pip install 'cokitting[mocap]'") from None
    if marker_set is not None and marker_set not in MARKER_SETS:
        raise RecordingError(f"--skeleton: {marker_set!r} is none of {', '.join(MARKER_SETS)}")
    if not path.is_file():
        raise RecordingError(f"{path}: no such file")
    try:
        c3d = ezc3d.c3d(str(path))
    except Exception as exc:  # ezc3d raises RuntimeError or its own on a bad file
        raise RecordingError(f"{path}: not a readable C3D file ({exc})") from None
    point = c3d["parameters"]["POINT"]
    labels = [str(label).strip() for label in point["LABELS"]["value"]]
    declared = [str(u).strip() for u in point["UNITS"]["value"]] if "UNITS" in point else []
    unit = _unit(path, declared[0] if declared else None, units)
    rate = float(point["RATE"]["value"][0])
    data = c3d["data"]["points"]
    residuals = c3d["data"]["meta_points"]["residuals"][0]
    positions = np.transpose(data[:3], (2, 1, 0)) * UNITS[unit]
    missing = ~np.isfinite(positions).all(axis=2) | (residuals.T < 0)
    states = np.where(missing, int(Tracking.not_tracked), int(Tracking.tracked)).astype(np.int64)
    extra_names, extra, extra_states = _joint_centres(labels, positions, states)
    names = (*labels, *extra_names)
    all_positions = np.concatenate([positions, *(e[:, None] for e in extra)], axis=1)
    all_states = np.concatenate([states, *(s[:, None] for s in extra_states)], axis=1)
    points = Points(names, all_positions, all_states)
    joints, joint_states = map_joints(TABLE, points, source=str(path), arm=arm)
    up = _vertical(path, joints, joint_states, up_axis, unit)
    n = len(joints)
    return Recording(
        times_s=np.arange(n) / rate,
        positions=joints,
        states=joint_states,
        phases=("",) * n,
        object_heights_cm=np.full(n, np.nan),
        arm=arm,
        up=up,
        source=f"C3D, {TABLE.name} markers, {unit}",
    )


def _unit(path: Path, declared: str | None, given: str | None) -> str:
    if declared and given and declared != given:
        raise RecordingError(
            f"{path}: mixed units: the file's POINT:UNITS is {declared!r}, --units says {given!r}"
        )
    unit = declared or given
    if unit is None:
        raise RecordingError(f"{path}: POINT:UNITS is missing: give --units ({', '.join(UNITS)})")
    if unit not in UNITS:
        raise RecordingError(f"{path}: POINT:UNITS {unit!r} is none of {', '.join(UNITS)}")
    return unit


def _vertical(
    path: Path,
    joints: FloatArray,
    states: npt.NDArray[np.int64],
    up_axis: str | None,
    unit: str,
) -> tuple[float, float, float]:
    head, ankles = Joint.Head, [Joint.AnkleLeft, Joint.AnkleRight]
    seen = (states[:, [head, *ankles]] != Tracking.not_tracked).all(axis=1)
    if not seen.any():
        raise RecordingError(f"{path}: no frame has the head and both ankles: no vertical")
    body = np.median(joints[seen, head] - joints[seen][:, ankles].mean(axis=1), axis=0)
    low, high = BODY_RANGE_M
    if not low <= np.linalg.norm(body) <= high:
        raise RecordingError(
            f"{path}: mixed units: ankles to head is {np.linalg.norm(body):.3g} m in the "
            f"file's {unit!r}: not a person"
        )
    if up_axis is not None:
        vector = np.zeros(3)
        vector["xyz".index(up_axis[-1])] = -1.0 if up_axis.startswith("-") else 1.0
        return (float(vector[0]), float(vector[1]), float(vector[2]))
    axis = int(np.argmax(np.abs(body)))
    vector = np.zeros(3)
    vector[axis] = np.sign(body[axis])
    return (float(vector[0]), float(vector[1]), float(vector[2]))


# Writing: skeletons (the kinematic human model's) as Plug-in Gait markers in a C3D file -

#: Where the writer puts markers off the joint centres (metres): half the elbow, knee and
#: ankle widths, the wrist bar's half length, the trunk's and the head's half depths.
HALF_WIDTH_M: Final = {"elbow": 0.035, "knee": 0.05, "ankle": 0.035, "wrist": 0.025}
TRUNK_HALF_DEPTH_M: Final = {"mid": 0.09, "top": 0.06}
HEAD_HALF_M: Final = (0.08, 0.07)
#: The writer's pelvis: depth (ASIS to PSIS) as a share of the ASIS width; PSIS apart.
PELVIS_DEPTH_SHARE: Final = 0.65
PSIS_HALF_M: Final = 0.04


def markers(joints: FloatArray, *, medial: bool = True) -> dict[str, FloatArray]:
    """Plug-in Gait markers ``(n, 3)`` each that `read_c3d` maps back onto ``joints``
    ``(n, 25, 3)`` (world: x right, y forward, z up; metres)."""
    p = joints
    frames = body_frames(p, UP)
    up = np.broadcast_to(UP, p[:, 0].shape)
    hips = _unit_rows(p[:, Joint.HipRight] - p[:, Joint.HipLeft])
    ahead = _unit_rows(np.cross(up, hips))
    width = (np.linalg.norm(p[:, Joint.HipRight] - p[:, Joint.HipLeft], axis=1) / 2)[:, None]
    a, b, c, d, e, f = HARRINGTON
    pw = (width - f) / e
    pd = PELVIS_DEPTH_SHARE * pw
    upright = np.cross(hips, ahead)
    centre = (p[:, Joint.HipRight] + p[:, Joint.HipLeft]) / 2
    origin = centre + (a * pd + b) * ahead + (c * pw + d) * upright
    back = origin - pd * ahead
    out: dict[str, FloatArray] = {
        "RASI": origin + pw / 2 * hips,
        "LASI": origin - pw / 2 * hips,
        "RPSI": back + PSIS_HALF_M * hips,
        "LPSI": back - PSIS_HALF_M * hips,
    }
    trunk = _unit_rows(p[:, Joint.SpineShoulder] - p[:, Joint.SpineMid])
    shoulders = p[:, Joint.ShoulderRight] - p[:, Joint.ShoulderLeft]
    front = _unit_rows(np.cross(trunk, shoulders))
    for (behind, before), joint, depth in (
        (("T10", "STRN"), Joint.SpineMid, TRUNK_HALF_DEPTH_M["mid"]),
        (("C7", "CLAV"), Joint.SpineShoulder, TRUNK_HALF_DEPTH_M["top"]),
    ):
        out[behind] = p[:, joint] - depth * front
        out[before] = p[:, joint] + depth * front
    across = _unit_rows(shoulders)
    forward, aside = HEAD_HALF_M
    for name, sf, sa in (("RFHD", 1, 1), ("LFHD", 1, -1), ("RBHD", -1, 1), ("LBHD", -1, -1)):
        out[name] = p[:, Joint.Head] + sf * forward * front + sa * aside * across
    for side in SIDES:
        s, arm = ("R", "Right") if side == "right" else ("L", "Left")
        sign = 1.0 if side == "right" else -1.0
        out[f"{s}SHO"] = p[:, Joint[f"Shoulder{arm}"]] + SHOULDER_OFFSET_M * trunk
        upper = _unit_rows(p[:, Joint[f"Elbow{arm}"]] - p[:, Joint[f"Shoulder{arm}"]])
        outward = sign * shoulders - np.einsum("ni,ni->n", sign * shoulders, upper)[:, None] * upper
        outward = _unit_rows(outward)
        wrist = p[:, Joint[f"Wrist{arm}"]]
        radial = frames.wrist[side].y  # the forearm's thumb side, as the pipeline finds it
        out[f"{s}WRA"] = wrist + HALF_WIDTH_M["wrist"] * radial
        out[f"{s}WRB"] = wrist - HALF_WIDTH_M["wrist"] * radial
        out[f"{s}FIN"] = p[:, Joint[f"Hand{arm}"]]
        out[f"{s}TOE"] = p[:, Joint[f"Foot{arm}"]]
        for part, segment, lateral, direction in (
            ("elbow", "Elbow", "ELB", outward),
            ("knee", "Knee", "KNE", sign * hips),
            ("ankle", "Ankle", "ANK", sign * hips),
        ):
            centre_j = p[:, Joint[f"{segment}{arm}"]]
            out[f"{s}{lateral}"] = centre_j + HALF_WIDTH_M[part] * direction
            if medial:
                name = _MEDIAL[part].split("|")[0].replace("{S}", s)
                out[name] = centre_j - HALF_WIDTH_M[part] * direction
    return out


def write_c3d(
    path: Path, joints: FloatArray, *, rate_hz: float = 30.0, medial: bool = True
) -> None:
    """Write skeletons ``(n, 25, 3)`` (world, metres) as Plug-in Gait markers in mm."""
    import ezc3d  # noqa: PLC0415

    placed = markers(joints, medial=medial)
    names = list(placed)
    data = np.ones((4, len(names), len(joints)))
    data[:3] = np.transpose(np.stack([placed[n] for n in names], axis=1), (2, 1, 0)) * 1000.0
    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [rate_hz]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = tuple(names)
    c3d["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    c3d["data"]["points"] = data
    c3d.write(str(path))
