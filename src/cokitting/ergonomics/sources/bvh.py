"""BVH motion capture files (Xsens MVN, Rokoko, OptiTrack Motive, Mixamo, CMU) through pybvh.

`pybvh` parses the file and computes every joint's world position from the hierarchy
(forward kinematics); this module names the skeleton, maps its joints onto the pipeline's
(`SKELETONS`, one table per naming, chosen by the names the file has or by ``skeleton``),
converts the units and takes the vertical from the file's up axis.

What is mapped (a BVH joint sits at the proximal end of its segment): the root (pelvis) is
SpineBase, the base of the neck SpineShoulder, a mid-trunk spine joint SpineMid; the centre
of the head is midway between the head joint and the head's end site; shoulder, elbow and
wrist are the upper arm's, the forearm's and the hand's joints; the hand tip is the middle
finger's end (or the hand's end site), the thumb the thumb's end. A skeleton without
fingers still gives the wrist's angles: the hand's orientation is measured (a sensor on
the hand), and a point 10 cm along the rest pose's forward direction, carried by the hand,
stands for the thumb. That assumes the rest pose (all rotations zero) has the thumbs
forward, as a T-pose with palms down and an N-pose with palms in both have.

Units: BVH says none. They are taken from the rest pose's height (a stature of 1-2.4 m in
m, cm, mm or inches) unless given, and the file is refused when its root moves in other
units than its offsets (the feet far off the floor at up = 0, where mocap exports put it).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Final

import numpy as np
import numpy.typing as npt

from cokitting.ergonomics.angles import SIDES, Joint, Side, Tracking
from cokitting.ergonomics.recording import Recording, RecordingError
from cokitting.ergonomics.sources.mapping import Points, Rule, Table, map_joints

if TYPE_CHECKING:
    from pybvh import Bvh

FloatArray = npt.NDArray[np.float64]

#: Length units a BVH file may be in, metres per unit.
UNITS: Final = {"m": 1.0, "cm": 0.01, "mm": 0.001, "inch": 0.0254}
#: The rest pose's height (highest to lowest point) that says the unit, metres.
STATURE_RANGE_M: Final = (1.0, 2.4)
#: The feet in the first frame are at most this share of the skeleton's height off the
#: floor (up = 0); farther means the root moves in other units than the offsets.
FLOOR_TOLERANCE: Final = 0.3
#: The stand-in for the thumb of a skeleton without fingers: this far along the rest
#: pose's forward direction from the wrist, carried by the hand (metres).
THUMB_STAND_IN_M: Final = 0.10
#: Frames run through forward kinematics at a time (bounds the memory of long files).
CHUNK_FRAMES: Final = 20_000


@dataclass(frozen=True)
class Skeleton:
    """A BVH naming: the joints that sit where the pipeline's do. ``{Side}`` stands for
    Right or Left, ``{S}`` for R or L. ``spine`` runs from the pelvis to the neck, bottom
    to top, and includes ``spine_mid``."""

    key: str
    name: str
    pelvis: str
    spine: tuple[str, ...]
    spine_mid: str
    neck: str
    head: str
    collar: str
    upper_arm: str
    forearm: str
    hand: str
    thigh: str
    shin: str
    foot: str
    toe: str
    finger: str | None = None  # the middle finger's joints, from the hand out: {n} = 1, 2, 3
    thumb: str | None = None


SKELETONS: Final[Mapping[str, Skeleton]] = {
    s.key: s
    for s in (
        Skeleton(
            "xsens",
            "Xsens MVN",
            pelvis="Hips",
            spine=("Chest", "Chest2", "Chest3", "Chest4"),
            spine_mid="Chest3",
            neck="Neck",
            head="Head",
            collar="{Side}Collar",
            upper_arm="{Side}Shoulder",
            forearm="{Side}Elbow",
            hand="{Side}Wrist",
            thigh="{Side}Hip",
            shin="{Side}Knee",
            foot="{Side}Ankle",
            toe="{Side}Toe",
        ),
        Skeleton(
            "rokoko",
            "Rokoko",
            pelvis="Hips",
            spine=("Spine", "Spine1", "Spine2", "Spine3", "Spine4"),
            spine_mid="Spine2",
            neck="Neck",
            head="Head",
            collar="{Side}Shoulder",
            upper_arm="{Side}Arm",
            forearm="{Side}ForeArm",
            hand="{Side}Hand",
            thigh="{Side}UpLeg",
            shin="{Side}Leg",
            foot="{Side}Foot",
            toe="{Side}Toe",
        ),
        Skeleton(
            "optitrack",
            "OptiTrack Motive",
            pelvis="Hip",
            spine=("Ab", "Chest"),
            spine_mid="Chest",
            neck="Neck",
            head="Head",
            collar="{S}Shoulder",
            upper_arm="{S}UArm",
            forearm="{S}FArm",
            hand="{S}Hand",
            thigh="{S}Thigh",
            shin="{S}Shin",
            foot="{S}Foot",
            toe="{S}Toe",
        ),
        Skeleton(
            "mixamo",
            "Mixamo",
            pelvis="Hips",
            spine=("Spine", "Spine1", "Spine2"),
            spine_mid="Spine1",
            neck="Neck",
            head="Head",
            collar="{Side}Shoulder",
            upper_arm="{Side}Arm",
            forearm="{Side}ForeArm",
            hand="{Side}Hand",
            thigh="{Side}UpLeg",
            shin="{Side}Leg",
            foot="{Side}Foot",
            toe="{Side}ToeBase",
            finger="{Side}HandMiddle{n}",
            thumb="{Side}HandThumb{n}",
        ),
        Skeleton(
            "cmu",
            "CMU",
            pelvis="Hips",
            spine=("LowerBack", "Spine", "Spine1"),
            spine_mid="Spine",
            neck="Neck",
            head="Head",
            collar="{Side}Shoulder",
            upper_arm="{Side}Arm",
            forearm="{Side}ForeArm",
            hand="{Side}Hand",
            thigh="{Side}UpLeg",
            shin="{Side}Leg",
            foot="{Side}Foot",
            toe="{Side}ToeBase",
        ),
    )
}

_FINGER_JOINTS: Final = 3


def _sided(pattern: str, side: Side, n: int | None = None) -> str:
    word = "Right" if side == "right" else "Left"
    text = pattern.replace("{Side}", word).replace("{S}", word[0])
    return text.replace("{n}", str(n)) if n is not None else text


def _end(pattern: str | None, hand: str, side: Side, stand_in: str) -> str:
    """A finger's tip: its last joint (Mixamo's 4th) or the end site of its 3rd, else
    what a hand without fingers gives."""
    if pattern is None:
        return stand_in
    last, third = _sided(pattern, side, _FINGER_JOINTS + 1), _sided(pattern, side, _FINGER_JOINTS)
    return f"{last}|{third}/end|{stand_in}"


def table(skeleton: Skeleton) -> Table:
    """The mapping table of a BVH naming. ``NAME/end`` is a joint's end site and
    ``NAME/thumb`` the stand-in for the thumb carried by the hand NAME."""
    s = skeleton
    rules = [
        Rule(Joint.SpineBase, (s.pelvis,), note="the root, at the pelvis"),
        Rule(Joint.SpineMid, (s.spine_mid,), note="a mid-trunk spine joint"),
        Rule(Joint.SpineShoulder, (s.neck,), note="the base of the neck"),
        Rule(Joint.Neck, (s.neck, s.head)),
        Rule(Joint.Head, (s.head, f"{s.head}/end"), note="the centre of the head"),
    ]
    for side in SIDES:
        arm = {"right": "Right", "left": "Left"}[side]
        hand = _sided(s.hand, side)
        tip = _end(s.finger, hand, side, f"{hand}/end")
        thumb_point = _end(s.thumb, hand, side, f"{hand}/thumb")
        joints = {
            f"Shoulder{arm}": (_sided(s.upper_arm, side),),
            f"Elbow{arm}": (_sided(s.forearm, side),),
            f"Wrist{arm}": (hand,),
            f"Hand{arm}": (hand, tip),
            f"HandTip{arm}": (tip,),
            f"Thumb{arm}": (thumb_point,),
            f"Hip{arm}": (_sided(s.thigh, side),),
            f"Knee{arm}": (_sided(s.shin, side),),
            f"Ankle{arm}": (_sided(s.foot, side),),
            f"Foot{arm}": (f"{_sided(s.toe, side)}|{_sided(s.foot, side)}/end",),
        }
        notes = {
            f"Hand{arm}": "midway from the wrist to the hand tip",
            f"Thumb{arm}": "without fingers: 10 cm forward of the rest pose, carried by the hand",
        }
        rules += [Rule(Joint[j], p, note=notes.get(j, "")) for j, p in joints.items()]
    return Table(s.name, tuple(rules))


def plain_name(name: str) -> str:
    """A joint's name without a namespace (``mixamorig:Hips``, ``Skeleton1:Hip``)."""
    return re.split(r"[:|]", name)[-1]


