// The pattern classifier (analysis/pattern.hpp) on synthetic frames whose answer is known by
// construction: clean stripes, squares and hexagons (of peaks and of holes) in any orientation
// must all be labelled right; then the same with shot noise, defects, several domains, sidewalls,
// cells and disorder. The real-layer test set is tests/unit/test_output_pattern_realset.cpp.
#include <gtest/gtest.h>

#include <cstdio>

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
  // about half of those have psi6 >= 0.48 too: of 20 fields at most 2 hexagons (expected 0.5;
  // P(>= 3) ~ 1%), and the triad skewness beyond its bound in at most 3 (expected 1).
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
