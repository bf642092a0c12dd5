#include "slamadapt/profiles/profile_loader.hpp"

#include <algorithm>
#include <cstdlib>
#include <system_error>

namespace slamadapt::profiles {

namespace fs = std::filesystem;

std::vector<fs::path> shipped_profile_dirs() {
  std::vector<fs::path> dirs;
  if (const char* env = std::getenv("SLAMADAPT_PROFILES_DIR"); env && *env) dirs.emplace_back(env);
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    dirs.push_back(exe.parent_path().parent_path() / "share" / "slamadapt" / "profiles");
    fs::path p = exe.parent_path();
    for (int i = 0; i < 6 && !p.empty() && p != p.root_path(); ++i, p = p.parent_path()) {
      dirs.push_back(p / "profiles" / "shipped");
    }
  }
  dirs.push_back(fs::current_path(ec) / "profiles" / "shipped");
  return dirs;
}

int provenance_match(const std::string& dataset, const std::string& source_text) {
  // A playlist matches as its first part does ("concat:tum:A,tum:B" as "tum:A").
  std::string source = source_text;
  if (source.rfind("concat:", 0) == 0) source = source.substr(7, source.find(',') - 7);
  const std::string scheme = source.substr(0, source.find(':') + 1);
  if (scheme.empty() || dataset.compare(0, scheme.size(), scheme) != 0) return 0;
  const std::string target = source.substr(0, source.find_first_of("?/", scheme.size()));
  return dataset.compare(0, target.size(), target) == 0 ? 2 : 1;
}

LoadedProfiles load_profiles(const std::string& spec, const PipelineInfo& pipeline,
                             const std::string& source, const CameraInfo& camera) {
  LoadedProfiles out;
  if (spec == "none") {
    out.from = "none (--profiles none)";
    return out;
  }
  std::error_code ec;
  if (const char* env = std::getenv("SLAMADAPT_PROFILES_DIR");
      spec.empty() && env != nullptr && *env != '\0' && !fs::is_directory(env, ec)) {
    throw std::invalid_argument(std::string("SLAMADAPT_PROFILES_DIR=") + env +
                                ": no such folder (unset it for the shipped profiles)");
  }
  if (!spec.empty() && !fs::is_directory(spec, ec)) {
    const ProfileFile f = load_profile_file_or_throw(spec, &pipeline, &out.warnings);
    out.profiles = f.profiles;
    out.divergence = f.divergence;
    out.run = f.run;
    out.camera = f.camera;
    out.difficulty = f.difficulty;
    out.from = spec;
    return out;
  }
  const std::vector<fs::path> dirs =
      spec.empty() ? shipped_profile_dirs() : std::vector<fs::path>{spec};
  for (const auto& dir : dirs) {
    if (!fs::is_directory(dir, ec)) continue;
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      if (e.path().extension() == ".yaml" || e.path().extension() == ".yml") {
        files.push_back(e.path());
      }
    }
    std::sort(files.begin(), files.end());
    int best_match = -1;
    std::vector<std::string> unfit;
    std::vector<Diagnostic> passed_over;  // broken files of this folder, said whatever is picked
    for (const auto& f : files) {
      LoadResult r = load_profile_file(f.string(), &pipeline);
      if (!r.ok()) {  // another pipeline's file: the next; broken: said, then the next
        const LoadResult any = load_profile_file(f.string(), nullptr);
        if (any.ok() && any.file->pipeline != pipeline.name) continue;
        Diagnostic d;
        d.severity = Diagnostic::Severity::kWarning;
        d.file = f.string();
        const std::string report = r.report();
        d.message = "not used: " + report.substr(0, report.find('\n'));
        passed_over.push_back(std::move(d));
        continue;
      }
      // A file made for another camera is not picked for this one.
      if (!camera.empty() && !r.file->camera.empty() &&
          !camera_mismatch(r.file->camera, camera, f.string()).empty()) {
        unfit.push_back(f.filename().string() + " (" + r.file->camera.describe() + ")");
        continue;
      }
      const int match = provenance_match(r.file->provenance.dataset, source);
      if (match <= best_match) continue;
      best_match = match;
      out.profiles = r.file->profiles;
      out.divergence = r.file->divergence;
      out.run = r.file->run;
      out.camera = r.file->camera;
      out.difficulty = r.file->difficulty;
      out.warnings.clear();
      for (auto& d : r.diagnostics) out.warnings.push_back(std::move(d));
      out.from = f.string();
    }
    if (best_match >= 0) {
      out.warnings.insert(out.warnings.end(), passed_over.begin(), passed_over.end());
      return out;
    }
    if (!unfit.empty()) {
      out.from = "none fits this camera (" + camera.describe() + ") in " + dir.string() + ": ";
      for (std::size_t i = 0; i < unfit.size(); ++i) out.from += (i ? ", " : "") + unfit[i];
      return out;
    }
    if (!spec.empty()) {  // the user's folder holds no file for this pipeline: refused
      std::string why = "--profiles " + spec + ": no profile file for pipeline '" +
                        pipeline.name + "' in it";
      for (const Diagnostic& d : passed_over) why += "\n  " + d.file + ": " + d.message;
      throw std::invalid_argument(why);
    }
  }
  out.from = "none found for pipeline '" + pipeline.name +
             "' (looked in $SLAMADAPT_PROFILES_DIR, share/slamadapt/profiles, profiles/shipped)";
  return out;
}

}  // namespace slamadapt::profiles
