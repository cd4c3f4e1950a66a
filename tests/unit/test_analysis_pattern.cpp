// The pattern classifier (analysis/pattern.hpp) on synthetic frames whose answer is known by
// construction: clean stripes, squares and hexagons (of peaks and of holes) in any orientation
// must all be labelled right; then the same with shot noise, defects, several domains, sidewalls,
// cells and disorder. The real-layer test set is tests/unit/test_output_pattern_realset.cpp.
#include <gtest/gtest.h>

#include <cstdio>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <random>
#include <vector>

#include "analysis/local_order.hpp"
#include "analysis/pattern.hpp"

namespace {

using osc::analysis::Field2D;
using osc::analysis::Grid2D;
using osc::analysis::PatternInfo;
using osc::analysis::PatternType;
using osc::analysis::Walls;
constexpr double kPi = std::numbers::pi;

using Shape = std::function<double(double x, double y)>;  // relative modulation, |s| <~ 1

// Column density of an L x L box on 1-sigma cells: Poisson counts of mean m (1 + c s(x, y))
// (m = 0: the rate itself, no noise: a clean frame).
Field2D frame(double L, const Shape& s, double c, double m, unsigned seed = 1) {
  const int n = static_cast<int>(L);
  const Grid2D g{n, n, L / n, L / n};
  Field2D f{g, std::vector<double>(g.size())};
  std::mt19937 rng(seed);
  for (int iy = 0; iy < n; ++iy)
    for (int ix = 0; ix < n; ++ix) {
      const double rate = std::max(0.0, 1 + c * s(g.x(ix), g.y(iy)));
      f.at(ix, iy) = m > 0 ? std::poisson_distribution<int>(m * rate)(rng) : 100.0 * rate;
    }
  return f;
}

PatternInfo label(const Field2D& f, Walls w = {}) { return osc::analysis::classify_column_density(f, w); }

// Plane waves of wave number k at angles theta_j (+ phase).
Shape waves(double k, std::vector<double> theta, double sign = 1, double phase = 0.3) {
  return [=](double x, double y) {
    double s = 0;
    for (double t : theta) s += std::cos(k * (x * std::cos(t) + y * std::sin(t)) + phase);
    return sign * s / std::sqrt(static_cast<double>(theta.size()));  // rms 1 / sqrt 2 for any n
  };
}
Shape stripes(double k, double t = 0) { return waves(k, {t}); }
Shape squares(double k, double t = 0) { return waves(k, {t, t + kPi / 2}); }
// Three waves at 120 degrees with phases summing to 0: sign +1 a triangular lattice of peaks,
// sign -1 of holes (inside a honeycomb of ridges).
Shape hexagons(double k, double t = 0, double sign = 1) { return waves(k, {t, t + 2 * kPi / 3, t + 4 * kPi / 3}, sign, 0); }

// A wave number that fits a periodic box L with m wavelengths.
double kfit(double L, int m) { return 2 * kPi * m / L; }

std::string why(const PatternInfo& p) {
  return p.label + " (" + p.reason + "; snr " + std::to_string(p.snr) + ", lambda " + std::to_string(p.wavelength) +
         ", coherence " + std::to_string(p.coherence) + ", triad skewness " + std::to_string(p.triad_skewness) +
         " vs " + std::to_string(p.triad_skewness_min) + ")";
}

// Clean frames, periodic box, patterns commensurate with it: every one labelled right, with the
// wavelength of its construction.
TEST(PatternClean, AllLabelledRight) {
  const double L = 128, k = kfit(L, 8);  // lambda = 16
  struct Case {
    const char* name;
    Shape s;
    PatternType want;
  } cases[] = {
      {"stripes x", stripes(k), PatternType::Stripes},
      {"stripes y", stripes(k, kPi / 2), PatternType::Stripes},
      {"stripes oblique (6, 8)", stripes(2 * kPi * 10 / L, std::atan2(8.0, 6.0)), PatternType::Stripes},
      {"squares", squares(k), PatternType::Squares},
      {"squares rotated (6, 8)", squares(2 * kPi * 10 / L, std::atan2(8.0, 6.0)), PatternType::Squares},
      {"hexagons of peaks", hexagons(k, 0, +1), PatternType::Hexagons},
      {"hexagons of holes", hexagons(k, 0, -1), PatternType::Hexagons},
      {"hexagons rotated", hexagons(k, kPi / 2, -1), PatternType::Hexagons},
  };
  for (const auto& c : cases) {
    const PatternInfo p = label(frame(L, c.s, 0.5, 0));
    EXPECT_EQ(p.type, c.want) << c.name << ": " << why(p);
    EXPECT_GE(p.confidence, 0.5);
  }
  const PatternInfo st = label(frame(L, stripes(k), 0.5, 0));
  EXPECT_NEAR(st.wavelength, 16.0, 0.2);
  EXPECT_GT(st.coherence, 0.95);
  const PatternInfo flat = label(frame(L, stripes(k), 0.0, 0));
  EXPECT_EQ(flat.type, PatternType::Flat) << why(flat);
}

// Shot noise: Poisson counts with 4.5 grains per cell (Fig. 3's layer) and a 40% modulation.
TEST(PatternNoisy, ShotNoiseKeepsTheLabel) {
  const double L = 128, k = kfit(L, 8);
  for (unsigned seed : {1u, 2u, 3u}) {
    EXPECT_EQ(label(frame(L, stripes(k, 0.4), 0.4, 4.5, seed)).type, PatternType::Stripes);
    EXPECT_EQ(label(frame(L, squares(k, 0.4), 0.4, 4.5, seed)).type, PatternType::Squares);
    EXPECT_EQ(label(frame(L, hexagons(k, 0.4, -1), 0.4, 4.5, seed)).type, PatternType::Hexagons);
    EXPECT_EQ(label(frame(L, hexagons(k, 0.4, +1), 0.4, 4.5, seed)).type, PatternType::Hexagons);
  }
}

// Flatness from the shot noise itself: counting noise alone is flat for any mean count; a stripe
// pattern is flat while its snr = (a / sqrt 2) / sqrt(m / (lambda / 2)^2) is below 3 and
// patterned well above (a = c m: the modulation in grains per cell).
TEST(PatternFlat, AgainstShotNoise) {
  const double L = 128, k = kfit(L, 8), lam = 16;
  for (double m : {0.5, 4.5, 50.0})
    for (unsigned seed : {1u, 2u, 3u}) {
      const PatternInfo p = label(frame(L, stripes(k), 0.0, m, seed));
      EXPECT_EQ(p.type, PatternType::Flat) << "m " << m << ": " << why(p);
      EXPECT_NEAR(p.noise_variance, m, 0.05 * m);
    }
  const double m = 4.5;
  auto c_for = [&](double snr) { return snr * std::sqrt(2 * m) / (lam / 2) / m; };
  const PatternInfo weak = label(frame(L, stripes(k), c_for(1.0), m, 4));
  EXPECT_EQ(weak.type, PatternType::Flat) << why(weak);
  const PatternInfo strong = label(frame(L, stripes(k), c_for(8.0), m, 4));
  EXPECT_EQ(strong.type, PatternType::Stripes) << why(strong);
  EXPECT_NEAR(strong.snr, 8.0, 1.5);
}

// Domains: two halves of different orientation (squares at 0 and 45 degrees; hexagons at 0 and
// 30 degrees; stripes at 0 and 60 degrees) keep their label, although the global ring order of
// the spectrum is low.
TEST(PatternDomains, LocalOrderSurvivesDomains) {
  const double L = 192, k = 2 * kPi / 16;
  auto halves = [&](Shape a, Shape b) {
    return Shape([=](double x, double y) {
      const double w = 0.5 * (1 + std::tanh((x - L / 2) / 4)) * 0.5 * (1 + std::tanh((L - 8 - x) / 4)) +
                       0.0 * y;
      return (1 - w) * a(x, y) + w * b(x, y);
    });
  };
  const PatternInfo sq = label(frame(L, halves(squares(k), squares(k, kPi / 4)), 0.5, 4.5, 5));
  EXPECT_EQ(sq.type, PatternType::Squares) << why(sq);
  EXPECT_LT(sq.psi4, osc::analysis::PatternOptions{}.psi4_min);  // the global measure would not have said squares
  const PatternInfo hx = label(frame(L, halves(hexagons(k, 0, -1), hexagons(k, kPi / 6, -1)), 0.5, 4.5, 6));
  EXPECT_EQ(hx.type, PatternType::Hexagons) << why(hx);
  EXPECT_LT(hx.psi6, osc::analysis::PatternOptions{}.psi6_min);
  const PatternInfo st = label(frame(L, halves(stripes(k), stripes(k, kPi / 3)), 0.5, 4.5, 7));
  EXPECT_EQ(st.type, PatternType::Stripes) << why(st);
}

// Defects: bent stripes (the phase modulated along them), squares with a smoothly varying
// orientation and displaced rows: still stripes and squares.
TEST(PatternDefects, BentAndDistortedLattices) {
  const double L = 160, k = 2 * kPi / 16;
  const Shape bent = [=](double x, double y) { return std::cos(k * x + 2.5 * std::sin(2 * kPi * y / L)); };
  const PatternInfo st = label(frame(L, bent, 0.5, 4.5, 8));
  EXPECT_EQ(st.type, PatternType::Stripes) << why(st);
  const Shape warped = [=](double x, double y) {
    const double u = x + 1.5 * std::sin(2 * kPi * y / L), v = y + 1.5 * std::sin(2 * kPi * x / L);
    return 0.5 * (std::cos(k * u) + std::cos(k * v));
  };
  const PatternInfo sq = label(frame(L, warped, 0.5, 4.5, 9));
  EXPECT_EQ(sq.type, PatternType::Squares) << why(sq);
}

// Sidewalls: a box of 100 sigma whose pattern does not fit it (no periodicity), with the wall's
// own dense layer (twice the density within 1 sigma of each wall): windowed and edge extrema
// left out, the label is right; without the window the walls' layer would not be flat.
TEST(PatternWalls, WindowedAndEdgesExcluded) {
  const double L = 100, k = 2 * kPi / 14.3;
  auto walled = [=](Shape s) {
    return Shape([=](double x, double y) {
      const bool wall = x < 1 || x > L - 1 || y < 1 || y > L - 1;
      return wall ? 2.0 : s(x, y);  // with c = 0.5 below: a layer of twice the density
    });
  };
  const Walls xy{true, true};
  EXPECT_EQ(label(frame(L, walled(stripes(k, 0.3)), 0.5, 4.5, 10), xy).type, PatternType::Stripes);
  EXPECT_EQ(label(frame(L, walled(squares(k, 0.2)), 0.5, 4.5, 11), xy).type, PatternType::Squares);
  const PatternInfo hx = label(frame(L, walled(hexagons(k, 0.1, -1)), 0.5, 4.5, 12), xy);
  EXPECT_EQ(hx.type, PatternType::Hexagons) << why(hx);
  const Shape nothing = [](double, double) { return 0.0; };
  const PatternInfo flat = label(frame(L, walled(nothing), 0.5, 4.5, 13), xy);
  EXPECT_EQ(flat.type, PatternType::Flat) << why(flat);
}

// Cells: bright ridges along the edges of a Voronoi tessellation of seeds about one wavelength
// apart (a disordered network of cells) is cellular; bright spots at random places on a dark
// background and a random band-limited field are disordered.
TEST(PatternCellsAndDisorder, CellularIsNotDisordered) {
  const double L = 160, lam = 16;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, L);
  std::vector<std::pair<double, double>> seeds;
  while (seeds.size() < 100) {  // a hard-core process: seeds >= 0.8 lambda apart
    const double x = u(rng), y = u(rng);
    bool ok = true;
    for (auto [a, b] : seeds) {
      const double dx = std::remainder(x - a, L), dy = std::remainder(y - b, L);
      ok = ok && dx * dx + dy * dy >= 0.64 * lam * lam;
    }
    if (ok) seeds.push_back({x, y});
  }
  const Shape voronoi = [=](double x, double y) {
    double d1 = 1e9, d2 = 1e9;
    for (auto [a, b] : seeds) {
      const double dx = std::remainder(x - a, L), dy = std::remainder(y - b, L), d = std::hypot(dx, dy);
      if (d < d1) d2 = d1, d1 = d;
      else if (d < d2) d2 = d;
    }
    return 3 * std::exp(-0.5 * std::pow((d2 - d1) / 1.0, 2)) - 0.3;  // ridges ~1 sigma wide
  };
  const PatternInfo cells = label(frame(L, voronoi, 1.0, 4.5, 14));
  EXPECT_EQ(cells.type, PatternType::Cellular) << why(cells);
  const Shape spots = [=](double x, double y) {
    double s = 0;
    for (std::size_t i = 0; i < seeds.size(); i += 2) {
      const double dx = std::remainder(x - seeds[i].first, L), dy = std::remainder(y - seeds[i].second, L);
      s += std::exp(-(dx * dx + dy * dy) / (2 * 2.5 * 2.5));
    }
    return 2 * s - 0.3;
  };
  const PatternInfo sp = label(frame(L, spots, 1.0, 4.5, 15));
  EXPECT_EQ(sp.type, PatternType::Disordered) << why(sp);
  // Random band-limited fields (40 waves of random orientation and phase on the ring): a
  // Gaussian field, disordered. Their extrema are nearly as ordered as distorted hexagons' (psi6
  // ~0.45-0.5); what keeps them from hexagons is the triad test, at two standard errors of a
  // Gaussian field's triad skewness (pattern.hpp), so about 1 in 20 passes it by chance, and
  // about half of those have psi6 >= 0.48 too (and fewer spots as round as hexagons': at two
  // standard deviations of a Gaussian field's elongation): of 20 fields at most 2 hexagons
  // (expected < 0.5; P(>= 3) < 1%), and the triad skewness beyond its bound in at most 3
  // (expected 1).
  int hexagons = 0, skewed = 0, disordered = 0;
  for (unsigned field = 0; field < 20; ++field) {
    std::vector<double> theta, phase;
    std::uniform_real_distribution<double> a(0, 2 * kPi);
    for (int i = 0; i < 40; ++i) theta.push_back(a(rng)), phase.push_back(a(rng));
    const Shape ring = [=](double x, double y) {
      double s = 0;
      for (std::size_t i = 0; i < theta.size(); ++i)
        s += std::cos(2 * kPi / lam * (x * std::cos(theta[i]) + y * std::sin(theta[i])) + phase[i]);
      return s / std::sqrt(theta.size() / 2.0);
    };
    const PatternInfo rg = label(frame(L, ring, 0.3, 4.5, 16 + field));
    hexagons += rg.type == PatternType::Hexagons;
    disordered += rg.type == PatternType::Disordered;
    skewed += std::abs(rg.triad_skewness) >= rg.triad_skewness_min;
  }
  std::printf("  20 random ring fields: %d disordered, %d hexagons, %d with significant triad skewness\n",
              disordered, hexagons, skewed);
  EXPECT_LE(hexagons, 2);
  EXPECT_LE(skewed, 3);
  EXPECT_GE(disordered, 17);
}