def detect(names: set[str]) -> Skeleton:
    """The naming that has most of its joints among ``names`` (the first on a tie)."""
    return max(SKELETONS.values(), key=lambda s: len(joint_names(s) & names))


def joint_names(skeleton: Skeleton) -> set[str]:
    """Every joint of a naming's hierarchy, as the writer writes it."""
    return {node.name for node in _nodes(skeleton) if not node.name.endswith("/end")}


@dataclass(frozen=True)
class Read:
    """What the BVH file said, besides the joints."""

    skeleton: Skeleton
    unit: str
    up_axis: str


def read_bvh(
    path: Path,
    *,
    skeleton: str | None = None,
    units: str | None = None,
    up_axis: str | None = None,
    arm: Side | None = None,
    subject_height_cm: float | None = None,
) -> Recording:
    """A recording of a BVH file: every frame, no phases (`sources.marks` adds them)."""
    bvh = _parsed(path, up_axis)
    names = [plain_name(node.name) for node in bvh.nodes]
    chosen = _skeleton(skeleton, set(names), path)
    unit, scale = _unit(bvh, units, path)
    points = _points(bvh, names, scale)
    _check_floor(bvh, points, scale, unit, path)
    positions, states = map_joints(table(chosen), points, source=str(path), arm=arm)
    up = _axis(bvh.world_up)
    n = len(positions)
    return Recording(
        times_s=np.arange(n, dtype=np.float64) * float(bvh.frame_time),
        positions=positions,
        states=states,
        phases=("",) * n,
        object_heights_cm=np.full(n, np.nan),
        subject_height_cm=subject_height_cm,
        arm=arm,
        up=(float(up[0]), float(up[1]), float(up[2])),
        source=f"BVH, {chosen.name} skeleton, {unit}, {bvh.world_up} up",
    )


