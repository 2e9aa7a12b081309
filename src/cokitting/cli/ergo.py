"""`cokit reba` and the `cokit ergo` group: REBA, skeleton recordings, ergonomic functions."""

from __future__ import annotations

import json
import math
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer
from rich import box
from rich.table import Table

from cokitting.bounds import (
    MAX_HEIGHT_CM,
    MAX_JITTER_MM,
    MAX_LOAD_KG,
    MAX_SMOOTHING_SECONDS,
    MAX_STATURE_CM,
    MIN_STATURE_CM,
)
from cokitting.cli.app import command_group, commands, fail, old_spellings, read_text
from cokitting.cli.console import err, out, progress_bar
from cokitting.documents import DecodeError, decode_json
from cokitting.ergonomics.angles import Side
from cokitting.ergonomics.catalogue import MODELS, tabulated_function
from cokitting.ergonomics.default import default_function_file
from cokitting.ergonomics.function import TabulatedFunction
from cokitting.ergonomics.humanmodel import Body
from cokitting.ergonomics.identify import SubjectReport, identify
from cokitting.ergonomics.reach import Picks, kinect_recording, max_reach_m, pick_postures
from cokitting.ergonomics.reba import (
    SCORE_NAMES,
    Posture,
    PostureError,
    RebaResult,
    parse_posture,
    table_c,
)
from cokitting.ergonomics.reba import score as reba_score
from cokitting.ergonomics.recording import Recording, RecordingError
from cokitting.ergonomics.recording import write_csv as recording_csv
from cokitting.ergonomics.recording import write_json as recording_json
from cokitting.ergonomics.skeleton import POSTURE_ANGLES, SkeletonAnalysis, analyse
from cokitting.ergonomics.thesis import agreement, summary, thesis_subjects

ergo = command_group(
    name="ergo",
    help="Ergonomics: Kinect skeleton recordings, identification, ergonomic functions.",
    no_args_is_help=True,
)

FIGURE_SUFFIXES = (".png", ".svg", ".html")

ArmOption = Annotated[
    Side | None,
    typer.Option("--arm", help="The picking arm, right or left (default: the recording's)."),
]
RejectInferred = Annotated[
    bool,
    typer.Option("--reject-inferred", help="Treat joints the Kinect inferred as not tracked."),
]
Smooth = Annotated[
    float,
    typer.Option(
        "--smooth",
        help="Average joints over this trailing window, s (the Kinect: 0.3).",
        min=0,
        max=MAX_SMOOTHING_SECONDS,
    ),
]
TrunkTolerance = Annotated[
    float,
    typer.Option(
        "--trunk-tolerance", help="Degrees of trunk flexion still scored upright.", min=0, max=20
    ),
]


# `cokit reba` ---------------------------------------------------------------------------


@commands.command("reba")
def reba_command(
    file: Annotated[str, typer.Argument(help="A posture, or a JSON list of postures; - is stdin.")],
    as_json: Annotated[bool, typer.Option("--json", help="Print the result(s) as JSON.")] = False,
) -> None:
    """Score postures with REBA (Appendix A), every intermediate score shown."""
    text = read_text(file)
    try:
        data = decode_json(text)
    except DecodeError as exc:
        fail(f"{file}: {exc}")
    many = isinstance(data, list)
    postures = _postures(data if many else [data], file, many)
    results = [reba_score(p) for p in postures]
    if as_json:
        dumped = [r.model_dump() for r in results]
        print(json.dumps(dumped if many else dumped[0]))
    elif many:
        out.print(_results_table(results))
    else:
        out.print(_sheet(results[0]))


def _postures(items: list[Any], source: str, many: bool) -> list[Posture]:
    postures, problems = [], []
    for k, item in enumerate(items):
        try:
            postures.append(parse_posture(item, f"{source}[{k}]" if many else source))
        except PostureError as exc:
            problems.append(str(exc))
    if problems:
        fail("\n".join(problems))
    return postures


