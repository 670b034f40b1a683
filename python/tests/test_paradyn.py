"""The Python bindings against the command line and against physics: the same numbers as the
binary for the default drop, errors carrying their key, the GIL released during a run,
Ctrl-C finalising the outputs, and each command's summary and arrays."""

import json
import math
import os
import subprocess
import threading
import time
import signal
import sys
from pathlib import Path

import numpy as np
import pytest

import paradyn

REPO = Path(__file__).resolve().parents[2]
COARSE = REPO / "solver-configs" / "fsi-coarse.toml"
SOUNDING = REPO / "tests" / "data" / "sounding-wyoming.txt"


def cli_binary() -> Path:
    """The `paradyn` binary of this checkout: $PARADYN_BIN, else target/{release,debug}."""
    env = os.environ.get("PARADYN_BIN")
    if env:
        return Path(env)
    for profile in ("release", "debug"):
        p = REPO / "target" / profile / "paradyn"
        if p.is_file():
            return p
    pytest.fail("no paradyn binary: build it (cargo build) or set PARADYN_BIN")


def test_default_drop_gives_the_numbers_of_the_command_line(tmp_path):
    r = paradyn.drop()
    out = tmp_path / "cli"
    subprocess.run([str(cli_binary()), "drop", "--quiet", "--out", str(out)], check=True)
    cli = json.loads((out / "summary.json").read_text())
    for k in ("landing_time_s", "landing_position_m", "steady_descent_velocity_mps",
              "max_line_load_n", "steps"):
        assert r.summary[k] == cli[k], k
    table = paradyn.read_csv(out / "trajectory.csv")
    assert set(table) == set(r.series)
    for k, v in table.items():
        np.testing.assert_array_equal(r.series[k], v, err_msg=k)
    # The time series: 1000 m down to the ground, descending.
    z = r.series["z_m"]
    assert z[0] == 1000.0 and z[-1] < 5.0
    assert r.series["t_s"][-1] == pytest.approx(r.summary["landing_time_s"])
    assert (r.out_dir / "run.mcap").stat().st_size > 0


def test_bad_input_raises_with_the_key_and_writes_nothing(tmp_path):
    out = tmp_path / "never"
    with pytest.raises(paradyn.InputError) as e:
        paradyn.drop(set={"payload.mass_kg": -1.0}, out=out)
    assert e.value.key == "payload.mass_kg"
    assert e.value.exit_code == 2
    assert isinstance(e.value, ValueError)
    assert not out.exists()
    with pytest.raises(paradyn.InputError) as e:
        paradyn.drop(set={"payload.no_such_key": 1})
    assert e.value.key == "payload.no_such_key"
    with pytest.raises(paradyn.InputError) as e:
        paradyn.run("nonsense")
    assert e.value.key == "command"
    with pytest.raises(TypeError):
        paradyn.toml_literal(object())


def test_values_are_written_as_toml_literals():
    t = paradyn.toml_literal
    assert t(True) == "true" and t(np.bool_(False)) == "false"
    assert t(3) == "3" and t(np.int64(-2)) == "-2" and t(0.1) == "0.1"
    assert t(float("nan")) == "nan" and t(-math.inf) == "-inf"
    assert t('a "b"') == '"a \\"b\\""'
    assert t([1, 2.5, "x"]) == '[1, 2.5, "x"]' and t(np.array([1.0, 2.0])) == "[1.0, 2.0]"
    assert t({"dist": "normal", "sigma": 2}) == '{ dist = "normal", sigma = 2 }'


def test_a_drop_in_a_sounding_drifts_downwind():
    r = paradyn.drop(set={
        "wind.sounding": SOUNDING,
        "flight.ground_elevation_m": 402,
        "output.plots": False,
    })
    east, north = r.summary["landing_position_m"]
    # The sounding's wind comes from the south-west: the drop drifts north-east.
    assert east > 400 and north > 400
    assert r.frame is None or list(r.frame.columns) == list(r.series)


def test_dispersion_returns_one_row_per_run():
    r = paradyn.dispersion(set={
        "dispersion.runs": 24,
        "flight.initial.altitude_m": 300,
        "output.plots": False,
    })
    assert r.summary["runs_landed"] == 24
    assert len(r.series["landing_east_m"]) == 24
    assert r.series["status"].tolist() == ["landed"] * 24
    east, north = r.series["landing_east_m"], r.series["landing_north_m"]
    assert np.isfinite(east).all() and np.std(east) > 1.0 and np.std(north) > 1.0
    assert r.summary["cep50_m"] > 0


