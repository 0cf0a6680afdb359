"""`nanoservo.identify` / `identify_hysteresis` against the CLI, the model's responses against
an independent evaluation and python-control, and bad records."""

import sys

import numpy as np
import pytest

import nanoservo


def load(path):
    d = np.loadtxt(path, delimiter=",", skiprows=1)
    return d[:, 0], d[:, 1], d[:, 2]


@pytest.fixture(scope="module")
def chirp(records):
    return records / "chirp.csv"


@pytest.fixture(scope="module")
def model(chirp):
    t, u, y = load(chirp)
    return nanoservo.identify(t, u, y, 8, 6, origin=str(chirp))


def same_but_the_file(report, doc):
    """The document of arrays is the CLI's of their file, but for how the file was read."""
    assert report["record_format"] is None and doc["record_format"]["delimiter"] == "comma"
    strip = lambda d: {k: v for k, v in d.items() if k != "record_format"}
    assert strip(report) == strip(doc)


def test_identify_equals_cli_json(cli, chirp, model):
    doc = cli("identify", "--data", chirp, "--poles", 8, "--zeros", 6, "--json")
    same_but_the_file(model.report, doc)
    assert model.gain == doc["gain"]
    assert model.delay_samples == doc["delay_samples"] == 1
    assert model.warnings == doc.get("warnings", [])
    np.testing.assert_array_equal(model.poles, [complex(*p) for p in doc["poles"]])
    np.testing.assert_array_equal(model.zeros, [complex(*z) for z in doc["zeros"]])
    assert model.poles.dtype == np.complex128 and model.poles.shape == (8,)
    assert model.zeros.shape == (6,)


def test_identify_options_equal_cli(cli, chirp):
    t, u, y = load(chirp)
    m = nanoservo.identify(t, u, y, 4, 2, fmin_hz=20.0, fmax_hz=1000.0, delay_samples="auto",
                           estimator="welch", origin=str(chirp))
    doc = cli("identify", "--data", chirp, "--poles", 4, "--zeros", 2, "--fmin", 20, "--fmax", 1000,
              "--delay-samples", "auto", "--estimator", "welch", "--json")
    same_but_the_file(m.report, doc)


def test_automatic_structure_equals_cli(cli, chirp):
    # orders and delay found from the data, the CLI's defaults; None and "auto" alike
    t, u, y = load(chirp)
    doc = cli("identify", "--data", chirp, "--json")
    m = nanoservo.identify(t, u, y, origin=str(chirp))
    same_but_the_file(m.report, doc)
    assert len(doc["structures_tried"]) > 1
    assert nanoservo.identify(t, u, y, "auto", None, origin=str(chirp)).report == m.report


def test_model_file_equals_cli_out(cli, chirp, model, tmp_path):
    cli("identify", "--data", chirp, "--poles", 8, "--zeros", 6, "--out", tmp_path / "m.toml")
    assert model.to_toml() == (tmp_path / "m.toml").read_text()
    model.save(tmp_path / "again.toml")
    assert (tmp_path / "again.toml").read_text() == model.to_toml()


def test_frequency_response_is_the_zpk_with_its_delay(model):
    f = np.linspace(1.0, 5000.0, 400)
    s = 2j * np.pi * f
    g = model.gain * np.prod(s[:, None] - model.zeros, axis=1) / np.prod(s[:, None] - model.poles, axis=1)
    g *= np.exp(-s * model.delay_samples / model.sample_rate_hz)
    r = model.frequency_response(f)
    assert r.dtype == np.complex128 and r.shape == f.shape
    np.testing.assert_allclose(r, g, rtol=1e-12)
    # shape kept
    assert model.frequency_response(f.reshape(20, 20)).shape == (20, 20)


def test_sampled_response_approaches_the_hold_approximation(model):
    # e^{-jwTd} Z(w) G(jw) (the fit's model of the record) is the exact sampled model up to
    # aliasing, small far below Nyquist
    f = np.array([10.0, 50.0, 200.0])
    w = 2 * np.pi * f / model.sample_rate_hz
    hold = (1 - np.exp(-1j * w)) / (1j * w)
    approx = model.frequency_response(f) * hold
    np.testing.assert_allclose(model.frequency_response(f, sampled=True), approx, rtol=1e-4)


def test_to_control_matches_frequency_response(model):
    control = pytest.importorskip("control")
    f = np.linspace(10.0, 1500.0, 150)
    w = 2 * np.pi * f
    g = model.to_control()
    assert isinstance(g, control.TransferFunction) and g.dt == 0
    np.testing.assert_allclose(g(1j * w), model.frequency_response(f), rtol=1e-6)
    gd = model.to_control(delay="sampled")
    assert isinstance(gd, control.TransferFunction) and gd.dt == 1 / model.sample_rate_hz
    z = np.exp(1j * w / model.sample_rate_hz)
    np.testing.assert_allclose(gd(z), model.frequency_response(f, sampled=True), rtol=1e-6)
    with pytest.raises(nanoservo.NanoservoError, match="pade"):
        model.to_control(delay="thiran")