// The cell measure (local_order.hpp), topological over a range of levels: the dark side of a
// network of thin ridges along the edges of a Voronoi tessellation (seeds a wavelength apart, no
// order) falls apart into enclosed cells at every level (cellular, in a periodic box and with
// sidewalls); the lanes between parallel stripes span the layer (no cells); a few bridges across
// them close the lanes into long cells (topologically right), and the coherence says stripes;
// the dark sea around isolated bright spots joins up (its deepest pools between three spots are
// enclosed, but less than half of it).
TEST(PatternCells, EnclosedLowRegionsOverLevels) {
  const double L = 160, lam = 16, k = 2 * kPi / lam;
  std::mt19937 rng(41);
  std::uniform_real_distribution<double> u(0, L);
  std::vector<std::pair<double, double>> seeds;
  while (seeds.size() < 90) {  // a hard-core process: seeds >= 0.8 lambda apart, no lattice
    const double x = u(rng), y = u(rng);
    bool ok = true;
    for (auto [a, b] : seeds) {
      const double dx = std::remainder(x - a, L), dy = std::remainder(y - b, L);
      ok = ok && dx * dx + dy * dy >= 0.64 * lam * lam;
    }
    if (ok) seeds.push_back({x, y});
  }
  const Shape voronoi = [=](double x, double y) {
    double d1 = 1e9, d2 = 1e9;
    for (auto [a, b] : seeds) {
      const double dx = std::remainder(x - a, L), dy = std::remainder(y - b, L), d = std::hypot(dx, dy);
      if (d < d1) d2 = d1, d1 = d;
      else if (d < d2) d2 = d;
    }
    return 3 * std::exp(-0.5 * std::pow((d2 - d1) / 1.0, 2)) - 0.3;  // ridges ~1 sigma wide
  };
  const Grid2D g{160, 160, 1.0, 1.0};
  auto smoothed = [&](const Field2D& f, Walls w) {
    return osc::analysis::gaussian_smooth(f.data, f.grid, lam / 8, w);
  };
  const Field2D vf = frame(L, voronoi, 1.0, 4.5, 42);
  const auto net = osc::analysis::cell_network(smoothed(vf, {}), g, lam * lam / 16, 4 * lam * lam, {});
  EXPECT_GT(net.skewness, 0);         // bright thin ridges: the tail
  EXPECT_GE(net.cell_fraction, 0.8);  // enclosed at every level
  EXPECT_GE(net.cells, 45);           // most of the 90 seeds' cells
  const PatternInfo cells = label(vf);
  EXPECT_EQ(cells.type, PatternType::Cellular) << why(cells);
  const PatternInfo walled = label(vf, Walls{true, true});  // the same network between sidewalls
  EXPECT_EQ(walled.type, PatternType::Cellular) << why(walled);

  const Shape lanes = [=](double x, double) { return std::cos(k * x); };
  const auto st = osc::analysis::cell_network(smoothed(frame(L, lanes, 0.5, 4.5, 43), {}), g, lam * lam / 16,
                                              4 * lam * lam, {});
  EXPECT_LT(st.cell_fraction, 0.25) << st.cells;  // every lane wraps around the box
  std::vector<std::pair<double, double>> bridges;  // one per lane, at random heights
  for (int j = 0; j < 10; ++j) bridges.push_back({lam * (j + 0.5), u(rng)});
  const Shape bridged = [=](double x, double y) {
    double s = 0.5 * (1 + std::cos(k * x));
    for (auto [bx, by] : bridges)
      if (std::abs(x - bx) <= lam / 2) s = std::max(s, std::exp(-0.5 * std::pow(std::remainder(y - by, L) / 2.0, 2)));
    return 2 * s - 1;
  };
  const PatternInfo br = label(frame(L, bridged, 0.5, 4.5, 44));
  EXPECT_EQ(br.type, PatternType::Stripes) << why(br);  // the bridges close the lanes: the coherence decides

  const Shape spots = [=](double x, double y) {  // bright spots at the seeds: the dark sea spans
    double s = 0;
    for (auto [a, b] : seeds) {
      const double dx = std::remainder(x - a, L), dy = std::remainder(y - b, L);
      s += std::exp(-(dx * dx + dy * dy) / (2 * 4.0 * 4.0));
    }
    return s - 0.5;
  };
  const Field2D sf = frame(L, spots, 0.5, 4.5, 45);
  const auto sp = osc::analysis::cell_network(smoothed(sf, {}), g, lam * lam / 16, 4 * lam * lam, {});
  EXPECT_GT(sp.skewness, 0);
  EXPECT_LT(sp.cell_fraction, 0.5) << sp.cells;
  const PatternInfo spl = label(sf);
  EXPECT_NE(spl.type, PatternType::Cellular) << why(spl);
}

