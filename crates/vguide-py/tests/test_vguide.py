"""The Python package against the CLI: the same scenario, experiment, sweep and log give
the same numbers, bit for bit, through Python."""

from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import vguide
from conftest import REPO, run


def read_csv(path: Path) -> pd.DataFrame:
    """A CSV read back to the exact doubles written (pandas 3 does by default)."""
    if int(pd.__version__.split(".")[0]) >= 3:
        return pd.read_csv(path)
    return pd.read_csv(path, float_precision="round_trip")


def test_a_simulated_scenario_equals_the_clis_csv(cli, tmp_path):
    scenario = REPO / "examples" / "passive.toml"
    csv = tmp_path / "passive.csv"
    run(cli, "simulate", "--config", str(scenario), "--out", str(csv), "-q")
    df = vguide.simulate(scenario)
    expected = read_csv(csv)
    assert list(df.columns) == list(expected.columns) == list(vguide.columns()["name"])
    assert len(df) == len(expected) > 1000
    # A column of whole numbers reads back as integers: the values must match exactly.
    pd.testing.assert_frame_equal(df, expected, check_exact=True, check_dtype=False)


def test_a_scenario_given_as_a_dict_runs_and_bad_keys_name_themselves():
    df = vguide.simulate(
        {
            "sim": {"duration": 0.5},
            "fixture": {"kind": "active", "k_pf": 5.0},
            "input": {"kind": "none"},
        }
    )
    assert len(df) == 500
    # The active fixture drags the resting master forward along the default line (+x).
    assert df["vm_x"].iloc[-1] > 0.0 and np.isfinite(df.to_numpy()).any()
    with pytest.raises(ValueError, match="k_tau"):
        vguide.simulate({"fixture": {"kind": "passive", "k_tau": 2.0}})


def test_an_experiments_dataframe_equals_its_results_csv_and_the_clis(cli, tmp_path):
    args = dict(subjects=3, trials=3, seed=4)
    df = vguide.experiment("speed-matching", out=tmp_path / "py", **args)
    from_file = read_csv(tmp_path / "py" / "results.csv")
    pd.testing.assert_frame_equal(df, from_file, check_exact=True, check_dtype=False)
    run(cli, "experiment", "speed-matching", "--subjects", "3", "--trials", "3", "--seed", "4",
        "--out", str(tmp_path / "cli"), "-q")
    assert (tmp_path / "py" / "results.csv").read_bytes() == (tmp_path / "cli" / "results.csv").read_bytes()
    assert len(df) == 3 * 5 * 3 and set(df["condition"]) >= {"freehand", "passive+sg"}
    with pytest.raises(ValueError, match="results.csv"):
        vguide.experiment("speed-matching", out=tmp_path / "py", **args)


def test_a_log_read_from_python_has_every_tick(cli, tmp_path):
    log = tmp_path / "s.mcap"
    done = run(cli, "run", "--duration", "1", "--realtime", "off", "--log", str(log))
    ticks = int(done.stdout.split("session: ")[1].split()[0])
    df = vguide.read_log(log)
    assert len(df) == ticks == 1000
    # Every tick, in order: the times increase and none is missing.
    assert (np.diff(df["t"]) > 0).all()
    exported = tmp_path / "s.csv"
    run(cli, "log", "export", "--csv", str(exported), str(log))
    pd.testing.assert_frame_equal(df, read_csv(exported), check_exact=True, check_dtype=False)
    trials = vguide.log_trials(log)
    assert len(trials) == 1 and trials["err"].iloc[0] > 0.0


def test_a_guide_loads_with_its_arrays(cli, tmp_path):
    demo, guide = tmp_path / "demo.csv", tmp_path / "guide.json"
    run(cli, "demo", "synth", "--shape", "line", "--out", str(demo))
    run(cli, "demo", "import", str(demo), "--out", str(guide))
    g = vguide.load_guide(guide)
    assert g["points"].shape == (len(g["s"]), 3) and len(g["speed"]) == len(g["s"])
    assert abs(g["s"][-1] - g["length_m"]) < 1e-9


def test_a_demonstration_imported_from_python_is_the_clis_guide(cli, tmp_path):
    demo = tmp_path / "demo.csv"
    run(cli, "demo", "synth", "--shape", "circle", "--out", str(demo))
    run(cli, "demo", "import", str(demo), "--out", str(tmp_path / "cli.json"),
        "--resample-step", "0.002", "--pause-min", "0.5")
    g = vguide.import_demo(demo, tmp_path / "py.json", resample_step=0.002, pause_min=0.5)
    assert (tmp_path / "py.json").read_bytes() == (tmp_path / "cli.json").read_bytes()
    assert len(g["s"]) > 10 and abs(np.median(np.diff(g["s"])) - 0.002) < 1e-4
    with pytest.raises(ValueError, match="resample"):
        vguide.import_demo(demo, tmp_path / "bad.json", resample_step=-1.0)
    with pytest.raises(ValueError, match="unknown import option|units"):
        vguide.import_demo(demo, tmp_path / "bad.json", units="inch")
    assert not (tmp_path / "bad.json").exists()


GRID = ["k_tau=0.25:1:3", "k_sv=0:20:2"]


def whole_sweep(cli, out: Path) -> bytes:
    run(cli, "sweep", "--experiment", "circle", "--vary", GRID[0], "--vary", GRID[1],
        "--subjects", "2", "--trials", "2", "--out", str(out), "-q")
    return (out / "sweep.csv").read_bytes()


def test_a_sweep_through_a_process_pool_equals_the_clis_bit_for_bit(cli, tmp_path):
    expected = whole_sweep(cli, tmp_path / "cli")
    with ProcessPoolExecutor(max_workers=2) as pool:
        df = vguide.sweep("circle", GRID, out=tmp_path / "py", subjects=2, trials=2,
                          shards=3, executor=pool)
    assert (tmp_path / "py" / "sweep.csv").read_bytes() == expected
    assert len(df) == 6


def test_a_sweep_on_a_local_dask_cluster_equals_the_clis_bit_for_bit(cli, tmp_path):
    from dask import distributed  # installed by .ci/run with the package
    expected = whole_sweep(cli, tmp_path / "cli")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        vguide.sweep("circle", GRID, out=tmp_path / "dask", subjects=2, trials=2,
                     shards=4, executor=client)
    assert (tmp_path / "dask" / "sweep.csv").read_bytes() == expected


def test_a_sweep_on_a_local_ray_cluster_equals_the_clis_bit_for_bit(cli, tmp_path):
    import ray  # installed by .ci/run with the package
    from vguide.executors import RayExecutor
    expected = whole_sweep(cli, tmp_path / "cli")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        df = vguide.sweep("circle", GRID, out=tmp_path / "ray", subjects=2, trials=2,
                          shards=4, executor=RayExecutor())
    finally:
        ray.shutdown()
    assert (tmp_path / "ray" / "sweep.csv").read_bytes() == expected
    assert len(df) == 6
    # Each shard ran as its own task: every shard folder holds its manifest.
    assert sorted(p.name for p in (tmp_path / "ray").glob("shard-*/shard.toml")) == ["shard.toml"] * 4


def test_the_ray_executor_says_when_ray_is_not_started():
    import ray
    from vguide.executors import RayExecutor
    assert not ray.is_initialized()
    with pytest.raises(RuntimeError, match="ray.init"):
        RayExecutor()
