"""Monte Carlo robustness campaigns on a Dask cluster: :func:`campaign`.

A campaign flies one scenario ``runs`` times. Run ``k`` draws everything it varies from
the stream ``(seed, k)`` (the Rust ``sim_cli::campaign``): sensor and turbulence seeds,
a factor ``U(1 - spread, 1 + spread)`` on each aircraft parameter (mass, inertia tensor,
drag, lift slope, pitch damping, propeller thrust and torque, motor time constant) and, in a
fraction ``rotor_failure_fraction`` of the runs, a rotor failure at a random time. A run
is therefore the same wherever it is flown: on a Dask worker, in this process, or by
``tiltsim campaign`` on the command line, and the tables agree exactly.

Runs are shipped to the workers in chunks; each worker needs ``tiltsim`` installed, not
the scenario files (the spec carries their text).
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Callable, Sequence
from typing import Any, Union

import numpy as np

from . import _tiltsim

_PathArg = Union[str, "os.PathLike[str]"]


def _run_chunk(spec: str, runs: Sequence[int]) -> list[tuple[Any, ...]]:
    """Flies runs ``runs`` of campaign ``spec`` (executed on a worker)."""
    return _tiltsim.campaign_runs(spec, list(runs))


def _table(columns: Sequence[tuple[str, str]], rows: Sequence[tuple[Any, ...]]) -> np.ndarray:
    width = max([len(r[-1]) for r in rows] + [1])
    dtype = [(name, f"U{width}" if kind == "U" else kind) for name, kind in columns]
    return np.array([tuple(r) for r in rows], dtype=dtype)


def _stderr_progress(done: int, total: int) -> None:
    end = "\n" if done == total else ""
    print(f"\rcampaign: {done}/{total} runs", end=end, file=sys.stderr, flush=True)


def campaign(
    scenario: _PathArg,
    runs: int = 100,
    seed: int = 1,
    *,
    spread: float = 0.10,
    rotor_failure_fraction: float = 0.25,
    failure_window_s: tuple[float, float] | None = None,
    turbulence: str | None = None,
    duration_s: float | None = None,
    client: Any = None,
    address: str | None = None,
    n_workers: int | None = None,
    chunk_size: int | None = None,
    progress: bool | Callable[[int, int], None] = True,
    serial: bool = False,
) -> np.ndarray:
    """Flies a Monte Carlo campaign of the scenario file ``scenario``; returns its table.

    Sampling (as ``tiltsim campaign``): ``runs`` runs from campaign ``seed``; aircraft
    parameter factors uniform in ``[1 - spread, 1 + spread]``; a random rotor fails in a
    fraction ``rotor_failure_fraction`` of the runs, at a time uniform in
    ``failure_window_s`` (default: the middle half of the run); ``turbulence``
    (``"light"``, ``"moderate"``, ``"severe"``) is added when the scenario has none;
    ``duration_s`` shortens or lengthens every run.

    Where: on the Dask ``client`` given; else on a new ``Client(address)`` when an
    address is given; else on a new ``LocalCluster`` of ``n_workers`` single-threaded
    worker processes (default: the CPU count), closed at the end. ``serial=True`` flies
    the runs in this process instead (on all cores, no Dask). Work is sent in chunks of
    ``chunk_size`` runs (default: about four chunks per worker).

    ``progress`` True prints ``campaign: k/N runs`` to stderr as chunks finish; a
    callable is called as ``progress(done, total)``.

    Returns a numpy structured array, one row per run in run order, with the fields
    ``run``, ``sensor_seed``, ``wind_seed``, ``factor:<parameter>`` (one per parameter),
    ``failed_rotor`` (1-based model number, 0 for none), ``failure_time_s`` (NaN for
    none), ``diverged``, ``non_finite``, ``ground_contact``, ``crashed``,
    ``criteria_passed``, ``worst_altitude_deviation_m``, ``simulated_s``,
    ``margin:<criterion>`` (one per criterion) and ``divergence`` (text, empty for
    none). ``pandas.DataFrame(table)`` makes it a DataFrame.

    Raises ``ConfigError`` for a bad scenario or setting (before anything flies),
    ``ValueError`` for bad arguments, and ``ImportError`` when Dask is needed and
    ``dask.distributed`` cannot be imported.

    Example (from the repository root)::

        import tiltsim
        t = tiltsim.campaign("assets/scenarios/evtol_fbw_rotor_failure.toml", runs=20,
                             seed=7, turbulence="light", duration_s=3.0)
        t["crashed"].sum(), t["worst_altitude_deviation_m"].max()
    """
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise ValueError(f"runs must be a positive int, got {runs!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**64:
        raise ValueError(f"seed must be an int in [0, 2**64), got {seed!r}")
    settings = {
        "runs": runs,
        "seed": seed,
        "parameter_spread": float(spread),
        "rotor_failure_fraction": float(rotor_failure_fraction),
        "failure_window_s": None if failure_window_s is None else [float(x) for x in failure_window_s],
        "turbulence": turbulence,
        "duration_s": None if duration_s is None else float(duration_s),
    }
    spec, columns = _tiltsim.campaign_spec(os.fspath(scenario), json.dumps(settings))
    report: Callable[[int, int], None] | None
    if callable(progress):
        report = progress
    elif progress:
        report = _stderr_progress
    else:
        report = None

    if serial:
        rows = _tiltsim.campaign_all(spec)
        if report is not None:
            report(runs, runs)
        return _table(columns, rows)

    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            f"tiltsim.campaign needs dask.distributed ({e}); install it with "
            "`pip install 'dask[distributed]'`, or pass serial=True"
        ) from e

    own: list[Any] = []
    try:
        if client is None:
            if address is not None:
                client = Client(address)
            else:
                cluster = LocalCluster(
                    n_workers=n_workers or os.cpu_count() or 1,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                )
                own.append(cluster)
                client = Client(cluster)
            own.insert(0, client)
        workers = max(1, len(client.scheduler_info().get("workers", {})))
        size = chunk_size or max(1, -(-runs // (4 * workers)))
        if size < 1:
            raise ValueError(f"chunk_size must be positive, got {chunk_size!r}")
        chunks = [list(range(k, min(k + size, runs))) for k in range(0, runs, size)]
        spec_future = client.scatter(spec, broadcast=True)
        futures = client.map(_run_chunk, [spec_future] * len(chunks), chunks, pure=False)
        by_run: dict[int, tuple[Any, ...]] = {}
        for future in as_completed(futures):
            for row in future.result():
                by_run[int(row[0])] = row
            if report is not None:
                report(len(by_run), runs)
        rows = [by_run[k] for k in range(runs)]
    finally:
        for c in own:
            c.close()
    return _table(columns, rows)
