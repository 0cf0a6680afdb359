"""`nanoservo.track` against `nanoservo track --json`, and its arrays."""

import numpy as np
import pytest

import nanoservo

CASES = [
    ("fotsmc", 50.0, {}),
    ("pid", 25.0, {}),
    ("lsmc", 100.0, {"sensing": "ideal"}),
    ("notch-pid", 50.0, {"mode1_shift_pct": 10.0, "seed": 7}),
    ("irc", 10.0, {"reference": "sine", "amplitude_um": 1.5}),
    ("ppfi", 25.0, {"learn": "ilc", "iterations": 4}),
]

FLAGS = {
    "sensing": "--sensing",
    "mode1_shift_pct": "--mode1-shift",
    "seed": "--seed",
    "reference": "--reference",
    "amplitude_um": "--amplitude",
    "learn": "--learn",
    "iterations": "--iterations",
}


def flags(kw):
    out = []
    for k, v in kw.items():
        out += [FLAGS[k], v]
    return out


def close(a, b, tol=1e-12):
    """Documents equal, numbers to `tol` relative."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), (a, b)
        for k in a:
            close(a[k], b[k], tol)
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b)
        for x, y in zip(a, b):
            close(x, y, tol)
    elif isinstance(a, float) or isinstance(b, float):
        assert abs(a - b) <= tol * max(abs(a), abs(b)), (a, b)
    else:
        assert a == b


@pytest.mark.parametrize("controller,freq,kw", CASES)
def test_track_equals_cli_json(cli, controller, freq, kw):
    doc = cli("track", "--controller", controller, "--freq", freq, "--json", *flags(kw))
    r = nanoservo.track(controller, freq, **kw)
    close(r.report, doc)
    assert abs(r.max_pct - doc["max_pct"]) <= 1e-12 * doc["max_pct"]
    assert abs(r.rms_pct - doc["rms_pct"]) <= 1e-12 * doc["rms_pct"]
    assert r.order == doc["order"]
    assert r.faults == doc["faults"]
    if "learn" in kw:
        assert r.learning["iterations"] == kw["iterations"]


def test_time_series_match_the_cli_csv(cli, tmp_path):
    cli("track", "--controller", "fotsmc", "--freq", 50, "--csv", tmp_path / "run.csv")
    csv = np.loadtxt(tmp_path / "run.csv", delimiter=",", skiprows=1)
    r = nanoservo.track("fotsmc", 50.0)
    arrays = [r.t, r.y_ref, r.y, r.e, r.u]
    for a in arrays:
        assert a.dtype == np.float64 and a.ndim == 1 and a.shape == (csv.shape[0],)
        assert a.flags.c_contiguous
    # the CSV prints 9 to 11 significant digits
    for col, a in enumerate(arrays):
        np.testing.assert_allclose(a, csv[:, col], rtol=1e-8, atol=1e-18)
    # eq. (16): e = y - y_ref, and the series is uniform at the loop rate
    assert np.array_equal(r.e, r.y - r.y_ref)
    np.testing.assert_allclose(np.diff(r.t), 1.0 / 20e3, rtol=1e-9)


def test_stage_and_params_from_files(cli):
    root = __import__("conftest").ROOT
    stage = root / "crates/nanoservo/data/reference_stage.toml"
    params = root / "crates/nanoservo/data/default_parameters.toml"
    doc = cli("track", "--controller", "pid", "--freq", 50, "--stage", stage, "--params", params, "--json")
    r = nanoservo.track("pid", 50.0, stage=nanoservo.Stage.from_file(stage), params=params)
    close(r.report, doc)
    assert nanoservo.Stage.from_file(stage).name == str(stage)


@pytest.mark.parametrize(
    "kw,needle",
    [
        ({"controller": "nope", "freq_hz": 50.0}, "invalid controller `nope`: expected one of pid"),
        ({"controller": "pid", "freq_hz": -1.0}, "invalid freq_hz -1 (reference frequency)"),
        ({"controller": "pid", "freq_hz": float("nan")}, "invalid freq_hz NaN"),
        ({"controller": "pid", "freq_hz": 50.0, "amplitude_um": 0.0}, "invalid amplitude_um 0"),
        ({"controller": "pid", "freq_hz": 50.0, "sensing": "psychic"}, "invalid sensing `psychic`"),
        ({"controller": "pid", "freq_hz": 50.0, "iterations": 3}, "need learn="),
        ({"controller": "pid", "freq_hz": 50.0, "mode1_shift_pct": -150.0}, "invalid mode1_shift_pct"),
    ],
)
def test_bad_input_raises_with_the_library_message(kw, needle):
    with pytest.raises(nanoservo.NanoservoError) as e:
        nanoservo.track(**kw)
    assert needle in str(e.value)
    assert isinstance(e.value, ValueError)


def test_bad_files_name_the_file(tmp_path):
    with pytest.raises(nanoservo.NanoservoError, match="missing.toml"):
        nanoservo.Stage.from_file(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[timing]\nsample_rate_hz = 'fast'\n")
    with pytest.raises(nanoservo.NanoservoError, match="bad.toml"):
        nanoservo.track("pid", 50.0, stage=bad)
    with pytest.raises(nanoservo.NanoservoError, match="bad.toml"):
        nanoservo.Params.from_file(bad)


def test_design_from_identified_models_and_own_stage_equals_cli(cli, records, tmp_path):
    # `--design-model`/`--hysteresis` (the twin of the identified models as the design stage)
    # and `--stage` of a stage that is not the reference (the paper's parameters scaled)
    load = lambda p: np.loadtxt(p, delimiter=",", skiprows=1).T
    m = nanoservo.identify(*load(records / "chirp.csv"), 8, 6, origin=str(records / "chirp.csv"))
    h = nanoservo.identify_hysteresis(*load(records / "hyst.csv"), origin=str(records / "hyst.csv"))
    mp, hp, sp = tmp_path / "m.toml", tmp_path / "h.toml", tmp_path / "twin.toml"
    m.save(mp)
    h.save(hp)
    cli("stage", "build", "--model", mp, "--hysteresis", hp, "--out", sp)
    doc = cli("track", "--controller", "pid", "--freq", 50, "--design-model", mp,
              "--hysteresis", hp, "--json")
    r = nanoservo.track("pid", 50.0, design_model=mp, hysteresis=hp)
    close(r.report, doc)
    assert doc["design_from"].startswith(f"{mp} and {hp}")
    doc = cli("track", "--controller", "fotsmc", "--freq", 50, "--stage", sp, "--json")
    r = nanoservo.track("fotsmc", 50.0, stage=sp)
    close(r.report, doc)
    assert doc["start"]["scaled_from_reference"] and doc["stage"] == str(sp)


def test_the_docstrings_name_every_controller_of_the_program(cli):
    """The controller list is the program's (`nanoservo controllers`): a controller added to
    the registry but not to the docstrings fails here."""
    names = cli("controllers").split()
    assert "fotsmc" in names and len(names) >= 6
    assert nanoservo.controllers() == names
    for fn in (nanoservo.track,):
        missing = [n for n in names if n not in fn.__doc__]
        assert not missing, f"{fn.__name__}'s docstring misses {missing}"
