"""The command line: help, bad input writes nothing, JSON summary, HDF5 layout, failure handling."""

import json

import h5py
import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from wallimpact.cli import main

TINY = ["--set", "sph.d0=0.05", "--set", "scene.length=0.5", "--set", "fluid.c0=40",
        "--set", "run.t_end=0.05", "--set", "run.sample_dt=0.001", "--set", "probes.spacing=0.02"]


def test_help_has_an_example():
    r = CliRunner().invoke(main, ["--help"])
    assert r.exit_code == 0 and "Example" in r.output
    r = CliRunner().invoke(main, ["run", "--help"])
    assert r.exit_code == 0 and "Example" in r.output


@pytest.mark.parametrize("args, key", [
    (["--angle", "50"], "scene.angle_deg"),
    (["--set", "sph.d0=zero"], "sph.d0"),
    (["--set", "nope.key=1"], "nope"),
    (["--v0", "-1"], "scene.v0"),
    (["--set", "sph.cfl=0.9"], "sph.cfl"),  # above the measured stability limit (0.8)
    (["--set", "vof.cfl=0.7", "--solver", "vof"], "vof.cfl"),  # above 0.6
    (["--fidelity", "fast", "--set", "run.stop_fraction=0.3", "--set", "run.stop_hold=0.01"], "run.stop_hold"),
])
def test_bad_input_is_one_line_and_writes_nothing(tmp_path, args, key):
    out = tmp_path / "out"
    r = CliRunner().invoke(main, ["run", "--out", str(out), *args])
    assert r.exit_code == 2
    lines = [ln for ln in r.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"error: {key}")
    assert not out.exists()