def _parsed(path: Path, up_axis: str | None) -> Bvh:
    import pybvh  # noqa: PLC0415

    try:
        return pybvh.read_bvh_file(
            path, world_up=up_axis or "auto", warn_on_world_up_disagreement=False
        )
    except (ValueError, IndexError) as exc:
        raise RecordingError(f"{path}: {_where(path, str(exc))}") from None
    except OSError as exc:
        raise RecordingError(f"{path}: {exc.strerror or exc}") from None


def _where(path: Path, message: str) -> str:
    """pybvh's message, with the line of the motion data it is about."""
    header = 0
    with path.open(encoding="utf-8", errors="replace") as lines:
        for header, line in enumerate(lines, start=1):  # noqa: B007
            if line.strip().startswith("Frame Time"):
                break
    declared = re.search(r"declares (\d+) frames but file contains (\d+)", message)
    if declared:
        want, have = int(declared[1]), int(declared[2])
        return (
            f"truncated: {want} frames declared, the motion data ends after {have} "
            f"(line {header + have})"
        )
    row = re.search(r"at row (\d+)", message)
    if row:
        cause = message.split(";", maxsplit=1)[0]
        return f"line {header + int(row[1])}: the motion data is cut short ({cause})"
    return message


def _skeleton(key: str | None, names: set[str], path: Path) -> Skeleton:
    if key is None:
        return detect(names)
    if key not in SKELETONS:
        raise RecordingError(f"--skeleton: {key!r} is none of {', '.join(SKELETONS)}")
    return SKELETONS[key]


def _height(positions: FloatArray, up: FloatArray) -> float:
    heights = positions @ up
    return float(heights.max() - heights.min())


def _unit(bvh: Bvh, units: str | None, path: Path) -> tuple[str, float]:
    """The file's length unit: given, or the one that makes the rest pose a stature."""
    height = _height(bvh.rest_pose_positions(), _axis(bvh.world_up))
    low, high = STATURE_RANGE_M
    if units is not None:
        if units not in UNITS:
            raise RecordingError(f"--units: {units!r} is none of {', '.join(UNITS)}")
        if not low <= height * UNITS[units] <= high:
            raise RecordingError(
                f"{path}: the skeleton is {height:.4g} {units} tall: not a person in {units}"
            )
        return units, UNITS[units]
    for unit, scale in UNITS.items():
        if low <= height * scale <= high:
            return unit, scale
    raise RecordingError(
        f"{path}: the rest pose is {height:.4g} units tall, a person in none of "
        f"{', '.join(UNITS)}: give --units"
    )