def _sheet(result: RebaResult) -> Table:
    table = Table(title="REBA", caption=f"action level {result.action_level}: {result.risk}")
    table.add_column("score")
    table.add_column("value", justify="right")
    for name in SCORE_NAMES:
        table.add_row(name, str(getattr(result, name)))
    table.add_row("risk", result.risk)
    return table


RESULT_COLUMNS = (
    ("table_a", "A"),
    ("score_a", "A+load"),
    ("table_b", "B"),
    ("score_b", "B+coupl."),
    ("table_c", "C"),
    ("activity", "activity"),
    ("reba", "REBA"),
)


def _results_table(results: Sequence[RebaResult]) -> Table:
    table = Table(
        title=f"REBA of {len(results)} postures", caption="every score: cokit reba FILE --json"
    )
    table.add_column("#", justify="right")
    for _, header in RESULT_COLUMNS:
        table.add_column(header, justify="right")
    table.add_column("risk")
    for k, r in enumerate(results):
        table.add_row(str(k), *(str(getattr(r, n)) for n, _ in RESULT_COLUMNS), r.risk)
    return table


# Shared helpers ------------------------------------------------------------------------


FormatOption = Annotated[
    str | None,
    typer.Option("--format", help="csv, json, bvh or c3d (default: the file's extension)."),
]
SubjectHeight = Annotated[
    float | None,
    typer.Option(
        "--subject-height",
        min=MIN_STATURE_CM,
        max=MAX_STATURE_CM,
        help="The subject's stature, cm (if the file lacks it).",
    ),
]
SkeletonOption = Annotated[
    str | None,
    typer.Option(
        "--skeleton",
        help="BVH naming (xsens, rokoko, optitrack, mixamo, cmu; default: from the names) "
        "or C3D marker set (plug-in-gait).",
    ),
]
UnitsOption = Annotated[
    str | None,
    typer.Option("--units", help="Length unit if the file does not say: m, cm, mm, inch."),
]
UpAxisOption = Annotated[
    str | None, typer.Option("--up-axis", help="The vertical axis, e.g. +y or +z (default: found).")
]
MarksOption = Annotated[
    str | None,
    typer.Option(
        "--marks",
        help="A marks file (start_s,end_s,phase,object_height_cm), or auto: the picks from "
        "the hand's stops (default for files without phases).",
    ),
]


def _skeleton_file(
    path: str,
    fmt: str | None,
    *,
    arm: Side | None,
    subject_height: float | None,
    skeleton: str | None,
    units: str | None,
    up_axis: str | None,
    marks: str | None,
) -> Recording:
    """A skeleton file of any format, with its picking phases (`sources.marks`)."""
    from cokitting.ergonomics.sources import Options, read_skeleton
    from cokitting.ergonomics.sources.marks import apply_marks, detect_marks, read_marks

    options = Options(subject_height, arm, skeleton, units, up_axis)
    try:
        recording = read_skeleton(Path(path), fmt, options)
        unmarked = all(phase == "" for phase in recording.phases)
        if marks == "auto" or (marks is None and unmarked):
            picking = arm or recording.arm
            if picking is None:
                fail(f"{path}: the picks are found from the picking hand: give --arm")
            recording = apply_marks(recording, detect_marks(recording, picking))
        elif marks is not None:
            recording = apply_marks(recording, read_marks(read_text(marks), marks))
    except RecordingError as exc:
        fail(str(exc))
    return recording


def _function(model: str) -> TabulatedFunction:
    """``--model``: a bundled function by name, or a function file (`ValueError` if neither)."""
    return tabulated_function(model)


ModelOption = Annotated[
    TabulatedFunction,
    typer.Option(
        metavar="|".join((*MODELS, "PATH")),
        parser=_function,
        help="The ergonomic function: a bundled one, or a function file.",
    ),
]


