#pragma once
// The temporal response of a strobed pattern: f/2 or f/4 (Moon, Swift & Swinney 2004, Sec. I;
// /work/shared/notes/patterns.md). An f/2 pattern repeats every 2 drive cycles (frames one
// cycle apart are complementary: peaks where the troughs were); an f/4 pattern, at higher Gamma
// where the layer's flight is period-doubled, is inverted after 2 cycles and repeats after 4.
// The rule, one for the per-frame /strobe/response and the sweep summary's response column:
// c2 = the Pearson correlation of the column density with the frame 2 cycles earlier;
//   f/2 if c2 >= 0.2, f/4 if c2 <= -0.2, undetermined otherwise (and for a flat layer).
#include <span>

namespace osc::analysis {

inline constexpr double kResponseThreshold = 0.2;

// Codes as stored in /strobe/response: the period in drive cycles (0: undetermined).
enum class Response { None = 0, Half = 2, Quarter = 4 };
// "", "f/2", "f/4".
const char* to_string(Response r);

// Pearson correlation of two fields of the same size; NaN if either is constant or the sizes
// differ or are 0.
double pearson_correlation(std::span<const double> a, std::span<const double> b);

// The rule above from c2 (NaN: undetermined).
Response response_from_correlation(double c2);

}  // namespace osc::analysis
