#!/usr/bin/env python3
"""Notebook-style analysis (each `# %%` is a Jupyter cell): run a small layer into a run
directory, read it back as numpy arrays, measure the last strobed frame with the module's
functions and make one figure: the space-time diagram of the y-averaged column density (the
paper's Fig. 2), the envelope of the last frame with its most intense Fourier mode, and the
radially averaged spectrum.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/analysis_notebook.py -o runs/notebook
"""
# %%
import argparse
import os

import numpy as np

import oscillon

p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
p.add_argument("-o", "--out", default="runs/notebook")
p.add_argument("--N", type=int, default=4000)
p.add_argument("--cycles", type=int, default=40)
p.add_argument("--tiny", action="store_true", help="a few hundred grains, a few cycles (tests)")
a = p.parse_args()
if a.tiny:
    a.N, a.cycles = 300, 6

# %% run (the same run directory as `oscillon run`)
config = oscillon.demo_config([f"system.N={a.N}", "system.Lx=100", "system.Ly=10.05",
                               f"stage.1.cycles={a.cycles}"])
sim = oscillon.Simulation(config, directory=a.out, force=True)
sim.run()

# %% read it back
run = oscillon.RunDir(a.out)
strobe = run.strobe()
profile = strobe.profile                  # (frames, nx): y-averaged column density
cycles = strobe["cycle"]
frame = list(run.frames())[-1]            # the last trajectory frame
s = oscillon.snapshot_of_frame(frame)

# %% measure it
envelope = oscillon.envelope_height(s, spacing=1.0, spacing_y=s.Ly)[0]   # (nx,) quasi-2D
mode = oscillon.dominant_mode(envelope, s.Lx, s.Ly)
k, S, _ = oscillon.radial_spectrum(envelope, s.Lx, s.Ly)
label = oscillon.pattern_label(oscillon.column_density(s), s.Lx, s.Ly).label
print(f"cycle {frame.cycle}: {label}, dominant wavelength {mode.wavelength:.1f} sigma, "
      f"amplitude {mode.amplitude:.2f} sigma")

# %% the figure
import matplotlib  # noqa: E402
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

fig, axes = plt.subplots(1, 3, figsize=(13, 4))
im = axes[0].imshow(profile, aspect="auto", cmap="gray", origin="upper",
                    extent=[0, s.Lx, cycles[-1], cycles[0]])
axes[0].set_xlabel("x [σ]")
axes[0].set_ylabel("cycle")
axes[0].set_title("space-time: y-averaged column density")
fig.colorbar(im, ax=axes[0], label="grains per cell")
x = (np.arange(envelope.size) + 0.5) * s.Lx / envelope.size
axes[1].plot(x, envelope, label="envelope")
axes[1].plot(x, envelope.mean() + mode.amplitude * np.cos(mode.kx * x + mode.phase), "--",
             label=f"dominant mode, λ = {mode.wavelength:.1f} σ")
axes[1].set_xlabel("x [σ]")
axes[1].set_ylabel("height above the plate [σ]")
axes[1].set_title(f"envelope at cycle {frame.cycle} ({label})")
axes[1].legend(fontsize=8)
axes[2].semilogy(k[1:], np.maximum(S[1:], 1e-12), "o-")
axes[2].set_xlabel("k [1/σ]")
axes[2].set_ylabel("S(k) [σ²]")
axes[2].set_title("radially averaged power spectrum")
fig.suptitle(f"{a.N} grains, 100σ × 10σ, Γ = 3, f* = 0.3 ({a.cycles} cycles)")
fig.tight_layout()
path = os.path.join(a.out, "analysis.png")
fig.savefig(path, dpi=120)
print(f"wrote {path}")