def _figure_path(option: str, path: Path | None) -> None:
    if path is not None and path.suffix.lower() not in FIGURE_SUFFIXES:
        fail(f"{option}: {path}: use a {', '.join(FIGURE_SUFFIXES)} file")


def _refuse_existing(path: Path, force: bool) -> None:
    """Fail, before any work, if the output file exists and ``force`` was not given."""
    if path.exists() and not force:
        fail(f"-o: {path} exists; pass --force to replace it")


def _write_new(path: Path, text: str, force: bool) -> None:
    """Write an output file; an existing file is kept unless ``force``."""
    _refuse_existing(path, force)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    except OSError as exc:
        fail(f"-o: {path}: {exc.strerror or exc}")


def _number(value: float) -> float | None:
    return None if not math.isfinite(value) else round(float(value), 2)


# `cokit ergo skeleton` -----------------------------------------------------------------


@ergo.command("skeleton")
def skeleton_command(
    recording_file: Annotated[
        str, typer.Argument(help="A skeleton recording (.csv, .json, .bvh, .c3d).")
    ],
    *,
    arm: ArmOption = None,
    file_format: FormatOption = None,
    subject_height: SubjectHeight = None,
    skeleton: SkeletonOption = None,
    units: UnitsOption = None,
    up_axis: UpAxisOption = None,
    marks: MarksOption = None,
    reject_inferred: RejectInferred = False,
    trunk_tolerance: TrunkTolerance = 0.0,
    smooth: Smooth = 0.0,
    load: Annotated[
        float, typer.Option("--load", help="Load in the hand, kg.", min=0, max=MAX_LOAD_KG)
    ] = 0.0,
    coupling: Annotated[int, typer.Option(help="Coupling score 0-3.", min=0, max=3)] = 0,
    summary_only: Annotated[
        bool, typer.Option("--summary-only", help="Leave out the table of frames.")
    ] = False,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print frames and summary as JSON.")
    ] = False,
) -> None:
    """Angles and REBA of every frame of a recording, and a summary."""
    recording = _skeleton_file(
        recording_file,
        file_format,
        arm=arm,
        subject_height=subject_height,
        skeleton=skeleton,
        units=units,
        up_axis=up_axis,
        marks=marks,
    )
    try:
        analysis = analyse(
            recording,
            arm,
            accept_inferred=not reject_inferred,
            trunk_upright_tolerance=trunk_tolerance,
            load_kg=load,
            coupling=coupling,
            smooth_s=smooth,
        )
    except ValueError as exc:
        fail(f"{recording_file}: {exc}")
    report = SubjectReport(recording.subject_height_cm or 0.0)
    report.add(recording_file, analysis)
    if as_json:
        print(json.dumps(_skeleton_json(analysis, report, summary_only)))
        return
    if not summary_only:
        out.print(_frames_table(analysis))
    out.print(_summary_table(recording_file, analysis, report))


SHOWN_ANGLES = (
    ("trunk_flexion", "trunk"),
    ("neck_flexion", "neck"),
    ("knee_flexion_right", "knee"),
    ("upper_arm_flexion", "u.arm"),
    ("lower_arm_flexion", "elbow"),
    ("wrist_flexion", "wrist"),
)


def _frames_table(analysis: SkeletonAnalysis) -> Table:
    recording = analysis.recording
    notes = [
        f"frame {f}: {problem}"
        for f in range(len(recording))
        if (problem := analysis.problem(f)) is not None
    ]
    table = Table(
        title=f"{len(recording)} frames, {analysis.side} arm",
        caption="\n".join(
            ["flexion in degrees (knee: the right one); every angle: --json", *notes]
        ),
        box=box.SIMPLE_HEAD,
        pad_edge=False,
        collapse_padding=True,
    )
    headers = ["frame", "t [s]", "phase", "h_o", *(h for _, h in SHOWN_ANGLES), "A'", "B", "REBA"]
    for column in headers:
        table.add_column(column, justify="left" if column == "phase" else "right")
    for f in range(len(recording)):
        height = recording.object_heights_cm[f]
        cells = [str(f), f"{recording.times_s[f]:.2f}", recording.phases[f]]
        cells.append("" if math.isnan(height) else f"{height:g}")
        cells += [_angle(analysis.angles[name][f]) for name, _ in SHOWN_ANGLES]
        result = analysis.result(f)
        if result is None:
            cells += ["—", "—", "—"]
        else:
            cells += [str(result.table_a), str(result.score_b), str(result.reba)]
        table.add_row(*cells)
    return table


