"""Bad input on the command lines: one line on stderr, exit 2, before any long work.

The project's rule (README): bad input on a command line gets one clear line on
stderr naming the input and the accepted range, exit code 2, before any long work, and
no file that existed is touched unless the new one is complete. Each case here was found
by attacking ``powertrain-demo`` and ``cvt-fmu``; each test checks the exit code, the
stderr line and that the files that were there are byte for byte the same.

"Before any long work" is checked by replacing what would do the work (the FMU build,
the instantiation of an FMU, the physics) with a function that fails the test.
Unwritable folders: the tests run as root, for whom permission bits stop nothing, so
they write into ``/sys`` (sysfs refuses to create files, root included).

Runs use stand-in FMUs (``powertrain_demo.stand_in``) except where the FMUs' own
declared ranges or their own refusals are the point: those use the project's FMUs,
built once for the module (two seconds), and are only read or initialised, never run.
"""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cvt_fmu import cli as cvt_cli
from cvt_fmu.commands import safeguards
from powertrain_demo import cli
from powertrain_demo.layout import layout_for
from powertrain_demo.recording import recorded_entities
from powertrain_demo.stand_in import build_stand_ins

PREVIOUS_JSON = b'{"previous": true}\n'
PREVIOUS_RRD = b"previous complete recording\n"
UNWRITABLE = Path("/sys")  # creating a file here fails with EACCES, for root as well

VEHICLE_FIELDS = tuple(f.name for f in dataclasses.fields(
    __import__("cvt_fmu.vehicle", fromlist=["VehicleParams"]).VehicleParams))


# ---------------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def stand_in_dir(tmp_path_factory):
    folder = tmp_path_factory.mktemp("bad_input_stand_ins")
    build_stand_ins(layout_for("belt"), folder,
                    extra_outputs={"engine": ("fuel_rate",), "vehicle": ("distance",)},
                    parameters={"vehicle": VEHICLE_FIELDS, "cvt": ("fidelity",)})
    return folder


@pytest.fixture(scope="module")
def real_fmu_dir(tmp_path_factory):
    """The project's FMUs of the belt layout (their modelDescription declares the ranges)."""
    from fmu_build.build import build_fmus

    folder = tmp_path_factory.mktemp("bad_input_real_fmus")
    build_fmus(folder, ["Driver", "Engine", "BeltCVT", "Vehicle", "CVTController"])
    return folder