// Components: a band around a periodic box spans it (it wraps), a disc does not and is round
// (elongation ~0), a bar is elongated; between walls a band from wall to wall spans, a disc
// against one wall is at the wall.
TEST(LocalOrder, ComponentsSpanAndShape) {
  const Grid2D g{64, 64, 1.0, 1.0};
  std::vector<char> m(g.size(), 0);
  for (int iy = 0; iy < 64; ++iy)
    for (int ix = 0; ix < 64; ++ix) {
      const double x = g.x(ix), y = g.y(iy);
      m[g.index(ix, iy)] = (y > 4 && y < 8) || std::hypot(x - 32, y - 32) < 6 || (x > 10 && x < 30 && y > 50 && y < 53);
    }
  auto c = osc::analysis::components(m, g, {});
  ASSERT_EQ(c.size(), 3u);
  std::sort(c.begin(), c.end(), [](const auto& a, const auto& b) { return a.area > b.area; });
  EXPECT_TRUE(c[0].spans);   // the band wraps around x
  EXPECT_FALSE(c[1].spans);  // the disc (113 cells)
  EXPECT_LT(c[1].elongation, 0.05);
  EXPECT_FALSE(c[2].spans);  // the bar (20 x 3)
  EXPECT_GT(c[2].elongation, 0.8);
  const auto w = osc::analysis::components(m, g, Walls{true, false});
  ASSERT_EQ(w.size(), 3u);
  for (const auto& q : w) EXPECT_EQ(q.spans, q.area > 200) << q.area;  // the band: wall to wall
}

