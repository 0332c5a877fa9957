#pragma once
// The default register map of docs/protocols.md (holding registers, 0-based),
// including the simulator-only fault knobs 100–139.
#include <cstdint>

namespace standcal::sim::reg {

inline constexpr int kCommand = 0;
inline constexpr int kStatus = 1;
inline constexpr int kAlphaTarget = 2;  // int32, high word first (2–3)
inline constexpr int kBetaTarget = 4;   // 4–5
inline constexpr int kAlphaActual = 6;  // 6–7
inline constexpr int kBetaActual = 8;   // 8–9
inline constexpr int kFaultCode = 10;
inline constexpr int kAlphaSpeed = 11;  // 0.01 °/s
inline constexpr int kBetaSpeed = 12;
inline constexpr int kAlphaAccel = 13;  // 0.01 °/s²
inline constexpr int kBetaAccel = 14;
inline constexpr int kLastStandard = 14;

inline constexpr int kResponseDelayMs = 100;
inline constexpr int kDropRequests = 101;
inline constexpr int kExceptionReplies = 102;
inline constexpr int kCorruptCrc = 103;
inline constexpr int kDisconnectMs = 104;
inline constexpr int kStallMdeg = 105;
inline constexpr int kStallAxis = 106;
inline constexpr int kEstop = 107;
inline constexpr int kDriveFault = 108;
inline constexpr int kVibrationUg = 109;
inline constexpr int kExtraDriftUgS = 110;
inline constexpr int kGarbageBytesS = 111;
inline constexpr int kDropFrames = 112;
inline constexpr int kFreezeMs = 113;
inline constexpr int kCreepMdegS = 114;
inline constexpr int kOffsetUg = 115;
inline constexpr int kOffsetNextPositionUg = 116;
inline constexpr int kCorruptFrames = 117;
inline constexpr int kAdcHoldNextPositionMs = 118;
inline constexpr int kAdcSaturateNextPositionMs = 119;
inline constexpr int kLastKnob = 119;
inline constexpr int kSimTimeMs = 120;  // uint32, high word first (120–121)
// Knobs of command-set stands (docs/simulator.md), after the sim time.
inline constexpr int kRefuseMoves = 122;   // the next N moves refused (a refused-class error)
inline constexpr int kFatalReplies = 123;  // the next N requests answered with a fatal-class error
inline constexpr int kLastCommandKnob = 123;
inline constexpr int kBitErrorPpb = 124;  // bit errors per 10^9 bits on the block's line
inline constexpr int kFirstSim = 100;
inline constexpr int kLastSim = 139;
inline constexpr int kMapSize = 140;

inline bool Readable(int a) { return (a >= 0 && a <= kLastStandard) || (a >= kFirstSim && a <= kLastSim); }
inline bool Writable(int a) {
  return a == kCommand || (a >= kAlphaTarget && a <= kBetaTarget + 1) || (a >= kFirstSim && a <= kLastKnob) ||
         (a >= kRefuseMoves && a <= kLastCommandKnob) || a == kBitErrorPpb;
}

}  // namespace standcal::sim::reg