def test_bad_config_file(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(yaml.safe_dump({"sph": {"h_over_d0": 5}}))
    r = CliRunner().invoke(main, ["run", "--config", str(cfg), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and "sph.h_over_d0: 5" in r.output and "[1, 2]" in r.output
    assert not (tmp_path / "o").exists()


def test_run_json_and_hdf5_layout(tmp_path):
    out = tmp_path / "out"
    r = CliRunner().invoke(main, ["run", "--angle", "-30", "--v0", "4", "--out", str(out), "--json",
                                  "--set", "run.snapshot_dt=0.025", *TINY])
    assert r.exit_code == 0, r.output
    s = json.loads(r.output.strip().splitlines()[-1])
    for key in ("solver", "angle_deg", "v0", "peak_pressure_pa", "peak_time_s", "peak_position_m",
                "quasi_static_peak_pa", "peak_force_n_per_m", "impulse_n_s_per_m", "n_particles", "n_steps",
                "wall_time_s", "output"):
        assert key in s
    assert s["solver"] == "sph" and s["angle_deg"] == -30.0 and s["v0"] == 4.0
    path = out / "wall_impact_sph_a-30_v4.h5"
    assert s["output"] == str(path) and path.exists()
    assert not list(out.glob(".*tmp*"))
    with h5py.File(path) as f:
        assert f.attrs["status"] == "complete" and f.attrs["config_hash"] == s["config_hash"]
        cfg = yaml.safe_load(f.attrs["config_yaml"])
        assert cfg["scene"]["angle_deg"] == -30.0
        n_pt = f["wall/s"].shape[0]
        n_t = f["wall/time"].shape[0]
        assert f["wall/xy"].shape == (n_pt, 2)
        for name in ("pressure", "pressure_mean", "pressure_instant"):
            assert f[f"wall/{name}"].shape == (n_t, n_pt)
        assert f["wall/force"].shape == (n_t,)
        # Interval maxima bound the means and the instants; the global peak is their max.
        assert np.all(f["wall/pressure"][:] >= f["wall/pressure_mean"][:] - 1e-3)
        assert abs(f["wall/pressure"][:].max() - s["peak_pressure_pa"]) <= 1e-6 * s["peak_pressure_pa"]
        assert f["diagnostics/mass"].shape == f["diagnostics/time"].shape
        assert len(f["snapshots"]) == 3  # t = 0, 0.025, 0.05
        assert f["snapshots/00000/p"].dtype == np.float32


def test_numerical_failure_is_reported_and_nothing_written(tmp_path):
    out = tmp_path / "out"
    r = CliRunner().invoke(main, ["run", "--out", str(out), *TINY, "--set", "sph.cfl=0.8", "--set", "fluid.c0=5",
                                  "--set", "scene.v0=6", "--set", "run.max_density_error=0.05"])
    assert r.exit_code == 3
    assert "numerical failure at t =" in r.output and "(step" in r.output
    assert not list(out.glob("*.h5")) and not list(out.glob(".*tmp*"))


def test_plot_and_info(tmp_path):
    out = tmp_path / "out"
    r = CliRunner().invoke(main, ["run", "--out", str(out), "--json", *TINY])
    assert r.exit_code == 0, r.output
    case = out / "wall_impact_sph_a+0_v2.h5"
    from wallimpact.plots import plot_case
    png, fig = plot_case(case, tmp_path / "p.png")
    assert png.exists() and png.stat().st_size > 0
    axes = fig.axes
    assert len(axes) == 4  # three panels and the colour bar
    assert axes[0].get_ylabel() == "pressure [kPa]" and axes[1].get_ylabel() == "wall force F [kN/m]"
    assert axes[2].get_ylabel() == "distance along the wall s [m]" and axes[3].get_ylabel() == "pressure [Pa]"
    assert all(ax.get_xlabel() == "time t [s]" for ax in axes[:3])
    r = CliRunner().invoke(main, ["plot", str(case), "--out", str(tmp_path / "q.png")])
    assert r.exit_code == 0 and (tmp_path / "q.png").exists()
    r = CliRunner().invoke(main, ["info"])
    assert r.exit_code == 0 and "numba threading layer" in r.output and "threads" in r.output


def test_xdmf_sidecar_names_existing_datasets_with_their_shapes(tmp_path):
    import xml.etree.ElementTree as ET

    out = tmp_path / "out"
    r = CliRunner().invoke(main, ["run", "--out", str(out), "--json", "--set", "run.snapshot_dt=0.02", *TINY])
    assert r.exit_code == 0, r.output
    s = json.loads(r.output.strip().splitlines()[-1])
    xdmf = tmp_path / "out" / "wall_impact_sph_a+0_v2.xdmf"
    assert s["xdmf"] == str(xdmf) and xdmf.exists()
    root = ET.parse(xdmf).getroot()
    grids = root.findall("./Domain/Grid/Grid")
    assert len(grids) == 4  # t = 0, 0.02, 0.04 and the final state at t_end = 0.05
    times = [float(g.find("Time").get("Value")) for g in grids]
    assert times == sorted(times) and times[0] == 0.0
    with h5py.File(out / "wall_impact_sph_a+0_v2.h5") as f:
        for g in grids:
            n = int(g.find("Topology").get("NumberOfElements"))
            items = g.findall(".//DataItem")
            assert len(items) >= 2 + 5  # x, y and the fields
            for item in items:
                fname, path = item.text.split(":")
                assert fname == "wall_impact_sph_a+0_v2.h5"
                ds = f[path]
                assert tuple(int(d) for d in item.get("Dimensions").split()) == ds.shape == (n,)
            names = {a.get("Name") for a in g.findall("Attribute")}
            assert {"p", "u", "v", "rho"} <= names


def test_frames_panels_share_one_colour_bar(tmp_path):
    out = tmp_path / "out"
    r = CliRunner().invoke(main, ["run", "--out", str(out), "--set", "run.snapshot_dt=0.02", *TINY])
    assert r.exit_code == 0, r.output
    case = out / "wall_impact_sph_a+0_v2.h5"
    from wallimpact.frames import frames
    png, fig = frames([case, case], [0.0, 0.04], tmp_path / "f.png")
    assert png.exists()
    panels = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    bars = [ax for ax in fig.axes if ax.get_label() == "<colorbar>"]
    assert len(panels) == 4 and len(bars) == 1 and bars[0].get_ylabel() == "pressure [Pa]"
    assert all(ax.get_xlabel() == "x [m]" and ax.get_ylabel() == "y [m]" for ax in panels)
    assert panels[2].get_title().endswith("t = 0.040 s")
    r = CliRunner().invoke(main, ["frames", str(case), "--times", "0.02,oops"])
    assert r.exit_code == 2 and "--times" in r.output
    r = CliRunner().invoke(main, ["frames", str(case), "--times", "0.02", "--out", str(tmp_path / "g.png")])
    assert r.exit_code == 0 and (tmp_path / "g.png").exists()


def test_animate_writes_a_gif_and_explains_a_missing_encoder(tmp_path):
    out = tmp_path / "out"
    r = CliRunner().invoke(main, ["run", "--out", str(out), "--set", "run.snapshot_dt=0.025", *TINY])
    assert r.exit_code == 0, r.output
    case = out / "wall_impact_sph_a+0_v2.h5"
    from PIL import Image

    from wallimpact.frames import animate
    gif = animate([case], tmp_path / "a.gif")
    with Image.open(gif) as im:
        assert im.n_frames == 3  # snapshots at 0, 0.025, 0.05
    r = CliRunner().invoke(main, ["frames", str(case), "--times", "0", "--out", str(tmp_path / "f.png"),
                                  "--animate", str(tmp_path / "a.avi")])
    assert r.exit_code == 0 and "animation skipped" in r.output


def test_verbose_logs_scene_decisions_and_quiet_does_not(tmp_path, caplog):
    import logging

    with caplog.at_level(logging.DEBUG, logger="wallimpact"):
        r = CliRunner().invoke(main, ["-v", "run", "--out", str(tmp_path / "o"), *TINY])
        assert r.exit_code == 0, r.output
        infos = [rec for rec in caplog.records if rec.levelno == logging.INFO and "scene: wall height" in
                 rec.getMessage()]
        assert infos
        caplog.clear()
        r = CliRunner().invoke(main, ["-q", "run", "--out", str(tmp_path / "o"), *TINY])
        assert r.exit_code == 0
        assert logging.getLogger("wallimpact").getEffectiveLevel() == logging.WARNING
        assert not [rec for rec in caplog.records if rec.levelno == logging.INFO and rec.name.startswith("wallimpact")]


def test_every_subcommand_help_has_an_example():
    for name in main.commands:
        r = CliRunner().invoke(main, [name, "--help"])
        assert r.exit_code == 0 and "Example:" in r.output, name


def test_vof_xdmf_is_a_2d_mesh_with_its_cell_fields(tmp_path):
    import xml.etree.ElementTree as ET

    out = tmp_path / "out"
    r = CliRunner().invoke(main, ["run", "--solver", "vof", "--out", str(out), "--json", "--set", "vof.dx=0.05",
                                  "--set", "run.snapshot_dt=0.025", *TINY])
    assert r.exit_code == 0, r.output
    s = json.loads(r.output.strip().splitlines()[-1])
    root = ET.parse(s["xdmf"]).getroot()
    grids = root.findall("./Domain/Grid/Grid")
    assert len(grids) == 3
    with h5py.File(s["output"]) as f:
        for g in grids:
            topo = g.find("Topology")
            assert topo.get("TopologyType") == "2DCoRectMesh"
            ny1, nx1 = (int(v) for v in topo.get("Dimensions").split())
            names = {a.get("Name") for a in g.findall("Attribute")}
            assert {"p", "u", "v", "F", "open_volume"} <= names
            for a in g.findall("Attribute"):
                assert a.get("Center") == "Cell"
                item = a.find("DataItem")
                fname, path = item.text.split(":")
                assert f[path].shape == (ny1 - 1, nx1 - 1)
                assert tuple(int(d) for d in item.get("Dimensions").split()) == f[path].shape


def test_defaults_prints_the_reference_config_and_its_table():
    from pathlib import Path
    r = CliRunner().invoke(main, ["defaults"])
    assert r.exit_code == 0
    assert r.output == (Path(__file__).parent.parent / "configs" / "default.yaml").read_text()
    assert yaml.safe_load(r.output)["sph"]["d0"] == 0.005
    r = CliRunner().invoke(main, ["defaults", "--markdown"])
    assert r.exit_code == 0 and r.output.startswith("| key | default | unit | allowed | meaning |")


def test_sweep_and_report_through_the_command_line(tmp_path):
    cfg = tmp_path / "s.yaml"
    cfg.write_text(yaml.safe_dump({"name": "tiny", "fidelity": "smoke", "scene": {"length": 0.5},
                                   "run": {"t_end": 0.03}, "sweep": {"solver": ["sph", "vof"],
                                                                     "scene.angle_deg": [0, -20]}}))
    out = tmp_path / "out"
    r = CliRunner().invoke(main, ["sweep", str(cfg), "--out", str(out), "--jobs", "1", "--definition",
                                  "quasi_static", "--reading", "text"])
    assert r.exit_code == 0, r.output
    last = r.output.strip().splitlines()[-1]
    assert last == f"sweep tiny: 4 of 4 cases complete, 0 failed; results in {out / 'tiny'}"
    summary = json.loads((out / "tiny" / "summary.json").read_text())
    assert summary["definition"] == "quasi_static" and summary["reading"] == "text" and summary["n_cases"] == 4
    r = CliRunner().invoke(main, ["report", str(out / "tiny")])  # the defaults: impact_stage, mirrored
    assert r.exit_code == 0, r.output
    summary = json.loads((out / "tiny" / "summary.json").read_text())
    assert summary["definition"] == "impact_stage" and summary["reading"] == "mirrored"
    r = CliRunner().invoke(main, ["report", str(out / "tiny"), "--uncertainty", str(tmp_path / "none.csv")])
    assert r.exit_code == 2 and r.output.startswith("error: --uncertainty: ")
    (tmp_path / "empty").mkdir()
    r = CliRunner().invoke(main, ["report", str(tmp_path / "empty")])
    assert r.exit_code == 2 and len(r.output.strip().splitlines()) == 1 and "no complete case files" in r.output
    r = CliRunner().invoke(main, ["sweep", str(cfg), "--out", str(out), "--jobs", "0"])
    assert r.exit_code == 2 and r.output.startswith("error: --jobs: 0 is not allowed")
    # a --uncertainty file that is not a study's gci.csv is refused before any case runs
    (tmp_path / "not_gci.csv").write_text("a,b\n1,2\n")
    r = CliRunner().invoke(main, ["sweep", str(cfg), "--out", str(tmp_path / "out2"), "--uncertainty",
                                  str(tmp_path / "not_gci.csv")])
    assert r.exit_code == 2 and len(r.output.strip().splitlines()) == 1, r.output
    assert r.output.startswith("error: --uncertainty: ") and "it has no column solver" in r.output
    assert not (tmp_path / "out2").exists()