// The spots' elongation of a Gaussian field (random waves on a ring, the disordered pattern of
// the hexagons' spectrum): 0.38 on average with a standard deviation of 0.03 over 40 fields of
// 160 x 160 sigma (lambda = 16); spot_elongation_max = 0.33 is that mean less 2 sd (pattern.hpp).
// Hexagons' spots are round (0.09 clean; 0.2 with shot noise).
TEST(LocalOrder, SpotElongationReferences) {
  const double L = 160, lam = 16;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> a(0, 2 * kPi);
  double s = 0, s2 = 0;
  const int n = 40;
  for (int field = 0; field < n; ++field) {
    std::vector<double> theta, phase;
    for (int i = 0; i < 40; ++i) theta.push_back(a(rng)), phase.push_back(a(rng));
    const Shape ring = [=](double x, double y) {
      double v = 0;
      for (std::size_t i = 0; i < theta.size(); ++i)
        v += std::cos(2 * kPi / lam * (x * std::cos(theta[i]) + y * std::sin(theta[i])) + phase[i]);
      return v / std::sqrt(theta.size() / 2.0);
    };
    const double e = label(frame(L, ring, 0.3, 4.5, 100 + field)).spot_elongation;
    s += e, s2 += e * e;
  }
  const double mean = s / n, sd = std::sqrt(s2 / n - mean * mean);
  std::printf("  spot elongation of %d Gaussian ring fields: %.3f +- %.3f\n", n, mean, sd);
  EXPECT_NEAR(mean, 0.38, 0.02);
  EXPECT_NEAR(mean - 2 * sd, osc::analysis::PatternOptions{}.spot_elongation_max, 0.02);
  const double k = kfit(128, 8);
  for (double sign : {1.0, -1.0}) {
    EXPECT_LT(label(frame(128, hexagons(k, 0.4, sign), 0.4, 0, 5)).spot_elongation, 0.12);
    EXPECT_LT(label(frame(128, hexagons(k, 0.4, sign), 0.4, 4.5, 5)).spot_elongation, 0.25);
  }
}

