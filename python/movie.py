#!/usr/bin/python3
"""Movies of an oscillon run directory: the strobed column density seen from above, and for a
quasi-2D box (Ly <= 20 sigma) the grains seen from the side (x-z) from trajectory.gsd.

    /usr/bin/python3 python/movie.py RUN_DIR [--fps 10] [--out DIR] [--no-side]
    (or: oscillon movie RUN_DIR ...)

Writes (MP4, H.264, into --out, default RUN_DIR):
  movie.mp4       top view: the column density (grains per grid cell of output.grid) of every
                  frame of the paper's f/2 strobe (every second cycle; a run strobed every cycle
                  is shown every second cycle), one colour scale for the whole movie (0 to the
                  99.5th percentile), time and cycle stamped on each frame
  movie_side.mp4  side view, quasi-2D boxes only: every trajectory.gsd frame, the grains as
                  circles of their diameter at (x, z), coloured by y, the plate drawn

Frames are drawn with matplotlib and piped to ffmpeg (Debian's ffmpeg package); each file is
written to a temporary name and renamed when complete. A progress line goes to stderr. Exit
status 2 (with a message): not a run directory, or no strobed frames yet; 1: ffmpeg failed or
is missing.
"""
from __future__ import annotations

import argparse
import math
import os
import shutil
import subprocess
import sys
from typing import Optional, Sequence

import numpy as np

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402
from mpl_toolkits.axes_grid1 import make_axes_locatable  # noqa: E402

sys.dont_write_bytecode = True  # keep python/ free of __pycache__
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from oscillon_io import RunDir  # noqa: E402

DPI = 100
QUASI_2D_LY = 20.0  # the envelope rule's quasi-2D boxes (core/config.hpp)


class Refusal(Exception):
    """The run directory cannot give this movie (exit status 2)."""


def even_pixels(inches: float) -> float:
    """A figure size in inches that is an even number of pixels (H.264 in yuv420p needs it)."""
    return 2 * round(inches * DPI / 2) / DPI


