"""tiltsim.campaign: a Monte Carlo campaign fanned out over a two-worker Dask
``LocalCluster`` gives exactly (bit for bit) the table of the same campaign flown
serially in this process; the sampling is what the settings ask for (factors within
±spread, the failure fraction, failure times in their window); and a campaign with no
spread, no failure and no turbulence reproduces an ordinary ``tiltsim.run`` with the
sensor seed of its draw (the altitude deviation recomputed here from that run's signal).

Runs are kept short (2.5 s of the eVTOL rotor-failure scenario) to fit the test budget.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import tiltsim

RUNS = 50
DURATION_S = 2.5


def scenario(root: Path) -> Path:
    return root / "assets" / "scenarios" / "evtol_fbw_rotor_failure.toml"


@pytest.fixture(scope="module")
def serial_table(root: Path) -> np.ndarray:
    return tiltsim.campaign(
        scenario(root),
        runs=RUNS,
        seed=11,
        turbulence="light",
        duration_s=DURATION_S,
        serial=True,
        progress=False,
    )


def test_a_two_worker_local_cluster_matches_the_serial_run_exactly(
    root: Path, serial_table: np.ndarray
) -> None:
    distributed = pytest.importorskip("dask.distributed")
    seen: list[tuple[int, int]] = []
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        table = tiltsim.campaign(
            scenario(root),
            runs=RUNS,
            seed=11,
            turbulence="light",
            duration_s=DURATION_S,
            client=client,
            chunk_size=4,
            progress=lambda done, total: seen.append((done, total)),
        )
    assert table.dtype == serial_table.dtype
    assert len(table) == RUNS
    # Bit for bit, NaNs included.
    assert table.tobytes() == serial_table.tobytes()
    assert seen[-1] == (RUNS, RUNS)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)


def test_the_sampling_is_what_the_settings_ask_for(serial_table: np.ndarray) -> None:
    t = serial_table
    assert list(t["run"]) == list(range(RUNS))
    factors = [n for n in t.dtype.names if n.startswith("factor:")]
    assert len(factors) == 8
    for n in factors:
        assert np.all((t[n] >= 0.9) & (t[n] <= 1.1)), n
        assert np.ptp(t[n]) > 0.05, f"{n} does not vary"
    failed = t["failed_rotor"] > 0
    # A quarter in expectation: 50 Bernoulli(0.25) draws fall in [4, 22] with
    # probability > 0.999.
    assert 4 <= failed.sum() <= 22
    assert np.all(t["failed_rotor"][failed] <= 8)
    # Middle half of the run, NaN where no rotor fails.
    w = t["failure_time_s"][failed]
    assert np.all((w >= 0.25 * DURATION_S) & (w <= 0.75 * DURATION_S))
    assert np.all(np.isnan(t["failure_time_s"][~failed]))
    assert len(set(t["sensor_seed"])) == RUNS and len(set(t["wind_seed"])) == RUNS
    # Every run completed: no crash, nothing non-finite.
    assert not t["crashed"].any() and not t["non_finite"].any()
    assert np.all(t["simulated_s"] == DURATION_S)
    assert np.all(np.isfinite(t["worst_altitude_deviation_m"]))


def test_a_campaign_without_variation_is_an_ordinary_run(root: Path) -> None:
    t = tiltsim.campaign(
        scenario(root),
        runs=1,
        seed=5,
        spread=0.0,
        rotor_failure_fraction=0.0,
        serial=True,
        progress=False,
    )
    assert np.all([t[n][0] == 1.0 for n in t.dtype.names if n.startswith("factor:")])
    r = tiltsim.run(scenario(root), seed=int(t["sensor_seed"][0]))
    h = r["altitude_m"]
    assert t["worst_altitude_deviation_m"][0] == np.max(np.abs(h - h[0]))
    assert bool(t["criteria_passed"][0]) == r.passed
    margins = [n for n in t.dtype.names if n.startswith("margin:")]
    assert [t[n][0] for n in margins] == [c["margin"] for c in r.criteria]


def test_bad_settings_are_refused_before_anything_flies(root: Path) -> None:
    with pytest.raises(tiltsim.ConfigError, match="parameter_spread"):
        tiltsim.campaign(scenario(root), runs=2, spread=0.9, serial=True)
    with pytest.raises(tiltsim.ConfigError, match="severity"):
        tiltsim.campaign(scenario(root), runs=2, turbulence="stormy", serial=True)
    with pytest.raises(ValueError, match="runs"):
        tiltsim.campaign(scenario(root), runs=0, serial=True)