def _axis(axis: str) -> FloatArray:
    vector = np.zeros(3)
    vector["xyz".index(axis[1])] = 1.0 if axis[0] == "+" else -1.0
    return vector


def _points(bvh: Bvh, names: list[str], scale: float) -> Points:
    """Every joint's and end site's world position (metres), and a stand-in for the thumb
    of each hand, through pybvh's forward kinematics, in chunks of frames."""
    from pybvh import FkTopology, frames_to_node_positions  # noqa: PLC0415

    topology = bvh.fk_topology
    labels = [
        f"{names[int(topology.parent_idx[k])]}/end" if node.is_end_site() else names[k]
        for k, node in enumerate(bvh.nodes)
    ]
    extra_offsets, extra_parents = [], []
    forward = _rest_forward(bvh, names)
    for side in SIDES:
        for skeleton in SKELETONS.values():
            hand = _sided(skeleton.hand, side)
            if hand in names and f"{hand}/thumb" not in labels:
                extra_offsets.append(forward * THUMB_STAND_IN_M / scale)
                extra_parents.append(names.index(hand))
                labels.append(f"{hand}/thumb")
    stand_ins = FkTopology(
        np.vstack([topology.offsets, *extra_offsets]) if extra_offsets else topology.offsets,
        np.concatenate([topology.parent_idx, extra_parents]).astype(np.intp),
        np.concatenate([topology.joint_idx, [-1] * len(extra_parents)]).astype(np.intp),
        topology.euler_orders,
    )
    frames = bvh.frame_count
    positions = np.empty((frames, len(labels), 3))
    for start in range(0, frames, CHUNK_FRAMES):
        stop = min(frames, start + CHUNK_FRAMES)
        positions[start:stop] = frames_to_node_positions(
            stand_ins, root_pos=bvh.root_pos[start:stop], joint_angles=bvh.joint_angles[start:stop]
        )
    states = np.full(positions.shape[:2], int(Tracking.tracked), dtype=np.int64)
    return Points(tuple(labels), positions * scale, states)


def _rest_forward(bvh: Bvh, names: list[str]) -> FloatArray:
    """The direction the rest pose faces: the up axis crossed with the hips' left-to-right
    line (any naming's thighs)."""
    rest = bvh.rest_pose_positions()
    up = _axis(bvh.world_up)
    for skeleton in SKELETONS.values():
        right, left = _sided(skeleton.thigh, "right"), _sided(skeleton.thigh, "left")
        if right in names and left in names:
            line = rest[names.index(right)] - rest[names.index(left)]
            forward = np.cross(up, line)
            if np.linalg.norm(forward) > 1e-9:
                return np.asarray(forward / np.linalg.norm(forward))
    return np.zeros(3)


def _check_floor(bvh: Bvh, points: Points, scale: float, unit: str, path: Path) -> None:
    up = _axis(bvh.world_up)
    stature = _height(bvh.rest_pose_positions(), up) * scale
    lowest = float((points.positions[0] @ up).min())
    if abs(lowest) > FLOOR_TOLERANCE * stature:
        raise RecordingError(
            f"{path}: mixed units: in frame 0 the lowest joint is {lowest / scale:.4g} {unit} "
            f"from the floor (up = 0) for a skeleton {stature / scale:.4g} {unit} tall: the "
            "root's positions and the offsets are not in the same unit"
        )


# Writing: skeletons (the kinematic human model's) as a BVH file through pybvh -----------

#: World (x right, y forward, z up) to BVH space: Y up (X left, Z forward), or Z up as is.
WORLD_TO_BVH: Final = {
    "+y": np.array([[-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]]),
    "+z": np.eye(3),
}
ROTATION_ORDER: Final = "ZXY"


@dataclass(frozen=True)
class _Node:
    name: str
    parent: str | None
    at: Callable[[FloatArray], FloatArray]  # joints (n, 25, 3) -> its position (n, 3)
    twist: Callable[[FloatArray], FloatArray] | None = None  # a direction it carries


def _joint(j: Joint) -> Callable[[FloatArray], FloatArray]:
    return lambda p: p[:, j]


def _direction(a: Joint, b: Joint) -> Callable[[FloatArray], FloatArray]:
    return lambda p: p[:, b] - p[:, a]


def _between(a: Joint, b: Joint, t: float) -> Callable[[FloatArray], FloatArray]:
    return lambda p: (1 - t) * p[:, a] + t * p[:, b]


