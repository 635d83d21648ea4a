#!/usr/bin/env python3
"""What python/tests hold as bounds, measured: how soon Ctrl-C stops a run, and how much a
second Python thread gets done while droplets fly. Run it with the package installed (the
venv scripts/test-python.sh makes):

    target/python-venv/bin/python scripts/python-responsiveness.py
"""

import _thread
import threading
import time
from pathlib import Path

import dropcast

PLATE = str(Path(__file__).resolve().parents[1] / "scenes" / "flat-plate-500mm.toml")
TICK_S = 0.005

for _ in range(3):
    timer = threading.Timer(0.5, _thread.interrupt_main)
    start = time.perf_counter()
    timer.start()
    try:
        dropcast.run(PLATE, droplets=50_000_000, threads=2)
    except KeyboardInterrupt:
        print(f"Ctrl-C: stopped {time.perf_counter() - start - 0.5:.3f} s after the signal")
    timer.join()

ticks, stop = [], threading.Event()


def tick():
    while not stop.is_set():
        ticks.append(time.perf_counter())
        time.sleep(TICK_S)


# What the ticker gets done idle, for the same time as the run.
ticker = threading.Thread(target=tick)
ticker.start()
time.sleep(1.0)
stop.set()
ticker.join()
idle_per_s = len(ticks) / 1.0
ticks.clear()
stop.clear()
ticker = threading.Thread(target=tick)
ticker.start()
start = time.perf_counter()
dropcast.run(PLATE, droplets=300_000, threads=1)
end = time.perf_counter()
stop.set()
ticker.join()
during = sum(start < t < end for t in ticks)
print(f"GIL: {during} ticks during a {end - start:.2f} s run, {idle_per_s * (end - start):.0f} idle in the same time")
