#!/usr/bin/env python3
"""An observer nobody wrote yet, as a Python callback: the layer's centre-of-mass height and
granular temperature resolved in drive phase (20 phases per cycle), next to the plate's height;
the figure shows the layer's flight and its impact on the plate (cf. the paper's Fig. 5).

    PYTHONPATH=build/python /usr/bin/python3 examples/python/custom_observer.py -o runs/observer
"""
import argparse
import csv
import os

import numpy as np

import oscillon


class PhaseResolvedHeight:
    """Called at `count` phases per cycle with the Snapshot of that instant."""

    def __init__(self):
        self.rows = []  # (ft, centre-of-mass height above the plate's lowest point, T_g, plate_z)

    def __call__(self, s):
        z = s.position[:, 2]
        v = s.velocity
        T = float(((v - v.mean(axis=0)) ** 2).sum(axis=1).mean() / 3.0)
        self.rows.append((oscillon.drive_ft(s.phase), float(z.mean()) + s.amplitude, T,
                          s.plate_z + s.amplitude))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("-o", "--out", default="runs/observer")
    p.add_argument("--N", type=int, default=2000)
    p.add_argument("--cycles", type=int, default=20, help="cycles (the first half settles)")
    p.add_argument("--tiny", action="store_true", help="a few hundred grains, a few cycles (tests)")
    a = p.parse_args(argv)
    if a.tiny:
        a.N, a.cycles = 200, 4
    config = oscillon.demo_config([f"system.N={a.N}", "system.Lx=50", "system.Ly=10.05",
                                   f"stage.1.cycles={a.cycles}"])
    sim = oscillon.Simulation(config)
    sim.run(cycles=a.cycles // 2)                      # settle first
    observer = PhaseResolvedHeight()
    sim.add_callback(observer, phase=0.0, count=20)    # 20 phases per cycle from now on
    sim.run()
    os.makedirs(a.out, exist_ok=True)
    rows = np.array(sorted(observer.rows))
    with open(os.path.join(a.out, "phase_resolved.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["ft", "z_cm_sigma", "T_g_g_sigma", "plate_sigma"])
        w.writerows(rows.tolist())

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(rows[:, 0], rows[:, 1], ".", label="layer centre of mass")
    ax.plot(rows[:, 0], rows[:, 3], ".", label="plate")
    ax.set_xlabel("ft (0 = plate at its lowest point)")
    ax.set_ylabel("height above the plate's lowest point [σ]")
    ax2 = ax.twinx()
    ax2.plot(rows[:, 0], rows[:, 2], "x", color="tab:red", label="granular temperature")
    ax2.set_ylabel("T_g [gσ]", color="tab:red")
    ax.set_title(f"Phase-resolved layer height, N = {a.N}, Γ = 3, f* = 0.3")
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "phase_resolved.png"), dpi=120)
    print(f"wrote {a.out}/phase_resolved.csv and phase_resolved.png")


if __name__ == "__main__":
    main()
