#pragma once
// PX4 ULog reader ("ULog File Format", PX4 developer guide): the header, the definitions section
// (flag bits 'B', formats 'F' with nested types and padding fields, info 'I'/'M', parameters 'P',
// default parameters 'Q') and the data section (subscriptions 'A' with their multi_id, data 'D',
// unsubscriptions 'R', logged strings 'L'/'C', sync 'S', dropouts 'O', appended data).
//
// Each topic instance becomes a LogSeries: its `timestamp` field (µs since boot) as time and every
// numeric field as a column (arrays as "name[i]", nested types as "name[i].field"; char arrays and
// "_padding" fields are left out; bool as 0/1). A last message cut by the end of the file (a log
// ended by power-off) is dropped with a warning and FlightLog::truncated set; anything else that
// does not follow the format is refused with an InputError naming the byte offset. No size field
// from the file is trusted: every one is checked against the bytes that remain.

#include <cstdint>
#include <span>
#include <string>

#include "magcal/io/flight_log.h"

namespace magcal::io {

/// True if `head` starts with the ULog magic "ULog" 0x01 0x12 0x35.
bool IsULog(std::span<const std::uint8_t> head);

/// Parses a whole ULog image. `name` (a file name) prefixes error messages.
/// Throws InputError for a file that is not ULog or is corrupt.
FlightLog ParseULog(std::span<const std::uint8_t> bytes, const std::string& name);

}  // namespace magcal::io
