#pragma once
// The analysis layer of oscillon in one include: observables of Moon, Swift & Swinney,
// Phys. Rev. E 69, 031301 (2004), computed from osc::Snapshot. Pure functions and small
// accumulators; no I/O. Depends only on core/ (and FFTW3).
//
//   fields.hpp     grids, column density (Figs. 2-4), coarse-grained volume fraction, envelope
//                  height (Sec. IV A)
//   fourier.hpp    dominant Fourier mode, power spectrum, S(k), PatternAmplitude (Fig. 1)
//   pattern.hpp    flat / stripes / squares / hexagons / disordered (Secs. IV B-C, Figs. 3-4)
//   hydro.hpp      nu(z) and T_g(z) binned in drive phase, impact phase (Sec. IV D, Fig. 5)
//   kinetic.hpp    translational / rotational / potential energies (Secs. IV C, V)
//   spacetime.hpp  space-time diagram and peak wandering (Sec. IV B, Fig. 2)
#include "analysis/fields.hpp"
#include "analysis/fourier.hpp"
#include "analysis/hydro.hpp"
#include "analysis/kinetic.hpp"
#include "analysis/pattern.hpp"
#include "analysis/spacetime.hpp"