def _angle(value: float) -> str:
    return "—" if math.isnan(value) else str(round(value))


def _summary_table(source: str, analysis: SkeletonAnalysis, report: SubjectReport) -> Table:
    recording = analysis.recording
    reba = analysis.scores["reba"]
    height = f"{recording.subject_height_cm:g} cm" if recording.subject_height_cm else "?"
    lines = [
        f"frames {len(recording)}, scored {len(analysis.rows)}",
        f"subject {height}, {analysis.side} arm; shoulder reference: {analysis.relaxed_reference}",
    ]
    if recording.source:
        lines.append(f"source: {recording.source}; vertical: {analysis.vertical}")
    if recording.excluded_angles:
        lines.append(
            f"not scored (the source measures them badly, taken neutral, REBA may read low): "
            f"{', '.join(recording.excluded_angles)}"
        )
    if len(reba):
        levels = Counter(int(v) for v in analysis.scores["action_level"])
        lines.append(
            f"REBA median {np.median(reba):g}, max {reba.max()}; action levels "
            + ", ".join(f"{k}: {v}" for k, v in sorted(levels.items()))
        )
    for joint, count in report.missing.most_common():
        lines.append(f"{joint.name} not tracked in {count} frame(s): those frames not scored")
    for name, count in report.implausible.most_common():
        lines.append(f"{name} outside the body's range in {count} frame(s): not scored")
    if report.inferred_frames:
        lines.append(f"{report.inferred_frames} scored frame(s) use joints the source inferred")
    table = Table(title=f"{source}: per object height", caption="\n".join(lines))
    for column in ("h_o [cm]", "frames", "scored", "A'", "B", "Ĉ (no load)"):
        table.add_column(column, justify="right")
    for h, mark in sorted(report.marks.items()):
        scores = mark.scores()
        if scores is None:
            table.add_row(f"{h:g}", str(mark.frames), "0", "—", "—", "—")
        else:
            a, b = scores
            table.add_row(
                f"{h:g}", str(mark.frames), str(mark.scored), str(a), str(b), str(table_c(a, b))
            )
    return table


def _skeleton_json(
    analysis: SkeletonAnalysis, report: SubjectReport, summary_only: bool
) -> dict[str, Any]:
    recording = analysis.recording
    frames = []
    for f in range(0 if summary_only else len(recording)):
        result = analysis.result(f)
        frames.append(
            {
                "frame": f,
                "time_s": _number(recording.times_s[f]),
                "phase": recording.phases[f],
                "object_height_cm": _number(recording.object_heights_cm[f]),
                "angles": {n: _number(analysis.angles[n][f]) for n in POSTURE_ANGLES},
                "reba": None if result is None else result.model_dump(),
                "problem": analysis.problem(f),
                "inferred": [j.name for j in analysis.inferred[f]],
            }
        )
    marks = []
    for h, mark in sorted(report.marks.items()):
        scores = mark.scores()
        marks.append(
            {
                "object_height_cm": h,
                "frames": mark.frames,
                "scored": mark.scored,
                "a": None if scores is None else scores[0],
                "b": None if scores is None else scores[1],
            }
        )
    reba = analysis.scores["reba"]
    return {
        "frames": frames,
        "summary": {
            "frames": len(recording),
            "scored": len(analysis.rows),
            "arm": analysis.side,
            "relaxed_reference": analysis.relaxed_reference,
            "source": recording.source,
            "vertical": analysis.vertical,
            "excluded_angles": list(recording.excluded_angles),
            "reba_median": float(np.median(reba)) if len(reba) else None,
            "reba_max": int(reba.max()) if len(reba) else None,
            "not_tracked": {j.name: c for j, c in report.missing.items()},
            "outside_range": dict(report.implausible),
            "inferred_frames": report.inferred_frames,
            "marks": marks,
        },
    }


