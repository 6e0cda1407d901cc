#pragma once
// ArduPilot DataFlash (.bin) reader, from the format ArduPilot publishes in its LogStructure
// definitions: every message starts with 0xA3 0x95 and a type byte; FMT messages (type 128)
// describe each type's length, name, format characters and field labels; FMTU, UNIT and MULT
// messages (newer logs) give each field's unit and multiplier.
//
// Format characters and what a column holds (the scaled types are applied):
//   b int8  B uint8  h int16  H uint16  i int32  I uint32  q int64  Q uint64  f float  d double
//   M uint8 (flight mode)   c int16 × 0.01   C uint16 × 0.01   e int32 × 0.01   E uint32 × 0.01
//   L int32 × 1e-7 (degrees of latitude/longitude)   a int16[32] (columns "Name[0]".."Name[31]")
//   n char[4], N char[16], Z char[64]: text, not a column (PARM names, MSG text are read).
// The time is TimeUS (µs since boot) or, in old logs, TimeMS × 1000; the instance is the field
// labelled `I` (or marked '#' in FMTU). PARM gives the parameters, MSG the text messages. FMTU
// multipliers are reported as units, never applied (they describe the stored integer, which the
// scaled types already convert). A last message cut by the end of the file is dropped with a
// warning; an unknown message type or a missing header is refused with the byte offset.

#include <cstdint>
#include <span>
#include <string>

#include "magcal/io/flight_log.h"

namespace magcal::io {

/// True if `head` starts with a DataFlash header 0xA3 0x95 and the FMT type 128.
bool IsDataFlash(std::span<const std::uint8_t> head);

/// Parses a whole DataFlash image. `name` (a file name) prefixes error messages.
/// Throws InputError for a file that is not DataFlash or is corrupt.
FlightLog ParseDataFlash(std::span<const std::uint8_t> bytes, const std::string& name);

}  // namespace magcal::io
