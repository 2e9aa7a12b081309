"""`cokit reba` and `cokit ergo`: results on stdout, errors on stderr with exit status 2."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from cokitting.cli import app
from cokitting.ergonomics import ergonomic_function
from cokitting.ergonomics.catalogue import default_function

runner = CliRunner()

LIFT = {
    "neck_flexion": -10,
    "trunk_flexion": 70,
    "trunk_twist": 15,
    "knee_flexion": 90,
    "upper_arm_flexion": 50,
    "lower_arm_flexion": 30,
    "wrist_flexion": 20,
    "load_kg": 7,
    "coupling": 1,
    "activity_repeated": True,
}


def cokit(*args: str, stdin: str | None = None) -> tuple[int, str, str]:
    """Exit status, stdout, and stderr with the console's line wrapping undone."""
    result = runner.invoke(app, list(args), input=stdin)
    return result.exit_code, result.stdout, " ".join(result.stderr.split())


def test_reba_of_one_posture_and_of_a_list(tmp_path: Path) -> None:
    one = tmp_path / "lift.json"
    one.write_text(json.dumps(LIFT))
    code, stdout, _ = cokit("reba", str(one), "--json")
    assert code == 0
    result = json.loads(stdout)
    assert (result["table_a"], result["score_b"], result["reba"], result["risk"]) == (
        8,
        6,
        11,
        "very high",
    )
    code, stdout, _ = cokit("reba", "-", "--json", stdin=json.dumps([LIFT, {}]))
    assert code == 0
    assert [r["reba"] for r in json.loads(stdout)] == [11, 1]
    code, stdout, _ = cokit("reba", str(one))
    assert code == 0 and "very high" in stdout and "table_c" in stdout


def test_reba_refuses_impossible_postures_naming_them(tmp_path: Path) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps([LIFT, {"neck_flexion": 120}, {"coupling": 5, "load_kg": -2}]))
    code, stdout, stderr = cokit("reba", str(bad))
    assert code == 2 and stdout == ""
    assert "bad.json[1]: neck_flexion" in stderr
    assert "coupling" in stderr and "load_kg" in stderr
    code, stdout, stderr = cokit("reba", "-", stdin="{not json")
    assert code == 2 and stdout == "" and "not valid JSON" in stderr


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("rec") / "subject.csv"
    code, stdout, _ = cokit(
        "ergo",
        "pose",
        "--worker-height",
        "176",
        "--step",
        "25",
        "--frames-per-pick",
        "2",
        "--noise-mm",
        "1",
        "-o",
        str(path),
    )
    assert code == 0 and path.exists() and "176" not in stdout.split(":")[0]
    return path


def test_skeleton_gives_angles_and_reba_per_frame(recording: Path) -> None:
    code, stdout, _ = cokit("ergo", "skeleton", str(recording), "--json")
    assert code == 0
    document = json.loads(stdout)
    frames, summary = document["frames"], document["summary"]
    assert summary["frames"] == len(frames) == summary["scored"]
    assert frames[0]["phase"] == "relaxed" and frames[1]["reba"]["reba"] >= 8
    assert set(frames[1]["angles"]) >= {"trunk_flexion", "top_abduction", "wrist_deviation"}
    assert [m["object_height_cm"] for m in summary["marks"]][:2] == [25, 50]
    code, stdout, _ = cokit("ergo", "skeleton", str(recording))
    assert code == 0 and "per object height" in stdout


def test_skeleton_reports_a_joint_that_is_not_tracked(recording: Path, tmp_path: Path) -> None:
    lines = recording.read_text().splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("time_s"))
    columns = lines[header].split(",")
    cells = lines[header + 2].split(",")
    for part in ("x", "y", "z"):
        cells[columns.index(f"ElbowRight_{part}")] = ""
    cells[columns.index("ElbowRight_state")] = "not_tracked"
    lines[header + 2] = ",".join(cells)
    broken = tmp_path / "broken.csv"
    broken.write_text("\n".join(lines) + "\n")
    code, stdout, _ = cokit("ergo", "skeleton", str(broken), "--json")
    assert code == 0
    document = json.loads(stdout)
    assert document["frames"][1]["problem"] == "not tracked: ElbowRight"
    assert document["frames"][1]["reba"] is None
    assert document["summary"]["not_tracked"] == {"ElbowRight": 1}
    code, stdout, _ = cokit("ergo", "skeleton", str(broken))
    assert "ElbowRight not tracked in 1 frame" in stdout


def test_identify_writes_a_function_file_the_scheduler_reads(
    recording: Path, tmp_path: Path
) -> None:
    out = tmp_path / "function.json"
    code, stdout, _ = cokit("ergo", "identify", str(recording), "--out", str(out), "--name", "me")
    assert code == 0 and "176 cm" in stdout
    function = ergonomic_function(str(out))
    assert function.name == "me"
    assert function.strain(176, 100, 0) == default_function().strain(176, 100, 0)
    code, stdout, stderr = cokit("ergo", "identify", str(recording), "-o", str(out))
    assert code == 2 and "exists" in stderr and stdout == ""
    bad = tmp_path / "bad.csv"
    bad.write_text("time_s,phase\n")
    code, stdout, stderr = cokit("ergo", "identify", str(bad), "-o", str(tmp_path / "x.json"))
    assert code == 2 and "header" in stderr and stdout == ""