# `cokit ergo identify` -----------------------------------------------------------------


@ergo.command("identify", cls=old_spellings({"--output": "--out"}))
def identify_command(
    recordings: Annotated[
        list[str], typer.Argument(help="Skeleton recordings (.csv, .json, .bvh, .c3d).")
    ],
    *,
    output: Annotated[Path, typer.Option("--out", "-o", help="The function file to write.")],
    name: Annotated[str | None, typer.Option(help="The function's name.")] = None,
    arm: ArmOption = None,
    file_format: FormatOption = None,
    subject_height: SubjectHeight = None,
    skeleton: SkeletonOption = None,
    units: UnitsOption = None,
    up_axis: UpAxisOption = None,
    marks: MarksOption = None,
    reject_inferred: RejectInferred = False,
    trunk_tolerance: TrunkTolerance = 0.0,
    smooth: Smooth = 0.0,
    force: Annotated[bool, typer.Option("--force", help="Replace an existing file.")] = False,
) -> None:
    """Identify A' and B per subject height and object height (thesis 3.2.3-3.3)."""
    _refuse_existing(output, force)
    loaded = [
        (
            path,
            _skeleton_file(
                path,
                file_format,
                arm=arm,
                subject_height=subject_height,
                skeleton=skeleton,
                units=units,
                up_axis=up_axis,
                marks=marks,
            ),
        )
        for path in recordings
    ]
    try:
        function, reports = identify(
            loaded,
            name or output.stem,
            arm=arm,
            accept_inferred=not reject_inferred,
            trunk_upright_tolerance=trunk_tolerance,
            smooth_s=smooth,
            description=f"identified from {len(loaded)} recording(s)",
        )
    except ValueError as exc:
        fail(str(exc))
    _write_new(output, function.to_json(), force=True)
    table = Table(title=f"{output}: {function.name}")
    for column in ("subject", "recordings", "frames", "scored", "marks", "reach", "not scored"):
        table.add_column(column, justify="right" if column != "not scored" else "left")
    for report, subject in zip(reports, function.subjects, strict=True):
        lost = ", ".join(f"{j.name} ×{c}" for j, c in report.missing.most_common(3))
        unscored = report.unscored_marks()
        if unscored:
            lost += ("; " if lost else "") + "no frame at " + ", ".join(f"{h:g}" for h in unscored)
        table.add_row(
            f"{report.worker_height_cm:g} cm",
            str(len(report.sources)),
            str(report.frames),
            str(report.scored),
            str(len(subject.marks)),
            f"{subject.reach_cm:g} cm",
            lost or "—",
        )
    out.print(table)


# `cokit ergo table` --------------------------------------------------------------------


