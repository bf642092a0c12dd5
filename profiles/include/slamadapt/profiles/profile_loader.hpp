// Finding and loading the profiles a run uses: a given profile file, a folder of them, or the
// shipped files (the public path from "a Pareto profile file" to runtime profiles).
//
//   const slam::PipelineInfo ... ;
//   profiles::LoadedProfiles loaded = profiles::load_profiles("", {p->name(), p->describe_params()},
//                                                             "tum:/data/fr1_rpy");
//   runtime::Runtime rt(options, std::move(p), loaded.profiles);
//
// Shipped files are searched in: $SLAMADAPT_PROFILES_DIR, <prefix>/share/slamadapt/profiles next to
// the running program (an installed copy; a build tree holds the same copy, made by the build, so
// build/<preset>/runtime/slamadapt finds them from any working directory), profiles/shipped of a
// source tree above the program's folder, and profiles/shipped below the working directory. In a folder, the file for the pipeline
// whose provenance matches the source best is taken (same dataset kind and target, then same
// scheme); ties go to the first by name.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "slamadapt/profiles/profile_file.hpp"

namespace slamadapt::profiles {

struct LoadedProfiles {
  std::vector<Profile> profiles;      ///< empty: none found, or "none" was asked for
  std::string from;                   ///< the file loaded, or why none was
  DivergenceInfo divergence;          ///< how the file's bounds were measured (empty when none)
  RunSettings run;                    ///< the file's run settings (empty when none)
  CameraInfo camera;                  ///< the camera the file was made for (empty when not said)
  DifficultyInfo difficulty;          ///< the recording's difficulty (empty when not said)
  std::vector<Diagnostic> warnings;   ///< the loaded file's warnings
};

/// Folders searched for shipped profile files, in order (see the top of this file).
[[nodiscard]] std::vector<std::filesystem::path> shipped_profile_dirs();

/// 2 when a profile file measured on `dataset` suits `source` exactly ("synthetic:handheld" for
/// "synthetic:handheld?frames=90"), 1 for the same scheme ("tum:"), 0 otherwise. A playlist
/// ("concat:tum:A,tum:B") matches as its first part.
[[nodiscard]] int provenance_match(const std::string& dataset, const std::string& source);

/// `spec`: "none" (no profiles), a profile file (loaded or ProfileFileError with every problem),
/// a folder (the best file in it for `pipeline` and `source`), or "" (the shipped files). A folder
/// given in `spec` without a usable file throws std::invalid_argument naming each file not used;
/// the shipped folders without one give no profiles and say so in `from`. Broken files passed over
/// are in `warnings` (another pipeline's files are passed over without a word).
/// SLAMADAPT_PROFILES_DIR set to what is not a folder throws std::invalid_argument.
/// When the file is picked from a folder, a file whose camera section does not fit `camera` (not
/// empty) is passed over; when none fits, no profiles, and `from` says so naming the files.
[[nodiscard]] LoadedProfiles load_profiles(const std::string& spec, const PipelineInfo& pipeline,
                                           const std::string& source = "",
                                           const CameraInfo& camera = {});

}  // namespace slamadapt::profiles