def test_table_and_its_figure(tmp_path: Path) -> None:
    figure = tmp_path / "table.png"
    code, stdout, _ = cokit(
        "ergo",
        "table",
        "--worker-height",
        "180",
        "--weight",
        "12",
        "--model",
        "thesis",
        "--plot",
        str(figure),
        "--json",
    )
    assert code == 0 and figure.stat().st_size > 10_000
    document = json.loads(stdout)
    rows = {r["object_height_cm"]: r for r in document["rows"]}
    assert rows[105]["c_hat"] == 4  # Fig. 3.6, 180 cm at 105 cm
    assert rows[105]["c_hat_loaded"] > rows[105]["c_hat"]
    assert rows[217]["c_hat"] is None  # out of reach
    code, stdout, _ = cokit("ergo", "table", "--worker-height", "165")
    assert code == 0 and "reach" in stdout


@pytest.mark.parametrize(
    ("args", "named"),
    [
        (("--worker-height", "300"), "--worker-height"),
        (("--worker-height", "nan"), "--worker-height"),
        (("--worker-height", "170", "--weight", "inf"), "--weight"),
        (("--worker-height", "170", "--model", "nothing"), "--model"),
        (("--worker-height", "170", "--weight", "-3"), "--weight"),
        (("--worker-height", "170", "--plot", "x.gif"), "--plot"),
    ],
)
def test_table_refuses_bad_options(args: tuple[str, ...], named: str) -> None:
    code, stdout, stderr = cokit("ergo", "table", *args)
    assert code == 2 and stdout == "" and named in stderr


@pytest.mark.slow
def test_compare_gives_the_figures_of_the_readme(tmp_path: Path) -> None:
    figure = tmp_path / "compare.svg"
    code, stdout, _ = cokit("ergo", "compare", "--json", "--plot", str(figure))
    assert code == 0 and figure.exists()
    document = json.loads(stdout)
    assert document["model"] == "default" and document["marks"] >= 65
    assert document["mad"] < 1.4 and document["within_one"] > 0.6
    assert [s["worker_height_cm"] for s in document["subjects"]] == [167, 180, 187]


@pytest.mark.slow
def test_default_rebuilds_the_bundled_function(tmp_path: Path) -> None:
    out = tmp_path / "default.json"
    code, _, _ = cokit("ergo", "default", "-o", str(out), "--step", "40")
    assert code == 0
    rebuilt = json.loads(out.read_text())
    bundled = {m.object_height_cm: (m.a, m.b) for m in default_function().data.subjects[0].marks}
    for mark in rebuilt["subjects"][0]["marks"]:
        assert bundled[mark["object_height_cm"]] == (mark["a"], mark["b"])


@pytest.mark.slow
@pytest.mark.parametrize("suffix", [".bvh", ".c3d"])
def test_motion_capture_files_identify_the_same_function(tmp_path: Path, suffix: str) -> None:
    pytest.importorskip("ezc3d")
    kinect, mocap = tmp_path / "k.csv", tmp_path / f"m{suffix}"
    for path in (kinect, mocap):
        code, _, err = cokit(
            "ergo", "pose", "--worker-height", "172", "--step", "30", "-o", str(path)
        )
        assert code == 0, err
    marks = mocap.with_suffix(".marks.csv")
    assert marks.exists()
    code, stdout, _ = cokit(
        "ergo", "skeleton", str(mocap), "--arm", "right", "--marks", str(marks), "--json"
    )
    assert code == 0
    assert json.loads(stdout)["summary"]["source"].startswith(suffix[1:].upper())
    functions = []
    for path, extra in (
        (kinect, []),
        (mocap, ["--marks", str(marks), "--arm", "right", "--subject-height", "172"]),
    ):
        out = tmp_path / f"{path.stem}.json"
        code, _, err = cokit("ergo", "identify", str(path), "-o", str(out), "--name", "f", *extra)
        assert code == 0, err
        functions.append(json.loads(out.read_text())["subjects"])
    assert functions[0] == functions[1]


def test_bad_skeleton_files_exit_2_with_one_line(tmp_path: Path) -> None:
    bvh = tmp_path / "m.bvh"
    assert cokit("ergo", "pose", "--worker-height", "172", "--step", "40", "-o", str(bvh))[0] == 0
    lines = bvh.read_text().splitlines()
    bvh.write_text("\n".join(lines[:-3]) + "\n")
    code, stdout, stderr = cokit("ergo", "skeleton", str(bvh), "--arm", "right")
    assert code == 2 and stdout == "" and "truncated" in stderr and "Traceback" not in stderr
    code, _, stderr = cokit("ergo", "skeleton", str(tmp_path / "x.trc"))
    assert code == 2 and "--format" in stderr
    code, _, stderr = cokit(
        "ergo", "video", "v.mp4", "--model", "no.task", "-o", str(tmp_path / "v.csv")
    )
    assert code == 2 and ("MediaPipe" in stderr or "--model" in stderr)


def test_pose_refuses_an_existing_file_before_posing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def never(*args: object, **kwargs: object) -> None:
        raise AssertionError("posed, though the file is there")

    monkeypatch.setattr("cokitting.cli.ergo.pick_postures", never)
    path = tmp_path / "poses.csv"
    path.write_text("kept\n")
    code, stdout, stderr = cokit("ergo", "pose", "--worker-height", "172", "-o", str(path))
    assert code == 2 and "exists; pass --force" in stderr and stdout == ""
    assert path.read_text() == "kept\n"
