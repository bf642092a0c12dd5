// The CSV pieces of the DSE results file (internal to profiles/src/dse), defined in results_row.cpp
// and shared with the file's reading, appending and merging in results_file.cpp.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "slamadapt/profiles/dse.hpp"

namespace slamadapt::profiles::detail {

/// The columns every results file starts with, in order.
const std::vector<std::string>& fixed_columns();
/// Splits one CSV line (RFC 4180 quoting, no embedded newlines). Returns false if a quote is open.
bool split_csv(const std::string& line, std::vector<std::string>& fields);
/// The header line (no newline) of these column names.
std::string join_header(const std::vector<std::string>& header);
/// The integer in a field of `column` (DseError naming the column otherwise).
std::int64_t parse_int(const std::string& text, const std::string& column);
/// The record in the fields of one row read with `header` (DseError on a bad field).
SampleRecord parse_row(const std::vector<std::string>& fields,
                       const std::vector<std::string>& header,
                       const std::vector<slam::ParamDescription>& descriptions);

}  // namespace slamadapt::profiles::detail
