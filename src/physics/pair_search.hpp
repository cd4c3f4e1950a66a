#pragma once
// The engine's hot loop as a pure function: the earliest contact of one grain with any of a
// batch of candidates, each in free flight under gravity from its own clock. Four candidates at
// a time in vector registers (AVX2 where the CPU has it, two SSE2 halves otherwise), with no
// data-dependent branch; the roots are those of pair_contact_time bit for bit (tested), so the
// engine's event sequence does not depend on how it is vectorised.
#include <cstdint>

#include "core/vec3.hpp"

namespace osc::physics {

// A grain's free flight: position and velocity valid at time t (its local clock). One cache line.
struct alignas(64) Flight {
  Vec3 r, v;
  double t = 0.0;
};

struct PairSearch {
  Vec3 r, v;           // the grain, at `now`
  double now = 0.0;
  double gravity = 0.0;
  double sigma = 1.0;  // contact distance
  // Periodic box for minimum images; an axis with period 0 is not periodic.
  double period[3] = {0.0, 0.0, 0.0};
};

struct EarliestPair {
  double dt;          // delay from now, < the horizon given
  std::int32_t slot;  // grains[slot] of the contact; -1 if none before the horizon
};

// Earliest contact of `grain` with the candidates grains[batch[k]], k < n, earlier than `horizon`
// after now; the slot returned is that candidate's index batch[k].
// The grain itself may be in the batch: its separation from itself is zero, so it never
// approaches and never gives a root. An axis with period 0 is searched without images (the
// caller may pass 0 for an axis where no candidate can be nearer through the boundary).
EarliestPair earliest_pair_contact(const PairSearch& grain, const Flight* grains,
                                   const std::int32_t* batch, int n, double horizon);

// The instruction set earliest_pair_contact runs with on this CPU ("avx2" or "sse2"), chosen
// by the same test as its load-time clone resolver (the benchmark reports it).
const char* pair_search_instruction_set();

}  // namespace osc::physics
