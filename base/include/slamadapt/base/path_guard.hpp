// No output is written over or into an input: checked before a command opens anything for
// writing. An output (a folder a command writes into, or a file) may not be an input, lie inside
// an input folder, or hold an input (an input file or folder inside the output folder). Paths are
// compared after std::filesystem::weakly_canonical (symlinks, ".", ".."), so two spellings of one
// place are one place; a path that does not exist yet is compared by what it would be.
//
//   if (std::string why = output_overlaps_input(out_dir, inputs); !why.empty()) throw ...(why);
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace slamadapt {

/// "" when writing `output` cannot touch any of `inputs`; else one line naming the output, the
/// input and how they meet ("is", "is inside", "holds"). Empty input strings are ignored.
[[nodiscard]] std::string output_overlaps_input(const std::filesystem::path& output,
                                                const std::vector<std::string>& inputs);

}  // namespace slamadapt