// Distorted hexagons (the spot phase of the f/2 hexagons of tests/data/hex100-walls.toml, a
// 100-sigma box with sidewalls): bright spots on a triangular lattice (a = 2 lambda / sqrt 3)
// (Gaussian, 0.16 a wide) displaced at random by 0.10 a rms; their psi6 lies below halfway (0.69)
// but within the squares threshold's distortion (pattern.hpp): hexagons. The same spots at Poisson
// positions are not.
TEST(PatternDistortedHexagons, WithinTheSquaresDistortion) {
  const double L = 100, lam = 21.5, a = 2 * lam / std::sqrt(3.0);
  std::mt19937 rng(21);
  std::normal_distribution<double> shift(0, 0.10 * a);
  std::uniform_real_distribution<double> u(0, L);
  std::vector<std::pair<double, double>> lattice, poisson;
  for (int j = -1; j * a * std::sqrt(3.0) / 2 < L + a; ++j)
    for (int i = -1; i * a < L + a; ++i)
      lattice.push_back({i * a + (j % 2) * a / 2 + shift(rng), j * a * std::sqrt(3.0) / 2 + shift(rng)});
  for (std::size_t i = 0; i < lattice.size(); ++i) poisson.push_back({u(rng), u(rng)});
  auto spots = [=](const std::vector<std::pair<double, double>>& at) {
    return Shape([=](double x, double y) {
      double s = 0;
      for (auto [px, py] : at) s += std::exp(-((x - px) * (x - px) + (y - py) * (y - py)) / (2 * 0.16 * a * 0.16 * a));
      return 1.5 * s - 0.5;
    });
  };
  const Walls xy{true, true};
  const PatternInfo hx = label(frame(L, spots(lattice), 0.5, 6.0, 22), xy);
  EXPECT_EQ(hx.type, PatternType::Hexagons) << why(hx);
  EXPECT_LT(hx.peaks.psi6, 0.69) << why(hx);  // halfway in psi6 would not have said hexagons
  const PatternInfo rnd = label(frame(L, spots(poisson), 0.5, 6.0, 23), xy);
  EXPECT_NE(rnd.type, PatternType::Hexagons) << why(rnd);
}

