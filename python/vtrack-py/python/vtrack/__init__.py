"""vtrack: vertical impact of a damaged railway wheel on an uneven, discretely supported track.

The full model of the `vtrack` command line, from Python: the same configuration (a plain
dict of the TOML structure, overrides by dotted path), the same workflows and the same files
(every call goes to the Rust workflow the CLI uses). SI units everywhere; a name says the
unit where it is not SI (``speed_kmh``).

>>> import vtrack
>>> run = vtrack.run("zygiene2015", set={"simulation.time_step": 1e-5})
>>> run.summary["peak_contact_force_n"]              # N
>>> run.timeseries.plot(x="time_s", y="contact_force_n")
"""

from ._errors import ConfigError, DivergedError, VtrackError
from ._api import (Run, config, kam, presets, run, size_flats, sweep, sweep_presets,
                   validate, __version__)

__all__ = [
    "ConfigError",
    "DivergedError",
    "VtrackError",
    "Run",
    "config",
    "kam",
    "presets",
    "run",
    "size_flats",
    "sweep",
    "sweep_presets",
    "validate",
]