@pytest.fixture
def previous(tmp_path):
    """A folder holding a previous complete run.json and run.rrd."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "run.json").write_bytes(PREVIOUS_JSON)
    (out / "run.rrd").write_bytes(PREVIOUS_RRD)
    return out


def assert_previous_intact(out: Path) -> None:
    """run.json and run.rrd as they were, and nothing else in the folder (no temporary)."""
    assert (out / "run.json").read_bytes() == PREVIOUS_JSON
    assert (out / "run.rrd").read_bytes() == PREVIOUS_RRD
    assert sorted(p.name for p in out.iterdir()) == ["run.json", "run.rrd"]


def one_line(err: str) -> str:
    """The single line on stderr (no traceback, nothing else)."""
    lines = [line for line in err.strip().splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err[-1500:]
    return lines[0]


def fail(what: str):
    def refuse(*_a, **_k):
        raise AssertionError(f"{what} despite a bad option")

    return refuse


@pytest.fixture
def no_work(monkeypatch):
    """Neither an FMU build nor an FMU instantiation may happen."""
    monkeypatch.setattr("powertrain_demo.fmus.ensure_fmus", fail("FMUs built"))
    monkeypatch.setattr("powertrain_demo.master._instantiate", fail("an FMU instantiated"))


def demo(capsys, *args) -> tuple[int, str]:
    """``powertrain-demo ARGS`` in this process: exit code, the one stderr line."""
    code = cli.main([str(a) for a in args])
    return code, one_line(capsys.readouterr().err)


def stand_in_args(folder, *extra):
    return ["--cycle", "hwfet", "--stop", "2", "--step", "0.05", "--no-build",
            "--fmu-dir", str(folder), "--no-progress", *extra]


def outputs(out: Path) -> list[str]:
    return ["--json", str(out / "run.json"), "--rrd", str(out / "run.rrd")]


def run_demo(*args, timeout=120, **popen) -> subprocess.CompletedProcess:
    """``powertrain-demo ARGS`` as a user runs it: a fresh process."""
    return subprocess.run([sys.executable, "-m", "powertrain_demo", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout, **popen)


# ------------------------------------------------ 1. outputs that cannot be written


def test_an_unwritable_json_folder_is_refused_before_any_work(capsys, no_work):
    code, line = demo(capsys, "--cycle", "hwfet", "--json", UNWRITABLE / "cvt.json")
    assert code == 2
    assert line == ("powertrain-demo: error: --json '/sys/cvt.json': folder '/sys' cannot "
                    "be written (Permission denied)")


def test_an_unwritable_rrd_folder_leaves_the_json_as_it_was(capsys, no_work, previous):
    code, line = demo(capsys, "--cycle", "hwfet", "--json", previous / "run.json",
                      "--rrd", UNWRITABLE / "run.rrd")
    assert code == 2
    assert line == ("powertrain-demo: error: --rrd '/sys/run.rrd': folder '/sys' cannot be "
                    "written (Permission denied)")
    assert_previous_intact(previous)


def test_an_output_under_a_regular_file_is_refused(capsys, no_work, tmp_path):
    (tmp_path / "notes.txt").write_text("keep")
    code, line = demo(capsys, "--json", tmp_path / "notes.txt" / "run.json")
    assert code == 2
    assert line.endswith(f"'{tmp_path / 'notes.txt'}' is a file, not a folder")
    assert (tmp_path / "notes.txt").read_text() == "keep"


# ------------------------------------------ 2. an existing path that is not a file


def test_a_device_as_json_is_refused_and_stays_a_device(capsys, no_work):
    code, line = demo(capsys, "--json", "/dev/full")
    assert code == 2
    assert line == ("powertrain-demo: error: --json '/dev/full' exists and is not a regular "
                    "file (a device, pipe or socket is never replaced); name a file")
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)


def test_a_fifo_as_rrd_is_refused_and_stays_a_fifo(capsys, no_work, tmp_path):
    fifo = tmp_path / "run.rrd"
    os.mkfifo(fifo)
    code, line = demo(capsys, "--rrd", fifo)
    assert code == 2 and "--rrd" in line and "is not a regular file" in line
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)


# ---------------------------------------- 3. out-of-range start values (real FMUs)


@pytest.mark.fmu
@pytest.mark.parametrize(("param", "message"), [
    ("cvt.friction_model=9",
     "cvt.friction_model = 9 is outside the accepted range [1, 4] (declared by BeltCVT.fmu)"),
    ("cvt.fidelity=9",
     "cvt.fidelity = 9 is outside the accepted range [0, 1] (declared by BeltCVT.fmu)"),
    ("controller.variator.friction_model=0",
     "controller.variator.friction_model = 0 is outside the accepted range [1, 4] "
     "(declared by CVTController.fmu)"),
])
def test_a_start_value_outside_the_declared_range_is_refused_before_instantiation(
        capsys, monkeypatch, real_fmu_dir, previous, param, message):
    monkeypatch.setattr("powertrain_demo.master._instantiate", fail("an FMU instantiated"))
    code, line = demo(capsys, *stand_in_args(real_fmu_dir, "--param", param,
                                             *outputs(previous)))
    assert code == 2
    assert line == f"powertrain-demo: error: {message}"
    assert_previous_intact(previous)


@pytest.mark.fmu
@pytest.mark.parametrize(("param", "message"), [
    # ranges the modelDescription does not declare: the FMU refuses them when initialised
    ("controller.safety_factor=-5", "CVTController: safety_factor = -5.0 is outside the "
                                    "accepted range [1, 5]"),
    ("vehicle.mass_kg=1e300", "Vehicle: mass_kg = 1e+300 kg is outside the accepted range "
                              "[100, 50000] kg"),
    ("engine.launch_device=diesel", "Engine: launch_device = 'diesel' is not one of "
                                    "'torque_converter', 'clutch', 'none'"),
])
def test_a_start_value_the_fmu_refuses_writes_nothing(real_fmu_dir, previous, param,
                                                       message):
    proc = run_demo(*stand_in_args(real_fmu_dir, "--param", param, *outputs(previous)))
    line = one_line(proc.stderr)
    assert proc.returncode == 2, proc.stderr
    assert line.startswith("powertrain-demo: error: ") and "failed to initialise" in line
    assert line.endswith(message), line
    assert_previous_intact(previous)  # no PARTIAL files over the good ones


@pytest.mark.fmu
def test_an_fmu_refusing_its_first_step_writes_nothing(capsys, stand_in_dir, previous):
    code, line = demo(capsys, *stand_in_args(stand_in_dir, "--param", "cvt.fail_at_s=0",
                                             *outputs(previous)))
    assert code == 2
    assert line.startswith("powertrain-demo: error: cvt (BeltCVT.fmu) stopped the run at "
                           "t = 0 s")
    assert line.endswith("stand-in BeltCVT refuses the step at t = 0 s")
    assert_previous_intact(previous)


# -------------------------------------- 4. an input as --param; one file for two outputs


@pytest.mark.fmu
def test_an_input_given_as_param_is_refused_naming_its_causality(capsys, monkeypatch,
                                                                   real_fmu_dir):
    monkeypatch.setattr("powertrain_demo.master._instantiate", fail("an FMU instantiated"))
    code, line = demo(capsys, *stand_in_args(real_fmu_dir, "--param", "cvt.tau_in=3"))
    assert code == 2
    assert line == ("powertrain-demo: error: cvt.tau_in is an input of BeltCVT.fmu, not a "
                    "parameter: start values (--param) are set only on variables with "
                    "causality 'parameter'")


def test_json_and_rrd_naming_one_file_are_refused(capsys, no_work, previous):
    code, line = demo(capsys, "--json", previous / "run.json",
                      "--rrd", previous / "." / "run.json")
    assert code == 2
    assert line == (f"powertrain-demo: error: --json and --rrd name the same file "
                    f"'{previous / '.' / 'run.json'}'; each needs its own (one would "
                    f"overwrite the other)")
    assert_previous_intact(previous)


def test_an_output_over_the_cycle_file_is_refused(capsys, no_work, tmp_path):
    cycle = tmp_path / "mine.csv"
    cycle.write_text("cycSecs,cycMps\n0,0\n10,5\n")
    code, line = demo(capsys, "--cycle", cycle, "--json", cycle)
    assert code == 2 and "--cycle and --json name the same file" in line
    assert cycle.read_text() == "cycSecs,cycMps\n0,0\n10,5\n"


# ----------------------------------------------------- 5. cycles, stop and record step


@pytest.mark.parametrize("end", ["1e8", "1e300"])
def test_a_cycle_longer_than_the_stated_maximum_is_refused(capsys, no_work, tmp_path, end):
    cycle = tmp_path / "long.csv"
    cycle.write_text(f"cycSecs,cycMps\n0,0\n{end},10\n")
    code, line = demo(capsys, "--cycle", cycle)
    assert code == 2
    assert line == (f"powertrain-demo: error: cycle {cycle}: cycSecs spans {float(end):g} s "
                    f"(0 to {float(end):g} s), longer than the accepted maximum of 1e+06 s")


def test_a_run_whose_samples_do_not_fit_in_memory_is_refused_before_instantiation(
        capsys, monkeypatch, stand_in_dir, tmp_path):
    monkeypatch.setattr("powertrain_demo.master._instantiate", fail("an FMU instantiated"))
    cycle = tmp_path / "big.csv"
    cycle.write_text("cycSecs,cycMps\n0,0\n900000,1\n")  # within 1e6 s; 9e9 steps of 1e-4 s
    code, line = demo(capsys, "--cycle", cycle, "--step", "1e-4", "--no-build",
                      "--fmu-dir", stand_in_dir, "--no-progress")
    assert code == 2
    assert line.startswith("powertrain-demo: error: cycle 'big' (900000 s) at step 0.0001 s "
                           "is 9000000000 steps of ")
    assert "GB of samples: more than half the " in line and line.endswith(
        "shorten it (--stop) or lengthen the step (--step)")


@pytest.mark.fmu
@pytest.mark.parametrize("stop", [3.0, 2.5])
def test_stop_between_two_samples_of_a_sparse_cycle_is_honoured(capsys, stand_in_dir,
                                                                 tmp_path, stop):
    cycle = tmp_path / "sparse.csv"
    cycle.write_text("cycSecs,cycMps\n0,0\n100,10\n")
    out_json, out_rrd = tmp_path / "run.json", tmp_path / "run.rrd"
    code = cli.main(["--cycle", str(cycle), "--stop", str(stop), "--step", "0.05",
                     "--no-build", "--fmu-dir", str(stand_in_dir), "--no-progress",
                     "--json", str(out_json), "--rrd", str(out_rrd)])
    assert code == 0, capsys.readouterr().err
    data = json.loads(out_json.read_text())
    assert data["completed"] is True and data["stopped_at_s"] == pytest.approx(stop)
    assert data["cycle"] == f"sparse[0:{stop:g}s]"
    # the cycle's speed, interpolated: 0.1 m/s per second, passed through by the stand-ins
    assert recorded_entities(out_rrd)["/driver/v_ref"] == round(stop / 0.1) + 1


@pytest.mark.parametrize("stop", ["inf", "nan", "1e9", "0", "-1"])
def test_a_stop_outside_the_cycle_is_refused(capsys, no_work, stop):
    code, line = demo(capsys, "--cycle", "hwfet", "--stop", stop)
    assert code == 2
    assert line == (f"powertrain-demo: error: segment stop (--stop) = {float(stop)!r} s is "
                    f"outside the accepted range (0, 765] s of cycle 'hwfet'")


def test_a_stop_shorter_than_one_step_is_refused(capsys, no_work):
    code, line = demo(capsys, "--cycle", "hwfet", "--stop", "0.005", "--step", "0.01")
    assert code == 2
    assert line == ("powertrain-demo: error: cycle 'hwfet[0:0.005s]' lasts 0.005 s, less "
                    "than one communication step (0.01 s): nothing to run")


@pytest.mark.parametrize("record_step", ["nan", "inf", "0", "-1", "0.001"])
def test_a_bad_record_step_is_refused_before_the_run(capsys, no_work, previous, record_step):
    code, line = demo(capsys, "--cycle", "hwfet", "--step", "0.01",
                      "--record-step", record_step, *outputs(previous))
    assert code == 2
    assert line == (f"powertrain-demo: error: --record-step = {float(record_step)!r} s is "
                    f"outside the accepted range [0.01, inf) s: finite, and no finer than "
                    f"the communication step (--step 0.01 s; the recording keeps every "
                    f"n-th step)")
    assert_previous_intact(previous)


@pytest.mark.fmu
def test_a_garbage_fmu_with_no_build_is_one_line_and_exit_2(stand_in_dir, tmp_path):
    fmus = tmp_path / "fmus"
    shutil.copytree(stand_in_dir, fmus)
    (fmus / "BeltCVT.fmu").write_bytes(b"not a zip file at all\n")
    proc = run_demo(*stand_in_args(fmus))
    assert proc.returncode == 2
    assert one_line(proc.stderr) == (
        f"powertrain-demo: error: cvt: '{fmus / 'BeltCVT.fmu'}' is not a readable FMU "
        f"(BadZipFile: File is not a zip file)")


# ------------------------------------------------------------ 6. the cvt-fmu commands


def cvt_fmu(capsys, *args) -> tuple[int, str]:
    code = cvt_cli.main([str(a) for a in args])
    return code, one_line(capsys.readouterr().err)


@pytest.mark.parametrize(("command", "option", "heavy"), [
    ("oscillator", "--plots", "cvt_fmu.oscillator.lyapunov_spectrum"),
    ("belt-pass", "--plots", "cvt_fmu.belt.run_belt_pass"),
    ("chain", "--plots", "cvt_fmu.chain.simulate_chain"),
    ("build", "--out", "fmu_build.build.build_fmus"),
])
def test_an_output_folder_that_cannot_be_written_is_refused_before_the_work(
        capsys, monkeypatch, tmp_path, command, option, heavy):
    monkeypatch.setattr(heavy, fail("the work started"))
    code, line = cvt_fmu(capsys, command, option, UNWRITABLE / "figures")
    assert code == 2
    assert line == (f"cvt-fmu {command}: error: {option} '/sys/figures': folder '/sys' "
                    f"cannot be written (Permission denied)")
    (tmp_path / "file").write_bytes(b"keep")
    code, line = cvt_fmu(capsys, command, option, tmp_path / "file")
    assert code == 2
    assert line == (f"cvt-fmu {command}: error: {option} '{tmp_path / 'file'}' is a file, "
                    f"not a folder")
    assert (tmp_path / "file").read_bytes() == b"keep"


def test_chain_rrd_that_cannot_be_written_is_refused_before_the_work(capsys, monkeypatch,
                                                                     tmp_path):
    monkeypatch.setattr("cvt_fmu.chain.simulate_chain", fail("the chain ran"))
    code, line = cvt_fmu(capsys, "chain", "--rrd", UNWRITABLE / "chain.rrd")
    assert code == 2
    assert line == ("cvt-fmu chain: error: --rrd '/sys/chain.rrd': folder '/sys' cannot be "
                    "written (Permission denied)")
    (tmp_path / "file").write_bytes(b"keep")
    code, line = cvt_fmu(capsys, "chain", "--rrd", tmp_path / "file" / "chain.rrd")
    assert code == 2 and line.endswith(f"'{tmp_path / 'file'}' is a file, not a folder")
    code, line = cvt_fmu(capsys, "chain", "--rrd", tmp_path)
    assert code == 2 and line.endswith(f"--rrd '{tmp_path}' is a folder, not a file")
    assert (tmp_path / "file").read_bytes() == b"keep"


def test_chain_rrd_failing_mid_write_keeps_the_previous_recording(capsys, monkeypatch,
                                                                  tmp_path):
    from cvt_fmu.commands import chain

    rrd = tmp_path / "chain.rrd"
    rrd.write_bytes(PREVIOUS_RRD)

    def half_written(_result, path, *, name):
        Path(path).write_bytes(b"RRF2 half")
        raise RuntimeError("Failed to write: No space left on device")

    monkeypatch.setattr(chain, "write_rrd", half_written)
    code, line = cvt_fmu(capsys, "chain", "--duration", "0.002", "--no-progress",
                         "--rrd", rrd)
    assert code == 2
    assert line == (f"cvt-fmu chain: error: '{rrd}' cannot be written (Failed to write: No "
                    f"space left on device); no output was changed ({rrd} left as they were)")
    assert rrd.read_bytes() == PREVIOUS_RRD
    assert [p.name for p in tmp_path.iterdir()] == ["chain.rrd"]


@pytest.mark.parametrize("budget", ["-1", "nan", "0", "inf"])
def test_belt_pass_time_budget_must_be_finite_and_positive(capsys, monkeypatch, budget):
    monkeypatch.setattr("cvt_fmu.belt.run_belt_pass", fail("the pass ran"))
    code, line = cvt_fmu(capsys, "belt-pass", "--solve-inlet", "--time-budget", budget)
    assert code == 2
    assert line == (f"cvt-fmu belt-pass: error: --time-budget = {float(budget)!r} s is "
                    f"outside the accepted range (0, inf) s")


# ------------------------------------------------------------------- 7. interrupts


@pytest.mark.fmu
def test_a_sigint_between_the_two_renames_takes_effect_after_both(capsys, monkeypatch,
                                                                   stand_in_dir, previous):
    real_replace = os.replace
    renamed = []

    def replace_then_sigint(src, dst):
        real_replace(src, dst)
        renamed.append(Path(dst).name)
        if len(renamed) == 1:
            signal.raise_signal(signal.SIGINT)  # Ctrl-C right after the first rename

    monkeypatch.setattr(safeguards.os, "replace", replace_then_sigint)
    code = cli.main(stand_in_args(stand_in_dir, *outputs(previous)))
    err = capsys.readouterr().err
    assert code == 130, err
    assert renamed == ["run.json", "run.rrd"]  # the second rename was not cut off
    assert one_line(err) == (f"powertrain-demo: interrupted (SIGINT) as the outputs were "
                             f"renamed into place; {previous / 'run.json'}, "
                             f"{previous / 'run.rrd'} complete and new")
    assert json.loads((previous / "run.json").read_text())["stopped_at_s"] == pytest.approx(2)
    assert recorded_entities(previous / "run.rrd")["/vehicle/v"] == 21  # 2 s at 0.1 s
    assert sorted(p.name for p in previous.iterdir()) == ["run.json", "run.rrd"]


@pytest.mark.fmu
def test_a_failing_second_rename_puts_the_first_file_back(capsys, monkeypatch, stand_in_dir,
                                                          previous):
    real_replace = os.replace

    def refuse_the_recording(src, dst):
        if Path(dst).name == "run.rrd" and ".partial" in Path(src).name:
            raise PermissionError(13, "Permission denied")
        real_replace(src, dst)

    monkeypatch.setattr(safeguards.os, "replace", refuse_the_recording)
    code, line = demo(capsys, *stand_in_args(stand_in_dir, *outputs(previous)))
    assert code == 2
    assert line == (f"powertrain-demo: error: '{previous / 'run.rrd'}' cannot be written "
                    f"(Permission denied); no output was changed ({previous / 'run.json'}, "
                    f"{previous / 'run.rrd'} left as they were)")
    assert_previous_intact(previous)  # the new JSON was renamed, then the old one put back


def start_and_wait_for_our_code(args, **popen) -> subprocess.Popen:
    """Start the demo with -X importtime; return once its cli module is imported.

    The interpreter's own start-up (``site``, the editable install's import hook: about
    50 ms on this machine) runs before any line of the project and is Python's own;
    what the project answers for starts with ``powertrain_demo``.
    """
    proc = subprocess.Popen([sys.executable, "-X", "importtime", "-m", "powertrain_demo",
                             *map(str, args)], stderr=subprocess.PIPE, text=True, **popen)
    for line in proc.stderr:
        if line.rstrip().endswith("| powertrain_demo.cli"):
            return proc
    raise AssertionError(f"powertrain_demo.cli was never imported (exit {proc.wait()})")


@pytest.mark.fmu
@pytest.mark.parametrize("delay_s", [0.0, 0.05, 0.2])
def test_an_early_sigint_is_one_line_and_exit_130(stand_in_dir, previous, delay_s):
    proc = start_and_wait_for_our_code(
        ["--cycle", "hwfet", "--no-build", "--fmu-dir", stand_in_dir, *outputs(previous)])
    time.sleep(delay_s)
    proc.send_signal(signal.SIGINT)
    err = proc.stderr.read()
    code = proc.wait(timeout=60)
    lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith("import time:")]
    assert code == 130 and len(lines) == 1 and "Traceback" not in err, (code, err[-1500:])
    assert lines[0].startswith("powertrain-demo: interrupted"), lines
    assert "(SIGINT)" in lines[0] and "nothing written" in lines[0], lines
    assert_previous_intact(previous)


@pytest.mark.fmu
def test_an_inherited_ignored_sigint_stays_ignored(stand_in_dir, tmp_path):
    out_json = tmp_path / "run.json"

    def ignore_sigint():  # what nohup-like wrappers and `cmd &` in a script do
        signal.signal(signal.SIGINT, signal.SIG_IGN)

    proc = subprocess.Popen(
        [sys.executable, "-m", "powertrain_demo", "--cycle", "hwfet", "--stop", "60",
         "--no-build", "--fmu-dir", str(stand_in_dir), "--json", str(out_json)],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
        preexec_fn=ignore_sigint)
    seen = ""
    for chunk in iter(lambda: proc.stderr.read(1), ""):  # the bar redraws with \r
        seen += chunk
        if "s simulated" in seen:  # stepping, with the master's handlers in place
            break
    for _ in range(3):
        proc.send_signal(signal.SIGINT)
        time.sleep(0.05)
    err = seen + proc.stderr.read()
    assert proc.wait(timeout=120) == 0, err[-1500:]
    assert "interrupted" not in err
    assert json.loads(out_json.read_text())["stopped_at_s"] == pytest.approx(60.0)


def test_the_handlers_leave_an_ignored_sigint_ignored():
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with safeguards.interrupts_raise():
            assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
            flag = safeguards.SignalFlag()
            flag.install()
            assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
            flag.uninstall()
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, previous)
