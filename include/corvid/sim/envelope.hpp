// The envelope (issue 36): each seed's robot drawn from ranges of what a
// real room and real tracks may do, instead of the nominal model the
// governor shares. worlds/README.md says where each range comes from.
#pragma once

#include "corvid/sim/robot.hpp"

#include <cstdint>

namespace corvid::sim {

struct EnvelopeRange {
  double low;
  double high;
};

inline constexpr EnvelopeRange kEnvelopeTurnRateScale{0.6, 1.3};
inline constexpr EnvelopeRange kEnvelopeDeadZone{0.10, 0.25};
inline constexpr EnvelopeRange kEnvelopeWeakTrackGain{0.8, 1.0};  // one track, drawn which
inline constexpr EnvelopeRange kEnvelopeSpecularDeg{15.0, 45.0};
inline constexpr EnvelopeRange kEnvelopeEdgeRangeM{0.0, 0.5};
inline constexpr EnvelopeRange kEnvelopeBeamDeg{40.0, 60.0};
inline constexpr EnvelopeRange kEnvelopeEdgeSensitivity{0.3, 0.7};
inline constexpr EnvelopeRange kEnvelopeThinRangeScale{0.5, 1.0};
// Half the seeds' chips answer an echo inside the minimum with this, status
// ok; the other half report it below the minimum.
inline constexpr EnvelopeRange kEnvelopeInsideMinimumCm{17.0, 18.0};
inline constexpr EnvelopeRange kEnvelopeMultipath{0.0, 0.3};
inline constexpr EnvelopeRange kEnvelopeDropoutBurst{1.0, 10.0};

// `nominal` with the envelope's parameters drawn for `seed` (the same seed
// always draws the same robot; the rest of `nominal` is kept).
SimConfig draw_from_envelope(const SimConfig& nominal, std::uint64_t seed);

}  // namespace corvid::sim