class Progress:
    """One line on stderr, rewritten in place on a terminal, else printed every tenth."""

    def __init__(self, what: str, total: int):
        self.what, self.total = what, total
        self.tty = sys.stderr.isatty()
        self.step = max(1, total // 10)

    def __call__(self, k: int) -> None:
        if self.tty:
            print(f"\r\033[K{self.what}: frame {k}/{self.total}", end="", file=sys.stderr, flush=True)
        elif k == self.total or k % self.step == 0:
            print(f"{self.what}: frame {k}/{self.total}", file=sys.stderr, flush=True)

    def done(self) -> None:
        if self.tty:
            print(file=sys.stderr)


class Encoder:
    """ffmpeg reading raw RGB frames on its stdin, writing `path` (via a temporary file)."""

    def __init__(self, path: str, width: int, height: int, fps: float):
        ffmpeg = shutil.which("ffmpeg")
        if ffmpeg is None:
            raise RuntimeError("ffmpeg not found: install Debian's ffmpeg package "
                               "(scripts/install-deps.sh does)")
        self.path, self.tmp = path, path + ".tmp.mp4"
        self.proc = subprocess.Popen(
            [ffmpeg, "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24",
             "-s", f"{width}x{height}", "-r", f"{fps:g}", "-i", "-", "-c:v", "libx264",
             "-pix_fmt", "yuv420p", "-crf", "20", "-movflags", "+faststart", self.tmp],
            stdin=subprocess.PIPE)
        self.frames = 0

    def add(self, fig) -> None:
        fig.canvas.draw()
        rgba = np.asarray(fig.canvas.buffer_rgba())
        try:
            self.proc.stdin.write(np.ascontiguousarray(rgba[:, :, :3]).tobytes())
        except BrokenPipeError:
            self.abort()
            raise RuntimeError(f"ffmpeg stopped reading frames (exit status {self.proc.returncode})")
        self.frames += 1

    def close(self) -> None:
        self.proc.stdin.close()
        if self.proc.wait() != 0:
            self.abort()
            raise RuntimeError(f"ffmpeg failed (exit status {self.proc.returncode}) writing {self.tmp}")
        os.replace(self.tmp, self.path)

    def __enter__(self) -> "Encoder":
        return self

    def __exit__(self, kind, value, tb) -> None:
        """The movie is written when the block ends normally, abandoned on any exception."""
        if kind is None:
            self.close()
        else:
            self.abort()

    def abort(self) -> None:
        """Stops ffmpeg and removes the temporary file (an error or Ctrl-C on the way)."""
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
        if os.path.exists(self.tmp):
            os.remove(self.tmp)


def stage_name(stages, cycle: float) -> str:
    name = stages[0].name if stages else "?"
    for s in stages:
        if s.first_cycle <= cycle:
            name = s.name
    return name


def top_view(run: RunDir, out: str, fps: float) -> str:
    st = run.strobe()
    if st is None or st.column_density is None or len(st) == 0:
        raise Refusal(f"{run.path} has no strobed frames yet (strobe/column_density in results.h5): "
                      "run it first, or wait for its first checkpoint")
    cfg = run.config
    Lx, Ly = float(cfg["system"]["Lx"]), float(cfg["system"]["Ly"])
    every = int(cfg.get("output", {}).get("strobe_every", 2))
    cyc = st["cycle"].astype(np.int64)
    idx = np.arange(len(st))
    if every == 1:  # the paper's f/2 strobe: every second cycle
        idx = np.flatnonzero((cyc - cyc[0]) % 2 == 0)
        every = 2
    cd = st.column_density
    vmax = float(np.percentile(cd[idx], 99.5)) or 1.0
    stages = run.stages()

    aspect = Ly / Lx
    w = 12.8 if aspect < 0.3 else 8.0
    h = even_pixels(max(2.6, min(7.2, w * aspect + 1.6)))
    fig, ax = plt.subplots(figsize=(w, h), dpi=DPI)
    im = ax.imshow(cd[idx[0]], cmap="gray", origin="lower", extent=[0, Lx, 0, Ly],
                   interpolation="nearest", vmin=0, vmax=vmax)
    ax.set_xlabel(r"$x\ /\ \sigma$")
    ax.set_ylabel(r"$y\ /\ \sigma$")
    cax = make_axes_locatable(ax).append_axes("right", size=0.15, pad=0.1)
    cb = fig.colorbar(im, cax=cax)
    cb.set_label("grains per cell", fontsize=8)
    title = ax.set_title("", fontsize=9)
    fig.tight_layout()
    path = os.path.join(out, "movie.mp4")
    progress = Progress("movie.mp4 (top view)", len(idx))
    with Encoder(path, int(round(w * DPI)), int(round(h * DPI)), fps) as enc:
        for k, i in enumerate(idx, 1):
            im.set_data(cd[i])
            title.set_text(f"column density, strobed every {every} cycles at phase "
                           f"{st['phase'][i] / (2 * math.pi):.2f}:  t = {st['time'][i]:.1f} "
                           f"$\\sqrt{{\\sigma/g}}$, cycle {int(cyc[i])} (stage {stage_name(stages, cyc[i])!r})")
            enc.add(fig)
            progress(k)
        progress.done()
    plt.close(fig)
    return f"{path} ({enc.frames} frames, {int(round(w * DPI))}x{int(round(h * DPI))}, {fps:g} frames/s)"


def side_view(run: RunDir, out: str, fps: float) -> Optional[str]:
    """None when the run has no trajectory frames (a note says so)."""
    import gsd.hoomd

    path_gsd = run.file("trajectory.gsd")
    if not os.path.exists(path_gsd):
        print(f"movie: {path_gsd} does not exist (output.gsd_every = 0?): no side view", file=sys.stderr)
        return None
    cfg = run.config
    Lx, Ly = float(cfg["system"]["Lx"]), float(cfg["system"]["Ly"])
    stages = run.stages()
    with gsd.hoomd.open(path_gsd, "rb") as traj:
        n = len(traj)
        if n == 0:
            print(f"movie: {path_gsd} holds no frames: no side view", file=sys.stderr)
            return None
        # The height shown: the highest grain of any frame but the first (the initial state, a
        # hot gas that settles), and the plate's lowest point.
        zmax, zmin = 1.0, 0.0
        for k, fr in enumerate(traj):
            if fr.particles.N and (k > 0 or n == 1):
                z = fr.particles.position[:, 2] + float(fr.log["z_offset"][0])
                zmax = max(zmax, float(np.percentile(z, 99.9)) + 1.0)
            zmin = min(zmin, -float(fr.log["amplitude"][0]) - 1.0)
        w = 12.8
        h = even_pixels(max(2.6, min(7.2, w * (zmax - zmin) / Lx + 1.6)))
        fig, ax = plt.subplots(figsize=(w, h), dpi=DPI)
        ax.set_xlim(0, Lx)
        ax.set_ylim(zmin, zmax)
        ax.set_aspect("equal")
        ax.set_xlabel(r"$x\ /\ \sigma$")
        ax.set_ylabel(r"$z\ /\ \sigma$")
        norm = plt.Normalize(0, Ly)
        grains = None
        plate = ax.axhspan(zmin, 0.0, color="0.6", lw=0)
        cax = make_axes_locatable(ax).append_axes("right", size=0.15, pad=0.1)
        cb = fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap="viridis"), cax=cax)
        cb.set_label(r"$y\ /\ \sigma$", fontsize=8)
        title = ax.set_title("", fontsize=9)
        fig.tight_layout()
        path = os.path.join(out, "movie_side.mp4")
        px_w, px_h = int(round(w * DPI)), int(round(h * DPI))
        progress = Progress("movie_side.mp4 (side view)", n)
        with Encoder(path, px_w, px_h, fps) as enc:
            for k, fr in enumerate(traj, 1):
                box = fr.configuration.box
                p = np.asarray(fr.particles.position, dtype=float)
                d = np.asarray(fr.particles.diameter, dtype=float) if fr.particles.N else np.zeros(0)
                x = p[:, 0] + box[0] / 2
                y = p[:, 1] + box[1] / 2
                z = p[:, 2] + float(fr.log["z_offset"][0])
                order = np.argsort(-y)  # the nearest grains (small y) drawn last, in front
                if grains is not None:
                    grains.remove()
                grains = EllipseCollection(d[order], d[order], np.zeros(len(order)), units="xy",
                                           offsets=np.column_stack([x[order], z[order]]),
                                           offset_transform=ax.transData, cmap="viridis", norm=norm,
                                           linewidths=0)
                grains.set_array(y[order])
                ax.add_collection(grains)
                plate.remove()
                plate = ax.axhspan(zmin, float(fr.log["plate_z"][0]), color="0.6", lw=0)
                t, cycle = float(fr.log["time"][0]), float(fr.log["cycle"][0])
                title.set_text(f"grains seen from the side (x-z), the plate grey:  t = {t:.1f} "
                               f"$\\sqrt{{\\sigma/g}}$, cycle {int(cycle)} (stage {stage_name(stages, cycle)!r})")
                enc.add(fig)
                progress(k)
            progress.done()
        plt.close(fig)
    return f"{path} ({enc.frames} frames, {px_w}x{px_h}, {fps:g} frames/s)"


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run_dir", help="an oscillon run directory")
    ap.add_argument("--fps", type=float, default=10.0, help="frames per second (default 10)")
    ap.add_argument("--out", help="where the MP4 files go (default RUN_DIR)")
    ap.add_argument("--no-side", action="store_true", help="no side view, even for a quasi-2D box")
    a = ap.parse_args(argv)
    if not a.fps > 0:
        print("movie: error: --fps must be > 0", file=sys.stderr)
        return 2
    if not os.path.isfile(os.path.join(a.run_dir, "config.toml")):
        print(f"movie: error: {a.run_dir} is not a run directory (no config.toml)", file=sys.stderr)
        return 2
    run = RunDir(a.run_dir)
    out = a.out or a.run_dir
    os.makedirs(out, exist_ok=True)
    try:
        written = [top_view(run, out, a.fps)]
        Ly = float(run.config["system"]["Ly"])
        if not a.no_side and Ly <= QUASI_2D_LY:
            side = side_view(run, out, a.fps)
            if side:
                written.append(side)
    except Refusal as e:
        print(f"movie: error: {e}", file=sys.stderr)
        return 2
    except RuntimeError as e:
        print(f"movie: error: {e}", file=sys.stderr)
        return 1
    for w in written:
        print(f"wrote {w}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