// Reference values of the bond order quoted in pattern.hpp: Poisson points give psi4 ~ 0.44 and
// psi6 ~ 0.38; a perfect square (triangular) lattice 1 in any orientation.
TEST(LocalOrder, PoissonAndLatticeReferences) {
  const Grid2D g{200, 200, 1.0, 1.0};
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(0, 200);
  double s4 = 0, s6 = 0;
  for (int rep = 0; rep < 5; ++rep) {
    std::vector<osc::analysis::Point2> p(800);
    for (auto& q : p) q = {u(rng), u(rng)};
    s4 += osc::analysis::bond_order(p, g, 4, {}, 0).psi;
    s6 += osc::analysis::bond_order(p, g, 6, {}, 0).psi;
  }
  EXPECT_NEAR(s4 / 5, 0.44, 0.03);
  EXPECT_NEAR(s6 / 5, 0.38, 0.03);
  std::vector<osc::analysis::Point2> sq, tri;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) sq.push_back({10.0 * i + 5, 10.0 * j + 5});
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 23; ++j) tri.push_back({10.0 * i + 5 * (j % 2), j * 200.0 / 23});
  EXPECT_NEAR(osc::analysis::bond_order(sq, g, 4, {}, 0).psi, 1.0, 1e-9);
  EXPECT_NEAR(osc::analysis::bond_order(sq, g, 4, {}, 0).nn_distance, 10.0, 1e-9);
  EXPECT_GT(osc::analysis::bond_order(tri, g, 6, {}, 0).psi, 0.95);
}

// A 1D profile (quasi-2D layer): periodic profile = stripes with its wavelength; constant = flat.
TEST(PatternProfile, Profile1D) {
  const Grid2D g{200, 1, 1.0, 10.0};
  Field2D f{g, std::vector<double>(200)};
  for (int i = 0; i < 200; ++i) f.data[i] = 30.0 + 10 * std::cos(2 * kPi * g.x(i) / 20);
  const PatternInfo p = label(f);
  EXPECT_EQ(p.type, PatternType::Stripes) << why(p);
  EXPECT_NEAR(p.wavelength, 20.0, 1e-9);
  for (double& v : f.data) v = 30.0;
  EXPECT_EQ(label(f).type, PatternType::Flat);
}

}  // namespace