@ergo.command("table")
def table_command(
    worker_height: Annotated[
        float,
        typer.Option(
            "--worker-height", min=MIN_STATURE_CM, max=MAX_STATURE_CM, help="The worker, cm."
        ),
    ],
    *,
    weight: Annotated[
        float, typer.Option("--weight", min=0, max=MAX_LOAD_KG, help="The object's weight, kg.")
    ] = 0.0,
    model: ModelOption = "default",  # type: ignore[assignment]  # typer parses the default
    step: Annotated[
        float, typer.Option(help="Object heights every this many cm.", min=1, max=MAX_HEIGHT_CM)
    ] = 7.0,
    plot: Annotated[
        Path | None, typer.Option(help="Write a figure like Fig. 3.6/3.7 (.png, .svg, .html).")
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the rows as JSON.")] = False,
) -> None:
    """Ĉ per object height for one worker, with and without the object's weight."""
    _figure_path("--plot", plot)
    if not math.isfinite(weight) or weight < 0:
        fail(f"--weight: {weight:g} kg is not a weight")
    function = model
    try:
        reach = function.reach_cm(worker_height)
        heights = [float(h) for h in np.arange(step, reach + step + 1e-9, step)]
        zero = function.table(worker_height, heights)
        loaded = function.table(worker_height, heights, weight) if weight > 0 else None
    except ValueError as exc:
        fail(f"--worker-height: {exc}")
    if as_json:
        rows = [
            {"object_height_cm": h, "a": a, "b": b, "c_hat": c}
            | ({"c_hat_loaded": loaded[k][3]} if loaded else {})
            for k, (h, a, b, c) in enumerate(zero)
        ]
        document = {
            "model": function.name,
            "worker_height_cm": worker_height,
            "weight_kg": weight,
            "reach_cm": reach,
            "rows": rows,
        }
        print(json.dumps(document))
    else:
        out.print(
            _function_table(
                function.name,
                worker_height=worker_height,
                reach=reach,
                zero=zero,
                loaded=loaded,
                weight=weight,
            )
        )
    if plot is not None:
        measured = next(
            (s.measured() for s in thesis_subjects() if s.worker_height_cm == worker_height), []
        )
        from cokitting.ergonomics.figures import function_figure
        from cokitting.plots import save

        figure = function_figure(
            function.name,
            worker_height,
            zero,
            loaded=loaded,
            weight_kg=weight,
            measured=measured,
        )
        save(figure, plot, title=f"Ĉ for a {worker_height:g} cm worker")
        err.print(f"figure: {plot}")


def _function_table(
    name: str,
    *,
    worker_height: float,
    reach: float,
    zero: Sequence[tuple[float, int | None, int | None, int | None]],
    loaded: Sequence[tuple[float, int | None, int | None, int | None]] | None,
    weight: float,
) -> Table:
    table = Table(
        title=f"Ĉ of {name!r} for a {worker_height:g} cm worker",
        caption=f"reach {reach:.0f} cm; A' Table A (neck, trunk, legs), B Table B + coupling",
    )
    columns = ["h_o [cm]", "A'", "B", "Ĉ (no load)"] + ([f"Ĉ ({weight:g} kg)"] if loaded else [])
    for column in columns:
        table.add_column(column, justify="right")
    for k in reversed(range(len(zero))):
        h, a, b, c = zero[k]
        cells = [f"{h:g}", *("—" if v is None else str(v) for v in (a, b, c))]
        if loaded:
            cells.append("—" if loaded[k][3] is None else str(loaded[k][3]))
        table.add_row(*cells)
    return table


# `cokit ergo pose`, `compare`, `default` ----------------------------------------------------


POSE_SUFFIXES = (".csv", ".json", ".bvh", ".c3d")


@ergo.command("pose", cls=old_spellings({"--output": "--out"}))
def pose_command(
    worker_height: Annotated[
        float,
        typer.Option(
            "--worker-height", min=MIN_STATURE_CM, max=MAX_STATURE_CM, help="Stature, cm."
        ),
    ],
    *,
    output: Annotated[
        Path, typer.Option("--out", "-o", help="The recording (.csv, .json, .bvh, .c3d).")
    ],
    arm: Annotated[Side, typer.Option(help="The picking arm.")] = "right",
    step: Annotated[
        float, typer.Option(help="Objects every this many cm.", min=1, max=MAX_HEIGHT_CM)
    ] = 7.0,
    frames_per_pick: Annotated[int, typer.Option(help="Frames per object.", min=1, max=1000)] = 1,
    noise_mm: Annotated[
        float, typer.Option(help="Joint jitter, mm (σ).", min=0, max=MAX_JITTER_MM)
    ] = 0.0,
    seed: Annotated[int, typer.Option(help="Seed of the jitter.")] = 0,
    skeleton: Annotated[
        str,
        typer.Option(
            "--skeleton", help="A .bvh file's naming: xsens, rokoko, optitrack, mixamo, cmu."
        ),
    ] = "xsens",
    force: Annotated[bool, typer.Option("--force", help="Replace an existing file.")] = False,
) -> None:
    """Write the kinematic human model's recording of picks at every height: a Kinect
    recording (.csv, .json), a BVH file or Plug-in Gait markers in a C3D file; a
    marks file beside a .bvh or .c3d (their phases)."""
    suffix = output.suffix.lower()
    if suffix not in POSE_SUFFIXES:
        fail(f"-o: {output}: use a {', '.join(POSE_SUFFIXES)} file")
    _refuse_existing(output, force)
    reach_cm = 100 * max_reach_m(Body(worker_height / 100), arm)
    heights = [float(h) for h in np.arange(step, reach_cm, step)]
    with progress_bar("posing") as progress:
        picks = pick_postures(
            worker_height,
            heights,
            arm,
            frames_per_pick=frames_per_pick,
            noise_m=noise_mm / 1000,
            seed=seed,
            progress=progress,
        )
    if suffix in (".csv", ".json"):
        recording = kinect_recording(picks, worker_height, arm)
        _write_new(
            output,
            recording_csv(recording) if suffix == ".csv" else recording_json(recording),
            force,
        )
    else:
        _write_mocap(output, picks, worker_height, skeleton)
    out.print(
        f"{output}: {len(picks.joints)} frames, {len(heights)} object heights from {step:g} to "
        f"{heights[-1]:g} cm (reach {reach_cm:.0f} cm), {arm} arm"
    )


def _write_mocap(output: Path, picks: Picks, worker_height: float, skeleton: str) -> None:
    """A BVH or C3D file of the model's postures, and its marks file (``NAME.marks.csv``)."""
    from cokitting.ergonomics.humanmodel import t_pose
    from cokitting.ergonomics.sources.bvh import SKELETONS, write_bvh
    from cokitting.ergonomics.sources.c3d import write_c3d
    from cokitting.ergonomics.sources.marks import marks_of, write_marks

    try:
        output.parent.mkdir(parents=True, exist_ok=True)
        if output.suffix.lower() == ".bvh":
            if skeleton not in SKELETONS:
                fail(f"--skeleton: {skeleton!r} is none of {', '.join(SKELETONS)}")
            write_bvh(output, picks.joints, t_pose(Body(worker_height / 100)), skeleton=skeleton)
        else:
            write_c3d(output, picks.joints)
        times = np.arange(len(picks.joints)) / 30.0
        output.with_suffix(".marks.csv").write_text(
            write_marks(marks_of(times, picks.phases, picks.object_heights_cm)), encoding="utf-8"
        )
    except ImportError:
        fail("-o: C3D needs ezc3d: pip install 'cokitting[mocap]'")
    except OSError as exc:
        fail(f"-o: {output}: {exc.strerror or exc}")


@ergo.command("video", cls=old_spellings({"--output": "--out"}))
def video_command(
    video: Annotated[str, typer.Argument(help="A video of the worker picking.")],
    *,
    model: Annotated[
        Path, typer.Option("--model", help="MediaPipe's Pose Landmarker model (.task), by path.")
    ],
    output: Annotated[Path, typer.Option("--out", "-o", help="The recording (.csv, .json).")],
    arm: ArmOption = None,
    subject_height: SubjectHeight = None,
    marks: MarksOption = None,
    force: Annotated[bool, typer.Option("--force", help="Replace an existing file.")] = False,
) -> None:
    """A camera recording through MediaPipe's Pose Landmarker: landmarks onto the joints,
    the picks from the hand's stops (or a marks file), written as a skeleton recording."""
    from cokitting.ergonomics.sources.camera import landmark_recording, pose_landmarks
    from cokitting.ergonomics.sources.marks import apply_marks, detect_marks, read_marks

    suffix = output.suffix.lower()
    if suffix not in (".csv", ".json"):
        fail(f"-o: {output}: use a .csv or .json file")
    _refuse_existing(output, force)
    try:
        world, visibility, presence, times = pose_landmarks(Path(video), model)
        recording = landmark_recording(
            world,
            visibility,
            presence,
            times,
            arm=arm,
            subject_height_cm=subject_height,
            source=video,
        )
        if marks is None or marks == "auto":
            if arm is None:
                fail(f"{video}: the picks are found from the picking hand: give --arm")
            recording = apply_marks(recording, detect_marks(recording, arm))
        else:
            recording = apply_marks(recording, read_marks(read_text(marks), marks))
    except RecordingError as exc:
        fail(str(exc))
    _write_new(
        output, recording_csv(recording) if suffix == ".csv" else recording_json(recording), True
    )
    picks = len(
        {
            h
            for h, p in zip(recording.object_heights_cm, recording.phases, strict=True)
            if p == "pick"
        }
    )
    out.print(f"{output}: {len(recording)} frames, {picks} object heights, {recording.source}")


@ergo.command("compare")
def compare_command(
    model: ModelOption = "default",  # type: ignore[assignment]  # typer parses the default
    plot: Annotated[Path | None, typer.Option(help="Write the figure (.png, .svg, .html).")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the figures as JSON.")] = False,
) -> None:
    """How close a function comes to the C0 the thesis measured (167, 180, 187 cm)."""
    _figure_path("--plot", plot)
    function = model
    try:
        agreements = agreement(function)
    except ValueError as exc:
        fail(f"--model: {exc}")
    mad, within, compared = summary(agreements)
    if as_json:
        per_subject = []
        for a in agreements:
            m, w, n = summary([a])
            per_subject.append(
                {
                    "worker_height_cm": a.worker_height_cm,
                    "mad": m,
                    "within_one": w,
                    "marks": n,
                    "unreached": list(a.unreached),
                }
            )
        document = {
            "model": function.name,
            "mad": mad,
            "within_one": within,
            "marks": compared,
            "subjects": per_subject,
        }
        print(json.dumps(document))
    else:
        table = Table(
            title=f"{function.name!r} against the thesis's measured C0",
            caption=f"all: mean |Δ| {mad:.2f}, within ±1 {within:.0%} of {compared} marks",
        )
        for column in ("subject", "marks", "mean |Δ|", "within ±1", "out of reach"):
            table.add_column(column, justify="right")
        for a in agreements:
            m, w, n = summary([a])
            unreached = ", ".join(str(h) for h in a.unreached) or "—"
            table.add_row(f"{a.worker_height_cm} cm", str(n), f"{m:.2f}", f"{w:.0%}", unreached)
        out.print(table)
    if plot is not None:
        from cokitting.ergonomics.figures import agreement_figure
        from cokitting.plots import save

        save(agreement_figure(function.name, agreements), plot, title="Ĉ against C0")
        err.print(f"figure: {plot}")


@ergo.command("default", cls=old_spellings({"--output": "--out"}))
def default_command(
    output: Annotated[Path, typer.Option("--out", "-o", help="The function file to write.")],
    step: Annotated[
        float, typer.Option(help="Object heights every this many cm.", min=0.5, max=MAX_HEIGHT_CM)
    ] = 1.0,
    force: Annotated[bool, typer.Option("--force", help="Replace an existing file.")] = False,
) -> None:
    """Rebuild the default function (the bundled file) from the kinematic human model."""
    with progress_bar("posing") as progress:
        function = default_function_file(step, progress)
    _write_new(output, function.to_json(), force)
    subject = function.subjects[0]
    out.print(
        f"{output}: {len(subject.marks)} marks up to {subject.reach_cm:g} cm for the "
        f"{subject.worker_height_cm:g} cm reference stature"
    )