def _nodes(s: Skeleton) -> list[_Node]:
    """The writer's hierarchy, depth first: every joint the table maps, the spine's in
    between, end sites as ``NAME/end``."""
    tree: list[_Node] = [_Node(s.pelvis, None, _joint(Joint.SpineBase))]
    mid = s.spine.index(s.spine_mid)
    parent = s.pelvis
    for k, name in enumerate(s.spine):
        if k <= mid:
            at = _between(Joint.SpineBase, Joint.SpineMid, k / mid if mid else 1.0)
        else:
            at = _between(Joint.SpineMid, Joint.SpineShoulder, (k - mid) / (len(s.spine) - mid))
        tree.append(_Node(name, parent, at))
        parent = name
    top = parent
    tree += [
        _Node(s.neck, top, _joint(Joint.SpineShoulder)),
        _Node(s.head, s.neck, _joint(Joint.Neck)),
        _Node(f"{s.head}/end", s.head, _between(Joint.Neck, Joint.Head, 2.0)),
    ]
    for side in SIDES:
        arm = "Right" if side == "right" else "Left"
        collar, upper, fore = (_sided(x, side) for x in (s.collar, s.upper_arm, s.forearm))
        hand = _sided(s.hand, side)
        wrist, tip, thumb = Joint[f"Wrist{arm}"], Joint[f"HandTip{arm}"], Joint[f"Thumb{arm}"]
        tree += [
            _Node(collar, top, _joint(Joint.SpineShoulder)),
            _Node(upper, collar, _joint(Joint[f"Shoulder{arm}"])),
            _Node(fore, upper, _joint(Joint[f"Elbow{arm}"])),
            _Node(hand, fore, _joint(wrist), twist=_direction(wrist, thumb)),
        ]
        for pattern, end in ((s.finger, tip), (s.thumb, thumb)):
            chain = hand
            for k in range(1, _FINGER_JOINTS + 1 if pattern else 1):
                name = _sided(str(pattern), side, k)
                tree.append(_Node(name, chain, _between(wrist, end, 0.25 * k)))
                chain = name
            if pattern:
                tree.append(_Node(f"{chain}/end", chain, _joint(end)))
        if s.finger is None:
            tree.append(_Node(f"{hand}/end", hand, _joint(tip)))
        thigh, shin = _sided(s.thigh, side), _sided(s.shin, side)
        foot, toe = _sided(s.foot, side), _sided(s.toe, side)
        tree += [
            _Node(thigh, s.pelvis, _joint(Joint[f"Hip{arm}"])),
            _Node(shin, thigh, _joint(Joint[f"Knee{arm}"])),
            _Node(foot, shin, _joint(Joint[f"Ankle{arm}"])),
            _Node(toe, foot, _joint(Joint[f"Foot{arm}"])),
            _Node(f"{toe}/end", toe, _between(Joint[f"Ankle{arm}"], Joint[f"Foot{arm}"], 1.3)),
        ]
    return _depth_first(tree)


def _depth_first(tree: list[_Node]) -> list[_Node]:
    children: dict[str | None, list[_Node]] = {}
    for node in tree:
        children.setdefault(node.parent, []).append(node)
    ordered: list[_Node] = []

    def visit(node: _Node) -> None:
        ordered.append(node)
        for child in children.get(node.name, []):
            visit(child)

    visit(tree[0])
    return ordered


def _unit_rows(v: FloatArray) -> FloatArray:
    return np.asarray(v / np.linalg.norm(v, axis=-1, keepdims=True))


def _frame(primary: FloatArray, secondary: FloatArray) -> FloatArray:
    """Orthonormal frames ``(n, 3, 3)`` (columns): the primary direction, the secondary's
    part orthogonal to it, their cross product."""
    e1 = _unit_rows(primary)
    e2 = _unit_rows(secondary - np.einsum("ni,ni->n", secondary, e1)[:, None] * e1)
    return np.stack([e1, e2, np.cross(e1, e2)], axis=-1)