def test_carp_lands_on_the_target_in_the_sounding():
    r = paradyn.carp(set={
        "wind.sounding": SOUNDING,
        "flight.ground_elevation_m": 402,
        "carp.target_m": [500.0, -200.0],
        "carp.release_altitude_m": 600.0,
        "output.plots": False,
    })
    s = r.summary
    tol = r.json("carp.json")["tolerance_m"]
    assert s["converged"] and s["miss_m"] < tol
    # Upwind of the target: the wind blows towards the north-east.
    x, y = s["release_east_m"], s["release_north_m"]
    assert x < 500.0 and y < -200.0
    assert 0.0 < s["drift_bearing_deg"] < 90.0
    # Flown from the solved release point with the command's own settings, the drop lands
    # on the target.
    d = paradyn.drop(set={
        "wind.sounding": SOUNDING,
        "flight.ground_elevation_m": 402,
        "flight.initial.altitude_m": 600.0,
        "flight.initial.position_m": [x, y],
        "output.plots": False,
    })
    e, n = d.summary["landing_position_m"]
    assert math.hypot(e - 500.0, n + 200.0) < tol + 1.0


def test_stability_gives_the_modes_and_the_gust_series():
    r = paradyn.stability(set={"output.plots": False})
    assert r.series and len(r.series["t_s"]) > 10
    report = r.json("stability.json")
    assert report


def test_coeffs_runs_a_coupled_sweep():
    r = paradyn.coeffs(config=COARSE, set={
        "coeffs.alpha_deg": [0.0, 10.0],
        "coeffs.t_end_s": 0.3,
        "coeffs.average_from_s": 0.2,
        "coeffs.window_s": 0.1,
        "coeffs.rigid": True,
        "output.plots": False,
    })
    alpha = r.series["alpha_deg"]
    assert alpha.tolist() == [0.0, 10.0]
    cd = r.series["cd"]
    assert np.all(cd > 0.2) and np.all(cd < 2.0)


def test_the_gil_is_released_during_a_run(tmp_path):
    # The run writes config.toml before it starts and summary.json when it ends, both from
    # native code. Python code that sees the first file without the second ran while the
    # run went on, which it cannot do if the run holds the GIL.
    out = tmp_path / "gil"
    result = {}

    def work():
        result["r"] = paradyn.dispersion(out=out, set={
            "dispersion.runs": 400,
            "flight.initial.altitude_m": 600,
            "output.plots": False,
        })

    t = threading.Thread(target=work)
    t.start()
    seen_running = False
    while t.is_alive():
        if (out / "config.toml").is_file() and not (out / "summary.json").is_file():
            seen_running = True
        time.sleep(0.001)
    t.join()
    assert result["r"].summary["runs_landed"] == 400
    assert seen_running, "Python never ran while the native run went on"


def test_ctrl_c_stops_the_run_and_finalises_its_outputs(tmp_path):
    # A real SIGINT, as Ctrl-C sends it, to a Python process in the middle of a long run.
    out = tmp_path / "interrupted"
    # Python installs its Ctrl-C handler only where SIGINT is not ignored, and a shell runs
    # background jobs (CI under nohup, say) with SIGINT ignored: put the handler back.
    code = (
        "import paradyn, signal, sys\n"
        "signal.signal(signal.SIGINT, signal.default_int_handler)\n"
        "try:\n"
        f"    paradyn.dispersion(out={str(out)!r}, set={{'dispersion.runs': 200000,\n"
        "        'flight.initial.altitude_m': 300, 'output.plots': False})\n"
        "except KeyboardInterrupt:\n"
        "    sys.exit(42)\n"
    )
    child = subprocess.Popen([sys.executable, "-c", code])
    try:
        for _ in range(6000):
            if (out / "config.toml").is_file():
                break
            time.sleep(0.01)
        assert (out / "config.toml").is_file(), "the run did not start"
        time.sleep(0.3)
        child.send_signal(signal.SIGINT)
        assert child.wait(timeout=120) == 42, "KeyboardInterrupt was not raised"
    finally:
        if child.poll() is None:
            child.kill()
    summary = json.loads((out / "summary.json").read_text())
    assert summary, "the interrupted run finalised its summary"
    assert (out / "run.mcap").is_file()
