"""The reference case of the dissertation (zygiene2015) from Python: the run, its summary and
a plot of the contact force with the contact losses.

    python examples/reference_run.py        # writes reference_contact_force.png
"""
import os
from pathlib import Path

import vtrack

quick = os.environ.get("VTRACK_EXAMPLE_QUICK") == "1"
out = Path(os.environ.get("VTRACK_EXAMPLE_OUT", "."))
# Δt = 1e-5 s is within 1 % of the reference 1e-6 s (README) and ten times faster.
run = vtrack.run("zygiene2015", set={"simulation.time_step": 1e-5,
                                     "simulation.duration": 0.12 if quick else 0.56})
s = run.summary
print(f"peak contact force {s['peak_contact_force_n'] / 1e3:.1f} kN at {s['peak_contact_force_time_s']:.4f} s, "
      f"dynamic factor {s['dynamic_factor']:.2f}, {s['contact_loss_count']} contact losses")
print(run.impacts[["time_s", "peak_contact_force_n", "nearest_sleeper", "bay_fraction"]])

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib is not installed: no plot")
else:
    ts = run.timeseries
    fig, ax = plt.subplots(figsize=(9, 4))
    ax.plot(ts["time_s"], ts["contact_force_n"] / 1e3, lw=0.8)
    for _, loss in run.losses.iterrows():
        ax.axvspan(loss["start_s"], loss["end_s"], color="red", alpha=0.2)
    ax.set_xlabel("time, s")
    ax.set_ylabel("contact force, kN")
    ax.set_title("Reference case: contact force, contact losses shaded")
    fig.savefig(out / "reference_contact_force.png", dpi=100)
    print("wrote", out / "reference_contact_force.png")
