"""prc.solve_many: the same sweep serially, on a process pool and on a Dask LocalCluster; failures as rows;
an output a re-run resumes from; bad input refused (issue 20)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import pyomo_robocop as prc
from pyomo_robocop.testing.sweeps import faulty_case, pendulum_from

CASES = [{"theta0": a, "omega0": w} for a in (-0.4, 0.0, 0.4) for w in (-0.5, 0.5)]
FAULTS = [
    {"kind": "ok", "theta0": 0.0},
    {"kind": "raise", "theta0": 0.1},
    {"kind": "infeasible", "theta0": 0.2},
    {"kind": "slow", "theta0": 0.3},
    {"kind": "kill", "theta0": 0.4},
    {"kind": "ok", "theta0": 0.5},
    {"kind": "ok", "theta0": 0.6},
]
EXPECTED = ["optimal", "error", "infeasible", "time_limit", prc.batch.WORKER_DIED, "optimal", "optimal"]


@pytest.fixture(scope="module")
def serial(ipopt):
    return prc.solve_many(pendulum_from, CASES)


@pytest.fixture(scope="module")
def cluster():
    dask = pytest.importorskip("dask")
    distributed = pytest.importorskip("distributed")
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):  # one death marks a task lost
        with (
            distributed.LocalCluster(
                n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
            ) as cluster,
            distributed.Client(cluster) as client,
        ):
            yield client


def test_serial_sweep_table(serial):
    assert list(serial.columns[:2]) == ["theta0", "omega0"] and len(serial) == len(CASES)
    assert (serial.status == "optimal").all()
    assert serial[["theta0", "omega0"]].to_dict("records") == CASES  # the order of the cases
    # each row is that case's own solve: its Result starts where the case says, in the problem's names
    for row in serial.itertuples():
        assert row.result.states[["theta", "omega"]].iloc[0].tolist() == pytest.approx([row.theta0, row.omega0])
        assert row.objective == row.result.objective
    assert serial.objective.nunique() == len(CASES)


def test_process_pool_gives_the_serial_answers(serial):
    pool = prc.solve_many(pendulum_from, CASES, executor="processes", workers=2)
    assert pool.status.tolist() == serial.status.tolist()
    assert np.allclose(pool.objective, serial.objective, rtol=1e-9, atol=0)
    assert pool.worker.nunique() == 2  # both processes worked


def test_dask_cluster_gives_the_serial_answers(serial, cluster):
    on_dask = prc.solve_many(pendulum_from, pd.DataFrame(CASES), client=cluster)
    assert on_dask.status.tolist() == serial.status.tolist()
    assert np.allclose(on_dask.objective, serial.objective, rtol=1e-9, atol=0)
    assert on_dask.worker.str.startswith("tcp://").all()


def _check_faults(table: pd.DataFrame) -> None:
    assert table.status.tolist() == EXPECTED, table[["kind", "status", "message"]].to_string()
    assert "ValueError: no problem for theta0 = 0.1" in table.message[1]
    assert "time_limit" in table.message[3] or "time" in table.message[3].lower()
    assert table.seconds[3] < 30
    assert table.result[4] is None and table.result[0].status == "optimal"


def test_failures_are_rows_on_a_process_pool(ipopt):
    _check_faults(prc.solve_many(faulty_case, FAULTS, executor="processes", workers=2, time_limit=0.5))


def test_failures_are_rows_on_dask(cluster):
    _check_faults(prc.solve_many(faulty_case, FAULTS, client=cluster, time_limit=0.5))


def test_failures_are_rows_serially(ipopt):
    table = prc.solve_many(faulty_case, [c for c in FAULTS if c["kind"] != "kill"], time_limit=0.5)
    assert table.status.tolist() == [s for s in EXPECTED if s != prc.batch.WORKER_DIED]


@pytest.mark.parametrize("name", ["sweep.csv", "sweep.parquet"])
def test_output_grows_and_a_rerun_skips_finished_cases(ipopt, tmp_path, name):
    calls = []

    def counted(**case):
        calls.append(case)
        return pendulum_from(**case, T=20)

    first = prc.solve_many(counted, CASES[:3], output=tmp_path / name, save_results=True)
    assert len(calls) == 3
    on_disk = pd.read_csv(tmp_path / name) if name.endswith(".csv") else pd.read_parquet(tmp_path / name)
    assert sorted(on_disk.key) == sorted(first.key) and "result" not in on_disk
    again = prc.solve_many(counted, CASES, output=tmp_path / name, save_results=True)
    assert len(calls) == 6  # only the three new cases were solved
    assert again.objective[:3].tolist() == pytest.approx(first.objective.tolist(), rel=1e-12)
    assert again.result[0].objective == pytest.approx(first.objective[0], rel=1e-12)  # reloaded from disk
    assert (again.status == "optimal").all()


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"cases": []}, "cases is empty"),
        ({"cases": [1, 2]}, "is not a dict"),
        ({"cases": [{"theta0": 0.0}, {"theta0": 0.0}]}, "repeats cases"),
        ({"cases": CASES, "time_limit": -1}, "time_limit"),
        ({"cases": CASES, "executor": "threads"}, "executor"),
        ({"cases": CASES, "executor": "processes", "client": object()}, "not both"),
        ({"cases": CASES, "workers": 0, "executor": "processes"}, "workers"),
    ],
)
def test_bad_input_is_refused(kwargs, match):
    with pytest.raises(prc.SweepError, match=match):
        prc.solve_many(pendulum_from, **kwargs)


def test_a_lambda_cannot_go_to_a_process_pool():
    with pytest.raises(prc.SweepError, match="does not pickle"):
        prc.solve_many(lambda theta0, omega0: pendulum_from(theta0, omega0, T=20), CASES, executor="processes")


def test_a_builder_returning_something_else_is_a_row(ipopt):
    table = prc.solve_many(lambda **c: "not a problem", [{"a": 1}])
    assert table.status[0] == "error" and "must return a problem class" in table.message[0]


def test_sweep_example_end_to_end(ipopt, example_script, tmp_path, capsys):
    sweep = example_script("pendulum_sweep")
    table = sweep.main(["--grid", "3", "--serial", "--output", str(tmp_path / "sweep.parquet")])
    assert len(table) == 9 and (table.status == "optimal").all()
    assert (tmp_path / "sweep.png").stat().st_size > 0
    assert len(pd.read_parquet(tmp_path / "sweep.parquet")) == 9
    assert "9 cases in" in capsys.readouterr().out


def test_warm_start_chains_neighbours(ipopt, serial):
    """Ordered by similarity and seeded from the neighbour: same optima, fewer Ipopt iterations in total."""
    warm = prc.solve_many(pendulum_from, CASES, warm_start=True)
    assert (warm.status == "optimal").all()
    assert np.allclose(warm.objective, serial.objective, rtol=1e-6, atol=0)
    assert warm.seeded.sum() == len(CASES) - 1  # every case but the chain's first
    assert warm.iterations.sum() < serial.iterations.sum()
    pooled = prc.solve_many(pendulum_from, CASES, warm_start=True, executor="processes", workers=2)
    assert np.allclose(pooled.objective, serial.objective, rtol=1e-6, atol=0)
    assert pooled.seeded.sum() == len(CASES) - 4  # 2·workers = 4 chains (for balance), each seeded after its first


def test_an_ocp_case_keeps_what_its_own_transcription_adds(ipopt):
    """A free final time (and init= profiles) come from OCP.transcribe, as OCP.solve has them."""
    from pyomo_robocop.testing.ocps import double_integrator

    table = prc.solve_many(lambda T: double_integrator(T=T), [{"T": 20}])
    direct = double_integrator(T=20).solve()
    assert table.status[0] == direct.status == "optimal"
    assert table.objective[0] == pytest.approx(direct.objective, rel=1e-9)
    assert table.result[0].parameters["tf"] == pytest.approx(direct.parameters["tf"], rel=1e-9)
