"""nanoservo in a notebook, as a plain script: identify the stage from a chirp record, design
the paper's controller from the identified model, track, compare, plot.

    pip install ./crates/nanoservo-py        # from the repository's root
    python examples/python/quickstart.py     # matplotlib and python-control used if present

Each step is one call; run them cell by cell in a notebook.
"""

import numpy as np

import nanoservo

# 1. A chirp record of the virtual stage (what a lab's DAQ records: t, u at the amplifier
#    input, y from the sensor). A record of your own: t, u, y = np.loadtxt(...).T
record = nanoservo.experiment("chirp", duration_s=12.0, seed=1)
print(record)

# 2. Identify on 10-1500 Hz: the orders and the delay found from the data (the simplest
#    structure that fits, as `nanoservo identify` does by default; poles=10, zeros=4 asks for
#    the paper's 10th-order model); then the Bouc-Wen element from slow cycles
model = nanoservo.identify(record.t, record.u, record.y)
print(model)
print(f"  fit: median {100 * model.report['median_rel_error']:.3f} %, "
      f"max {100 * model.report['max_rel_error']:.3f} % relative error")
for w in model.warnings:
    print("  warning:", w)
f = np.array([10.0, 100.0, 500.0, 1000.0])
print("  |G| at", f, "Hz:", np.round(np.abs(model.frequency_response(f)), 4))
try:
    g = model.to_control()  # python-control TransferFunction, delay as a Pade
    print("  python-control: order", len(g.poles()), "DC gain", float(np.real(g.dcgain())))
except ImportError as e:
    print(" ", e)

cycles = nanoservo.experiment("hysteresis", seed=1)
element = nanoservo.identify_hysteresis(*cycles)
print(element)

# 3. Design the paper's controller (FOTSMC) from the identified models and track the paper's
#    triangle at 50 Hz on the stage (the truth simulated); the PID beside it
designed = nanoservo.track("fotsmc", 50.0, design_model=model, hysteresis=element)
pid = nanoservo.track("pid", 50.0)
for name, r in [("fotsmc (identified model)", designed), ("pid", pid)]:
    print(f"{name:28s} MAX {r.max_pct:.3f} %   RMS {r.rms_pct:.3f} %   order {r.order}")

# 4. Plot the tracking error (matplotlib if present)
try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib not installed: no plot")
else:
    fig, ax = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    ax[0].plot(designed.t * 1e3, designed.y_ref * 1e6, "k--", label="reference")
    ax[0].plot(designed.t * 1e3, designed.y * 1e6, label="fotsmc")
    ax[0].set_ylabel("position (um)")
    ax[0].legend()
    for name, r in [("fotsmc", designed), ("pid", pid)]:
        ax[1].plot(r.t * 1e3, r.e * 1e9, label=name)
    ax[1].set_xlabel("time (ms)")
    ax[1].set_ylabel("error (nm)")
    ax[1].legend()
    fig.tight_layout()
    fig.savefig("quickstart.png", dpi=120)
    print("wrote quickstart.png")
