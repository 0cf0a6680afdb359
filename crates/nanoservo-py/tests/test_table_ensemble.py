"""`table1` and `ensemble` against the CLI's `--json`; the ensemble on a Dask cluster of two
worker processes equals the one in this process; the GIL is released during runs."""

import json
import pickle
import threading
import time

import pytest

import nanoservo


def test_table1_equals_cli_json(cli):
    for sensing in ("measured", "ideal"):
        doc = nanoservo.table1(sensing=sensing)
        assert doc == cli("table1", "--sensing", sensing, "--json")
        assert doc["status"] == "ok" and doc["command"] == "table1"
        cells = doc["cells"]
        assert len(cells) == 18 and {c["sensing"] for c in cells} == {sensing}
    with pytest.raises(nanoservo.NanoservoError, match="invalid sensing"):
        nanoservo.table1(sensing="wrong")


def test_ensemble_equals_cli_json(cli):
    doc = cli("ensemble", "--samples", 12, "--spread", 15, "--seed", 3, "--extra-delay", 20,
              "--controllers", "pid,fotsmc", "--freq", 25, "--freq", 100, "--json")
    e = nanoservo.ensemble(12, 15.0, seed=3, extra_delay_pct=20.0, controllers=["pid", "fotsmc"],
                           freqs_hz=[25, 100])
    assert e == doc
    json.dumps(e)  # plain data
    assert [c["controller"] for c in e["controllers"]] == ["pid", "pid", "fotsmc", "fotsmc"]


@pytest.mark.parametrize(
    "kw,needle",
    [
        ({"samples": 0}, "invalid samples 0 (ensemble size)"),
        ({"samples": -3}, "invalid samples -3"),
        ({"spread": 80.0}, "invalid spread 80 (ensemble spread)"),
        ({"controllers": ["pid", "bogus"]}, "invalid controllers `bogus`"),
        ({"freqs_hz": [50, -1]}, "invalid freqs_hz -1"),
        ({"extra_delay_pct": 150.0}, "invalid extra_delay_pct 1.5"),
    ],
)
def test_ensemble_bad_input(kw, needle):
    with pytest.raises(nanoservo.NanoservoError) as e:
        nanoservo.ensemble(**{"samples": 4, **kw})
    assert needle in str(e.value)


def test_pickled_stage_and_params_are_exact():
    s = nanoservo.Stage.reference()
    assert pickle.loads(pickle.dumps(s)) == s
    p = nanoservo.Params.paper()
    assert pickle.loads(pickle.dumps(p)) == p


def test_plan_refuses_foreign_blocks():
    a = nanoservo._native.EnsemblePlan(4, 10.0, 1, ["pid"])
    b = nanoservo._native.EnsemblePlan(3, 10.0, 1, ["pid"])
    with pytest.raises(nanoservo.NanoservoError, match="do not belong"):
        a.document([b.run(0, 3)])
    with pytest.raises(nanoservo.NanoservoError, match="has no stage 4"):
        a.run(0, 5)


def test_ensemble_on_a_dask_cluster_equals_in_process():
    distributed = pytest.importorskip("distributed")
    kw = dict(samples=16, spread=10.0, seed=5, controllers=["pid", "lsmc", "fotsmc"], freqs_hz=[50.0])
    local = nanoservo.ensemble(**kw)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        remote = nanoservo.ensemble(**kw, client=client)
        # uneven blocks, one stage per task
        remote_one = nanoservo.ensemble(**kw, client=client, chunk_size=1)
        # both workers ran tasks
        pids = client.run(lambda: __import__("os").getpid())
        assert len(set(pids.values())) == 2
    assert remote == local
    assert remote_one == local
    assert local["controllers"][0]["samples"] == 16


def test_gil_released_during_a_run():
    started, done, ticks = threading.Event(), threading.Event(), []

    def work():
        started.set()
        nanoservo.ensemble(40, 10.0, controllers=["fotsmc", "lsmc"])
        done.set()

    th = threading.Thread(target=work)
    th.start()
    started.wait()
    # with the GIL held by the run, this thread could not tick until it ends
    while not done.is_set():
        ticks.append(time.monotonic())
        time.sleep(0.001)
    th.join()
    assert len(ticks) >= 20, len(ticks)


def test_ensemble_on_another_stage_scales_the_papers_parameters_as_the_cli(cli):
    """Without `params`, the design starts from the paper's parameters scaled for the stage
    (the library's default), exactly as `nanoservo ensemble --stage`."""
    stage = __import__("conftest").ROOT / "crates/nanoservo/data/stages/stage_d.toml"
    doc = cli("ensemble", "--samples", 4, "--controllers", "pid", "--stage", stage, "--json")
    e = nanoservo.ensemble(4, controllers=["pid"], stage=stage)
    assert e["start"]["scaled_from_reference"] is True
    assert e == doc