def _rotations(
    node: _Node,
    kids: list[_Node],
    posed: dict[str, FloatArray],
    rest: dict[str, FloatArray],
    joints: tuple[FloatArray, FloatArray],
) -> FloatArray:
    """The node's world rotation in every frame, rest pose to posture: it carries its
    children's offsets onto where the posture has them (exactly when they are rigid)."""
    n = len(posed[node.name])
    offsets = [(posed[k.name] - posed[node.name], rest[k.name] - rest[node.name]) for k in kids]
    offsets = [(p, r) for p, r in offsets if np.linalg.norm(r) > 1e-9]
    if not offsets:
        return np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
    primary, primary_rest = offsets[0]
    candidates = offsets[1:]
    if node.twist is not None:
        candidates.append((node.twist(joints[0]), node.twist(joints[1])))
    candidates += [(np.broadcast_to(axis, (n, 3)), axis[None]) for axis in np.eye(3)]
    chosen_p = np.zeros((n, 3))
    chosen_r = np.zeros((n, 3))
    open_ = np.ones(n, dtype=bool)
    for p, r_given in candidates:
        r = np.broadcast_to(r_given, (n, 3))
        rest_sin = np.linalg.norm(np.cross(_unit_rows(primary_rest), _unit_rows(r)), axis=1)
        posed_sin = np.linalg.norm(np.cross(_unit_rows(primary), _unit_rows(p)), axis=1)
        fits = open_ & (np.minimum(rest_sin, posed_sin) > 0.3)
        chosen_p[fits], chosen_r[fits] = p[fits], r[fits]
        open_ &= ~fits
    frames = _frame(primary, chosen_p)
    frames_rest = _frame(np.broadcast_to(primary_rest, (n, 3)), chosen_r)
    return np.asarray(frames @ np.transpose(frames_rest, (0, 2, 1)))


def write_bvh(
    path: Path,
    joints: FloatArray,
    rest: FloatArray,
    *,
    skeleton: str = "xsens",
    frame_time_s: float = 1 / 30,
    units: str = "cm",
    up_axis: str = "+y",
) -> None:
    """Write skeletons ``(n, 25, 3)`` (world: x right, y forward, z up; metres) as a BVH
    file of the ``skeleton`` naming, in ``units`` with ``up_axis`` (+y or +z) up, through
    pybvh's writer. ``rest`` is
    the rest pose ``(25, 3)`` (a T-pose, thumbs forward). The rotations are those that
    carry the rest pose onto each skeleton, so the file's forward kinematics gives the
    joints back wherever the segments are rigid."""
    from pybvh import Bvh, write_bvh_file  # noqa: PLC0415
    from pybvh.bvhnode import BvhEndSite, BvhJoint, BvhNode, BvhRoot  # noqa: PLC0415
    from pybvh.rotations import rotmat_to_euler  # noqa: PLC0415

    nodes = _nodes(SKELETONS[skeleton])
    rest_joints = rest[None]
    posed = {node.name: node.at(joints) for node in nodes}
    at_rest = {node.name: node.at(rest_joints)[0] for node in nodes}
    kids: dict[str, list[_Node]] = {}
    for node in nodes:
        if node.parent is not None:
            kids.setdefault(node.parent, []).append(node)
    world: dict[str, FloatArray] = {}
    built: dict[str, BvhNode] = {}
    locals_: list[FloatArray] = []
    orders: list[str] = []
    c = WORLD_TO_BVH[up_axis]
    per_m = 1.0 / UNITS[units]
    for node in nodes:
        offset = at_rest[node.name] - (at_rest[node.parent] if node.parent else at_rest[node.name])
        offset_bvh = list(c @ offset * per_m)
        parent = built[node.parent] if node.parent else None
        if node.name.endswith("/end"):
            made: BvhNode = BvhEndSite(f"EndSite{node.parent}", offset_bvh, parent)
        else:
            rotation = _rotations(
                node, kids.get(node.name, []), posed, at_rest, (joints, rest_joints)
            )
            world[node.name] = rotation
            local = (
                rotation
                if parent is None
                else np.transpose(world[str(node.parent)], (0, 2, 1)) @ rotation
            )
            locals_.append(c @ local @ c.T)
            orders.append(ROTATION_ORDER)
            if parent is None:
                made = BvhRoot(node.name, [0.0, 0.0, 0.0], ["X", "Y", "Z"], list(ROTATION_ORDER))
            else:
                made = BvhJoint(node.name, offset_bvh, list(ROTATION_ORDER), [], parent)
        if parent is not None:
            parent.children = [*parent.children, made]
        built[node.name] = made
    angles = rotmat_to_euler(np.stack(locals_, axis=1), orders)
    root = posed[nodes[0].name] @ c.T * per_m
    bvh = Bvh(
        nodes=[built[node.name] for node in nodes],
        root_pos=root,
        joint_angles=angles,
        frame_time=frame_time_s,
        world_up=up_axis,
    )
    write_bvh_file(bvh, path)
