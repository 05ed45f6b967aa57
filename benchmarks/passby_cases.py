"""The pass-by cases of the speed benchmarks (``--set`` overrides of the default scenario; the rough-rail run is
``bench_passby_long.py``)."""
from __future__ import annotations

#: the all-fine reference: about 1 s of travel at 10 m/s, dt = 2e-5 s throughout
REFERENCE_ALL_FINE = ["simulation.settle_distance_m=4.0", "simulation.decay_time_s=0.4",
                      "simulation.coarse_time_step_s=0"]
#: the track window of the windowed rows (m behind the trailing and beyond the leading wheel)
WINDOW = ["simulation.track_window_m=6.0"]
#: settle distance (m) -> about 15, 20, 41, 80 and 160 sleepers with the default bogie at 10 m/s
SCALING_SETTLE_M = {15: 1.0, 20: 5.0, 41: 20.0, 80: 48.0, 160: 106.0}
#: the whole tram (3 bogies) at 8.3 m/s over the step: the record ends 0.1 s after its last wheel left the step
WHOLE_TRAM = ['vehicle="t2000_tram.toml"', "conditions.speed_m_s=8.3", "simulation.settle_distance_m=1.0"]

