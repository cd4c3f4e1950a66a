"""The measurements as functions on numpy arrays and snapshots: synthetic fields with known
answers (the conventions of src/analysis/*.hpp), and the same numbers as the run's own strobed
frames in results.h5 (the recorder and the module call the same functions)."""
import math

import numpy as np
import pytest

import oscillon
from conftest import tiny_config


def lattice_snapshot():
    # One grain at the centre of each 1 x 1 cell of a 8 x 4 box, two in cell (3, 1).
    xs, ys = np.meshgrid(np.arange(8) + 0.5, np.arange(4) + 0.5)
    r = np.column_stack([xs.ravel(), ys.ravel(), np.full(xs.size, 0.5)])
    r = np.vstack([r, [3.5, 1.5, 1.5]])
    return oscillon.Snapshot(r, Lx=8.0, Ly=4.0)


def test_column_density_counts_the_grains_per_cell():
    cd = oscillon.column_density(lattice_snapshot(), spacing=1.0)
    assert cd.shape == (4, 8)                           # (ny, nx), row = y
    expected = np.ones((4, 8))
    expected[1, 3] = 2
    assert np.array_equal(cd, expected)
    assert np.array_equal(oscillon.column_density(lattice_snapshot(), spacing=1.0, spacing_y=4.0),
                          expected.sum(axis=0, keepdims=True))


def test_dominant_mode_of_a_cosine_is_its_amplitude_wavelength_and_phase():
    Lx, Ly, nx = 100.0, 10.0, 100
    x = (np.arange(nx) + 0.5) * Lx / nx
    h = 4.0 + 1.5 * np.cos(2 * math.pi * 5 * x / Lx + 0.3)
    m = oscillon.dominant_mode(h, Lx, Ly)
    assert (m.mx, m.my) == (5, 0)
    assert m.amplitude == pytest.approx(1.5, rel=1e-12) and m.wavelength == pytest.approx(20.0)
    assert m.phase == pytest.approx(0.3, abs=1e-12)
    power, kx, ky = oscillon.power_spectrum(h, Lx, Ly)
    assert power.shape == (1, nx) and power[0, 1:].sum() == pytest.approx(h.var(), rel=1e-12)  # Parseval
    k, S, count = oscillon.radial_spectrum(h, Lx, Ly)
    assert k[int(np.argmax(S[1:])) + 1] == pytest.approx(2 * math.pi * 5 / Lx)


def test_pattern_label_of_stripes_squares_and_a_flat_layer():
    n, L = 64, 64.0
    x = (np.arange(n) + 0.5) * L / n
    X, Y = np.meshgrid(x, x)
    k = 2 * math.pi * 4 / L
    stripes = 10 + 5 * np.cos(k * X)
    squares = 10 + 3 * (np.cos(k * X) + np.cos(k * Y))
    assert oscillon.classify_pattern(stripes, L, L).label == "stripes"
    assert oscillon.classify_pattern(squares, L, L).label == "squares"
    info = oscillon.pattern_label(stripes, L, L)
    assert info.label == "stripes" and info.wavelength == pytest.approx(16.0, rel=1e-6)
    assert oscillon.pattern_label(np.full((n, n), 10.0), L, L).label == "flat"


def test_hydro_profiles_bin_every_grain_of_every_snapshot():
    sim = oscillon.Simulation(tiny_config())
    snaps = []
    sim.add_callback(snaps.append, phase=0.125, count=4)
    sim.run(cycles=2)
    h = oscillon.hydro_profiles(snaps, dz=0.5, n_phase=4)
    assert h.nu.shape == h.T.shape == h.counts.shape and h.nu.shape[0] == 4
    assert h.counts.sum() == 150 * len(snaps)
    assert np.allclose(h.ft, [0.125, 0.375, 0.625, 0.875])
    assert (h.nu >= 0).all() and (h.T >= 0).all() and h.nu.max() < 0.75   # below close packing


def test_measurements_of_a_snapshot_are_the_runs_strobed_frames(tmp_path):
    d = tmp_path / "run"
    sim = oscillon.Simulation(tiny_config(), directory=str(d))
    frames = []
    sim.add_callback(frames.append, phase=0.0, every=2)   # the run's strobe: phase 0 every 2 cycles
    sim.run()
    strobe = oscillon.RunDir(str(d)).strobe()
    assert len(frames) == len(strobe["cycle"]) == 4
    for i, s in enumerate(frames):
        cd = oscillon.column_density(s, spacing=1.0)
        assert np.array_equal(cd, strobe.column_density[i])
        env = oscillon.envelope_height(s, spacing=1.0, spacing_y=s.Ly)   # quasi-2D: 1 x Ly columns
        assert np.allclose(env, strobe.envelope[i], rtol=1e-12, atol=1e-12)
        assert oscillon.dominant_mode(env, s.Lx, s.Ly).amplitude == pytest.approx(strobe["amplitude"][i], rel=1e-12)
        label = oscillon.pattern_label(cd, s.Lx, s.Ly).label
        assert label == oscillon.PATTERN_LABELS[int(strobe["pattern"][i])]


def test_snapshot_from_arrays_checks_shapes():
    with pytest.raises(ValueError):
        oscillon.Snapshot(np.zeros((3, 2)), Lx=1.0, Ly=1.0)
    s = oscillon.Snapshot(np.zeros((3, 3)), Lx=2.0, Ly=2.0)
    assert s.N == 3 and s.velocity.shape == (3, 3)
