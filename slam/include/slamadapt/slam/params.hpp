// Helpers for parameter sets: validation against a pipeline's ParamDescriptions, typed access,
// parsing from text and printing.
//
// Every pipeline (built-in or plugin), the profile loader, the DSE and the command line use these,
// so that a bad value gets the same message everywhere: it names the parameter, the value, and the
// rule (range with unit, or the list of choices). Validation reports every problem at once.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "slamadapt/slam/pipeline.hpp"

namespace slamadapt::slam {

/// The description named `name`, or nullptr.
[[nodiscard]] const ParamDescription* find_param(const std::vector<ParamDescription>& descriptions,
                                                 std::string_view name);

/// Every parameter at its default value.
[[nodiscard]] ParamSet default_params(const std::vector<ParamDescription>& descriptions);

/// Why `value` is not acceptable for `description` ("" when it is). Rules: kBool takes a bool;
/// kInt takes an integer in [min, max] (and, when `choices` is not empty, one of them); kReal takes
/// a finite real or an integer in [min, max]; kChoice takes one of `choices`.
[[nodiscard]] std::string check_param(const ParamDescription& description, const ParamValue& value);

/// Throws ParamError listing every unknown name and every bad value of `params` (one per line,
/// each naming the parameter and its range or choices). `context` (e.g. "kinfu") prefixes it.
void validate_params(const std::vector<ParamDescription>& descriptions, const ParamSet& params,
                     std::string_view context = {});

/// `base` with the entries of `update` replacing its own, after validating `update`; integers given
/// for kReal parameters are stored as reals. Throws ParamError (nothing merged) on any problem.
[[nodiscard]] ParamSet merge_params(const std::vector<ParamDescription>& descriptions,
                                    const ParamSet& base, const ParamSet& update,
                                    std::string_view context = {});

/// Parses `text` as a value of the described parameter ("true"/"false"/"1"/"0" for kBool, decimal
/// for kInt/kReal, the choice itself for kChoice) and checks it. Throws ParamError.
[[nodiscard]] ParamValue parse_param_value(const ParamDescription& description,
                                           std::string_view text);

/// Parses "name=value" against the descriptions. Throws ParamError.
[[nodiscard]] std::pair<std::string, ParamValue> parse_param_assignment(
    const std::vector<ParamDescription>& descriptions, std::string_view assignment);

/// The range or choices of a parameter for messages and help: "[0.005, 0.2] m", "one of {1, 2, 4,
/// 8}", "true|false".
[[nodiscard]] std::string describe_range(const ParamDescription& description);

[[nodiscard]] std::string to_string(const ParamValue& value);
[[nodiscard]] std::string to_string(ParamType type);
[[nodiscard]] std::string to_string(ApplyMode mode);
/// "name=value, name=value" in name order.
[[nodiscard]] std::string format_params(const ParamSet& params);

/// Typed reads of a set (after validation). Throw ParamError when missing or of another type;
/// get_real accepts an integer value.
[[nodiscard]] bool get_bool(const ParamSet& params, const std::string& name);
[[nodiscard]] std::int64_t get_int(const ParamSet& params, const std::string& name);
[[nodiscard]] double get_real(const ParamSet& params, const std::string& name);
[[nodiscard]] std::string get_choice(const ParamSet& params, const std::string& name);

}  // namespace slamadapt::slam
