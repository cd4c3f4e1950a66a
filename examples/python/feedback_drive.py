#!/usr/bin/env python3
"""A drive that follows a measurement: Gamma is changed every cycle so that the pattern amplitude
(the amplitude of the most intense Fourier mode of the layer's envelope, the paper's Fig. 1
measure) approaches a target.

Each cycle: run it, measure the envelope at the cycle boundary (phase 0, plate at mid-point
moving up, as Sec. IV A takes it), set Gamma <- Gamma + gain (target - amplitude), clipped to
[Gamma_min, Gamma_max]. Every change is a stage boundary of the run (sim.set_drive), so the
run directory stays resumable and its config.toml records the protocol that was run.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/feedback_drive.py -o runs/feedback
"""
import argparse
import csv
import os

import oscillon


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("-o", "--out", default="runs/feedback", help="run directory")
    p.add_argument("--cycles", type=int, default=60)
    p.add_argument("--N", type=int, default=4000, help="grains (in 100 x 10 sigma)")
    p.add_argument("--target", type=float, default=1.0, help="target pattern amplitude [sigma]")
    p.add_argument("--gain", type=float, default=0.5, help="Gamma per sigma of amplitude error")
    p.add_argument("--gamma", type=float, default=3.0, help="starting Gamma")
    p.add_argument("--gamma-range", type=float, nargs=2, default=(2.0, 4.5))
    p.add_argument("--tiny", action="store_true", help="a few hundred grains, a few cycles (tests)")
    a = p.parse_args(argv)
    if a.tiny:
        a.N, a.cycles = 300, 6
    Lx = 100.0 if not a.tiny else 30.0
    config = oscillon.demo_config([f"system.N={a.N}", f"system.Lx={Lx}", "system.Ly=10.05",
                                   f"drive.Gamma={a.gamma}", f"stage.1.cycles={a.cycles}",
                                   "output.gsd_every=0"])
    sim = oscillon.Simulation(config, directory=a.out, force=True)
    gamma = a.gamma
    rows = []
    while not sim.finished:
        sim.run(cycles=1)
        s = sim.snapshot()
        envelope = oscillon.envelope_height(s, spacing=1.0, spacing_y=s.Ly)
        amplitude = oscillon.dominant_mode(envelope, s.Lx, s.Ly).amplitude
        rows.append((sim.cycle, gamma, amplitude))
        print(f"cycle {sim.cycle:4d}  Gamma {gamma:.3f}  amplitude {amplitude:.3f} sigma")
        if sim.finished:
            break
        lo, hi = a.gamma_range
        gamma = min(hi, max(lo, gamma + a.gain * (a.target - amplitude)))
        sim.set_drive(Gamma=round(gamma, 6))
    with open(os.path.join(a.out, "feedback.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["cycle", "Gamma", "amplitude_sigma"])
        w.writerows(rows)
    print(f"wrote {a.out}/feedback.csv; the run directory resumes with `oscillon resume {a.out}`")


if __name__ == "__main__":
    main()
