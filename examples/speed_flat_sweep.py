"""A speed x flat-length sweep from Python (the engine of `vtrack sweep`) and the peak-force
surface as a table and a contour plot.

    python examples/speed_flat_sweep.py     # writes sweep_force_surface.png
"""
import os
from pathlib import Path

import vtrack

quick = os.environ.get("VTRACK_EXAMPLE_QUICK") == "1"
out = Path(os.environ.get("VTRACK_EXAMPLE_OUT", "."))
definition = {
    "preset": "zygiene2015",
    "set": ["simulation.time_step=2e-5" if quick else "simulation.time_step=1e-5", "contact.points=401"],
    "mode": "impact",
    "axis": [
        {"key": "vehicle.speed_kmh", "values": [40, 120] if quick else [20, 40, 60, 80, 100, 120]},
        {"key": "flat.length_mm", "values": [40, 100] if quick else [20, 40, 60, 80, 100, 120]},
    ],
}
cases = vtrack.sweep(definition, out=out / "sweep")
surface = cases.pivot_table(index="vehicle.speed_kmh", columns="flat.length_mm",
                            values="peak_contact_force_n") / 1e3
print("peak contact force, kN:")
print(surface.round(1))

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib is not installed: no plot")
else:
    fig, ax = plt.subplots(figsize=(7, 5))
    c = ax.contourf(surface.columns, surface.index, surface.values, levels=12)
    fig.colorbar(c, label="peak contact force, kN")
    ax.set_xlabel("flat length, mm")
    ax.set_ylabel("speed, km/h")
    fig.savefig(out / "sweep_force_surface.png", dpi=100)
    print("wrote", out / "sweep_force_surface.png")