def test_to_control_without_python_control(model, monkeypatch):
    monkeypatch.setitem(sys.modules, "control", None)
    with pytest.raises(ImportError, match="pip install control"):
        model.to_control()


def test_identify_hysteresis_equals_cli_json(cli, records):
    path = records / "hyst.csv"
    doc = cli("identify-hysteresis", "--data", path, "--json")
    h = nanoservo.identify_hysteresis(*load(path), origin=str(path))
    same_but_the_file(h.report, doc)
    assert h.d == doc["d"] and h.alpha1 == doc["alpha1"]
    t, u, y = load(path)
    sim = h.simulate(u)
    assert sim.dtype == np.float64 and sim.shape == u.shape
    # the element's own output: its RMS error against the record is the report's (in % of range)
    rms = 100 * np.sqrt(np.mean((sim - y) ** 2)) / doc["output_range_v"]
    assert abs(rms - doc["rms_error_pct"]) < 0.05 * doc["rms_error_pct"] + 1e-3


def test_experiment_record_equals_cli(cli, tmp_path):
    cli("experiment", "chirp", "--out", tmp_path / "c.csv", "--duration", 1)
    r = nanoservo.experiment("chirp", duration_s=1.0)
    t, u, y = load(tmp_path / "c.csv")
    assert r.t.shape == t.shape and r.u.dtype == np.float64
    np.testing.assert_allclose(r.u, u, atol=1e-9)
    np.testing.assert_allclose(r.y, y, atol=1e-7)
    np.testing.assert_allclose(r.t, t, rtol=1e-12, atol=1e-12)


T = np.arange(1000) / 20e3
U = np.sin(2 * np.pi * 100 * T)


@pytest.mark.parametrize(
    "t,u,y,needle",
    [
        (T, U, U[:-1], "arrays of different lengths: t has 1000, u 1000, y 999"),
        (T, U, np.where(T > 0.01, np.nan, U), "y[201] = NaN is not finite"),
        (np.r_[T[:500], T[499:999]], U, U, "t[500]: time"),
        (T ** 1.5, U, U, "sampling is not uniform"),
        (T[:1], U[:1], U[:1], "a record needs at least two"),
        (np.vstack([T, T]), U, U, "one-dimensional"),
    ],
)
def test_bad_records_raise(t, u, y, needle):
    with pytest.raises(nanoservo.NanoservoError) as e:
        nanoservo.identify(t, u, y, 2, 0)
    assert needle in str(e.value)


@pytest.mark.parametrize(
    "kw,needle",
    [
        ({"poles": 2, "zeros": 2}, "invalid zeros 2 (number of zeros): must be fewer than the poles"),
        ({"poles": -1, "zeros": 0}, "invalid poles -1"),
        ({"poles": 4, "zeros": 2, "fmax_hz": 20e3}, "invalid fmax_hz 20000 (upper band edge)"),
        ({"poles": 4, "zeros": 2, "delay_samples": "soon"}, "invalid delay_samples 'soon'"),
        ({"poles": 4, "zeros": 2, "estimator": "magic"}, "invalid estimator `magic`"),
    ],
)
def test_bad_settings_raise(kw, needle):
    with pytest.raises(nanoservo.NanoservoError) as e:
        nanoservo.identify(T, U, U, **kw)
    assert needle in str(e.value)


def test_stage_build_equals_cli(cli, model, records, tmp_path):
    # Stage.build is `nanoservo stage build` (the library's twin builder): the same stage file
    h = nanoservo.identify_hysteresis(*load(records / "hyst.csv"), origin=str(records / "hyst.csv"))
    model.save(tmp_path / "m.toml")
    h.save(tmp_path / "h.toml")
    out = tmp_path / "twin.toml"
    cli("stage", "build", "--model", tmp_path / "m.toml", "--hysteresis", tmp_path / "h.toml",
        "--amp-gain", 20, "--out", out)
    from_files = nanoservo.Stage.build(tmp_path / "m.toml", tmp_path / "h.toml", amp_gain_v_per_v=20.0)
    assert from_files.to_toml() == nanoservo.Stage.from_file(out).to_toml()
    twin = nanoservo.Stage.build(model, h, amp_gain_v_per_v=20.0)
    assert twin.sample_rate_hz == model.sample_rate_hz
    assert "twin" in twin.name
    with pytest.raises(nanoservo.NanoservoError, match="invalid amp_gain_v_per_v -1"):
        nanoservo.Stage.build(model, h, amp_gain_v_per_v=-1.0)
    with pytest.raises(TypeError, match="design_model"):
        nanoservo.Stage.build(3.0, h)
