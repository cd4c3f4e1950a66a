// f/2 or f/4 from frames two cycles apart (rule in response.hpp).
#include "analysis/response.hpp"

#include <cmath>
#include <limits>

namespace osc::analysis {

const char* to_string(Response r) {
  switch (r) {
    case Response::Half: return "f/2";
    case Response::Quarter: return "f/4";
    case Response::None: break;
  }
  return "";
}

double pearson_correlation(std::span<const double> a, std::span<const double> b) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::size_t n = a.size();
  if (n == 0 || b.size() != n) return nan;
  double ma = 0, mb = 0;
  for (std::size_t i = 0; i < n; ++i) ma += a[i], mb += b[i];
  ma /= static_cast<double>(n);
  mb /= static_cast<double>(n);
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < n; ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  if (saa <= 0 || sbb <= 0) return nan;
  return sab / std::sqrt(saa * sbb);
}

Response response_from_correlation(double c2) {
  if (c2 >= kResponseThreshold) return Response::Half;
  if (c2 <= -kResponseThreshold) return Response::Quarter;
  return Response::None;
}

}  // namespace osc::analysis
