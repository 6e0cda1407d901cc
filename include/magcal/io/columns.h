#pragma once
// Which CSV columns hold the field and the time: the user's names, or detected from common ones.

#include <array>
#include <string>
#include <vector>

namespace magcal::io {

/// Field column triples tried, in order, when the user names none (case-insensitive; a field
/// unit may follow as a suffix, _nT, _uT, _mG, _G, _counts, or in brackets, "MAG_X [uT]",
/// "mag_x (uT)"): bx,by,bz; mag_x,mag_y,mag_z; b_x,b_y,b_z; magx,magy,magz; mx,my,mz; x,y,z.
const std::vector<std::array<std::string, 3>>& DefaultFieldColumnNames();
/// Time columns tried, in order: unix_s, time_s, time, t, timestamp, time_utc, utc, datetime,
/// date, then the autopilot logs' clocks (units from the name, see time_column.h): time_us,
/// time_ms, timeus (ArduPilot TimeUS), timems, time_usec, time_boot_ms, timestamp_us.
const std::vector<std::string>& DefaultTimeColumnNames();
/// The default time column names as a list for messages ("unix_s, time_s, ...").
std::string TimeColumnNamesText();

/// The indices of the field columns in `header`: the three `requested` names if given (all three
/// required), else the first default triple present. Throws InputError (naming `source` and the
/// header) if none is found.
std::array<int, 3> FindFieldColumns(const std::vector<std::string>& header,
                                    const std::vector<std::string>& requested,
                                    const std::string& source);
/// The time column: `requested` if not empty (required), else the first default present, else -1.
int FindTimeColumn(const std::vector<std::string>& header, const std::string& requested,
                   const std::string& source);
/// The column of telemetry channel `name`: FindName, else, for a name without a unit, the one
/// column that is the name with a unit ("i_px" finds "i_px_A", "i_px [A]"); -1 if none (or
/// several: never a guess).
int FindChannelColumn(const std::vector<std::string>& header, const std::string& name);
/// Index of `name` in `header` ignoring case and blanks; -1 if absent.
int FindName(const std::vector<std::string>& header, const std::string& name);

}  // namespace magcal::io
