// `slamadapt divergence`: per-frame information divergence of a recorded sequence (or of two image
// pairs) as CSV, `timestamp,delta_i,delta_d` plus the requested variant columns.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.hpp"
#include "number_option.hpp"
#include "slamadapt/base/output_file.hpp"
#include "slamadapt/runtime/divergence/divergence.hpp"
#include "slamadapt/runtime/sources/interrupt_watcher.hpp"
#include "slamadapt/runtime/sources/opencv_frame.hpp"
#include "slamadapt/runtime/sources/sources.hpp"
#include "stop_signals.hpp"

namespace slamadapt::cli {
namespace {

using runtime::Divergence;
using runtime::DivergenceEngine;
using runtime::DivergenceOptions;
using runtime::DivergenceStatus;
using slamadapt::Frame;
using runtime::FrameSignature;
using runtime::Measure;

struct DivergenceArgs {
  std::string source;
  std::vector<std::string> pair;
  int skip = 1;
  std::string measures;
  std::string output;
  std::string intrinsics = "auto";
  double depth_scale = 5000.0;
  DivergenceOptions options;
  std::string exposure_mode = "mean-std";
};

std::vector<Measure> parse_variants(const std::string& list) {
  std::vector<Measure> out;
  std::stringstream ss(list);
  std::string name;
  while (std::getline(ss, name, ',')) {
    if (name.empty()) continue;
    const auto m = runtime::parse_measure(name);
    if (!m || *m == Measure::kIntensityKl || *m == Measure::kDepthKl) {
      throw std::invalid_argument("--measures: unknown measure '" + name +
                                  "' (choose from emd, windowed, exposure, photometric, geometric, flow, align)");
    }
    out.push_back(*m);
  }
  return out;
}

/// Loads one RGB + depth pair as a Frame (grey by BT.601 weights, depth in metres).
Frame load_pair(const std::string& rgb_path,
                const std::string& depth_path,
                double depth_scale,
                const slamadapt::Intrinsics& intrinsics) {
  std::vector<unsigned char> buffer;
  cv::Mat bgr, depth;
  if (std::string why = runtime::read_image_file(rgb_path, cv::IMREAD_COLOR, bgr, buffer);
      !why.empty()) {
    throw std::runtime_error(why);
  }
  if (std::string why = runtime::read_image_file(
          depth_path, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR, depth, buffer);
      !why.empty()) {
    throw std::runtime_error(why);
  }
  if (depth.type() != CV_16UC1) {
    throw std::runtime_error(
        depth_path + ": depth must be a 16-bit single-channel image (TUM: metres = value / " +
        std::to_string(int(depth_scale)) + "), got OpenCV type " + std::to_string(depth.type()));
  }
  if (depth.size() != bgr.size()) {
    throw std::runtime_error(depth_path + ": depth is " + std::to_string(depth.cols) + "x" +
                             std::to_string(depth.rows) + " but " + rgb_path + " is " +
                             std::to_string(bgr.cols) + "x" + std::to_string(bgr.rows));
  }
  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  Frame f;
  f.intensity.resize(grey.cols, grey.rows);
  f.depth_m.resize(depth.cols, depth.rows);
  for (int v = 0; v < grey.rows; ++v) {
    const auto* g = grey.ptr<std::uint8_t>(v);
    const auto* d = depth.ptr<std::uint16_t>(v);
    for (int u = 0; u < grey.cols; ++u) {
      f.intensity(u, v) = g[u];
      f.depth_m(u, v) = float(d[u] / depth_scale);
    }
  }
  f.intrinsics = intrinsics.scaled(double(grey.cols) / 640.0);
  // A TUM file name is its timestamp; anything else gets 0.
  try {
    f.t_s = std::stod(std::filesystem::path(rgb_path).stem().string());
  } catch (const std::exception&) {
    f.t_s = 0.0;
  }
  return f;
}

void print_header(std::FILE* out, const std::vector<Measure>& variants) {
  std::fprintf(out, "timestamp,delta_i,delta_d");
  for (Measure m : variants) std::fprintf(out, ",%s", std::string(runtime::to_string(m)).c_str());
  std::fprintf(out, "\n");
}

/// delta_d is empty when either frame has too few depth normals
/// (DivergenceOptions::min_valid_normals).
void print_row(std::FILE* out,
               double t_s,
               const Divergence& d,
               const std::vector<Measure>& variants) {
  std::fprintf(out, "%.6f,%.8g,", t_s, d.intensity);
  if (d.depth_valid) std::fprintf(out, "%.8g", d.depth);
  for (Measure m : variants) std::fprintf(out, ",%.8g", d.value(m).value_or(0.0));
  std::fprintf(out, "\n");
}

using OutputStream = std::unique_ptr<std::FILE, int (*)(std::FILE*)>;

/// Flushes and closes the CSV (the -o file, or stdout when `file` is empty), naming it when a
/// write or the close failed.
void finish_output(OutputStream& file, const std::string& path) {
  if (file) {
    finish_stream(file.release(), path, true);
  } else {
    finish_stream(stdout, "stdout", false);
  }
}

/// Throws naming `what` unless `s` is kOk.
void check_status(DivergenceStatus s, const std::string& what) {
  if (s != DivergenceStatus::kOk) {
    throw std::runtime_error(what + ": " + std::string(runtime::describe(s)));
  }
}

/// `--pair RGB1 DEPTH1 RGB2 DEPTH2`: one row, the second pair against the first.
void print_pair_divergence(const DivergenceArgs& a, const DivergenceEngine& engine,
                           const std::vector<Measure>& variants, std::FILE* out) {
  slamadapt::Intrinsics k;
  if (a.intrinsics != "auto") {
    const auto preset = runtime::parse_intrinsics_preset(a.intrinsics);
    if (!preset)
      throw std::invalid_argument("--intrinsics: unknown preset '" + a.intrinsics + "'");
    k = runtime::calibration_of(*preset).intrinsics;
  }
  const Frame reference = load_pair(a.pair[0], a.pair[1], a.depth_scale, k);
  const Frame current = load_pair(a.pair[2], a.pair[3], a.depth_scale, k);
  print_header(out, variants);
  FrameSignature sr, sc;
  check_status(engine.compute_signature(reference, sr), a.pair[0]);
  check_status(engine.compute_signature(current, sc), a.pair[2]);
  const Divergence d = engine.divergence(sc, sr);
  check_status(d.status, a.pair[2] + " against " + a.pair[0]);
  print_row(out, current.t_s, d, variants);
}

/// A source, e.g. `slamadapt divergence tum:/data/fr1_rpy [--skip K] [--measures emd,windowed]`:
/// each row compares frame t with frame t-K (K = --skip, default 1); `timestamp` is frame t's.
void print_source_divergence(const DivergenceArgs& a, const DivergenceEngine& engine,
                             const std::vector<Measure>& variants, std::FILE* out) {
  runtime::SourceOptions so;
  so.load_colour = false;
  if (a.intrinsics != "auto") {
    const auto preset = runtime::parse_intrinsics_preset(a.intrinsics);
    if (!preset) throw std::invalid_argument("--intrinsics: unknown preset '" + a.intrinsics + "'");
    so.intrinsics = *preset;
  }
  auto source = runtime::open_source(a.source, so);
  print_header(out, variants);
  // Ring of the last skip + 1 signatures: slot i % (skip + 1) holds frame i.
  std::vector<FrameSignature> ring(size_t(a.skip) + 1);
  Frame frame;
  std::int64_t index = 0;
  const StopSignals stop;  // Ctrl-C / SIGTERM end the table after a whole row
  const runtime::InterruptWatcher watcher(*source, &stop.flag());
  while (!stop.flag().load()) {
    const runtime::PullResult r = source->next(frame);
    if (r.status == runtime::PullStatus::kEnd) break;
    if (r.status == runtime::PullStatus::kFailed) throw std::runtime_error(r.reason);
    if (r.status == runtime::PullStatus::kSkipped) {
      std::fprintf(stderr, "slamadapt divergence: skipped a frame: %s\n", r.reason.c_str());
      continue;
    }
    FrameSignature& current = ring[size_t(index) % ring.size()];
    check_status(engine.compute_signature(frame, current),
                 "frame " + std::to_string(index) + " (t = " + std::to_string(frame.t_s) + ")");
    if (index >= a.skip) {
      const FrameSignature& reference = ring[size_t(index - a.skip) % ring.size()];
      const Divergence d = engine.divergence(current, reference);
      check_status(d.status, "frame " + std::to_string(index));
      print_row(out, frame.t_s, d, variants);
    }
    ++index;
  }
}

void run(DivergenceArgs& a) {
  if (a.pair.empty() == a.source.empty()) {
    throw std::invalid_argument(
        "give either a SOURCE (e.g. tum:PATH) or --pair RGB1 DEPTH1 RGB2 DEPTH2");
  }
  if (a.exposure_mode == "mean") {
    a.options.exposure_mode = runtime::ExposureNormalisation::kMean;
  } else if (a.exposure_mode == "mean-std") {
    a.options.exposure_mode = runtime::ExposureNormalisation::kMeanStd;
  } else {
    throw std::invalid_argument("--exposure-mode must be 'mean' or 'mean-std' (got '" +
                                a.exposure_mode + "')");
  }
  const std::vector<Measure> variants = parse_variants(a.measures);
  a.options.measures = {Measure::kIntensityKl, Measure::kDepthKl};
  for (Measure m : variants) a.options.measures.add(m);
  a.options.validate();
  const DivergenceEngine engine(a.options);

  std::FILE* out = stdout;
  OutputStream file(nullptr, &std::fclose);
  if (!a.output.empty()) {
    file.reset(std::fopen(a.output.c_str(), "w"));
    if (!file) throw std::runtime_error(a.output + ": cannot open for writing");
    out = file.get();
  }
  // Line-buffered: each row reaches the file in one write, so even a killed run leaves whole rows.
  std::setvbuf(out, nullptr, _IOLBF, 0);
  if (!a.pair.empty()) {
    print_pair_divergence(a, engine, variants, out);
  } else {
    print_source_divergence(a, engine, variants, out);
  }
  finish_output(file, a.output);
}

}  // namespace

void add_divergence_command(CLI::App& app) {
  auto args = std::make_shared<DivergenceArgs>();
  CLI::App* cmd = app.add_subcommand(
      "divergence",
      "Information divergence between frames as CSV: timestamp,delta_i,delta_d[,variants]");
  cmd->add_option("source",
                  args->source,
                  "Frame source, e.g. tum:PATH (a plain folder is read as a TUM folder)");
  cmd->add_option(
         "--pair", args->pair, "Two RGB-D pairs: RGB1 DEPTH1 RGB2 DEPTH2 (delta of 2 vs 1)")
      ->expected(4);
  add_number(cmd, "--skip", args->skip, NumberRule::integer_from(1), "Compare frame t with frame t-K");
  cmd->add_option("--measures",
                  args->measures,
                  "Extra columns, comma-separated: emd (grey levels), windowed, exposure");
  cmd->add_option("-o,--out,--output", args->output,
                  "Write the CSV here instead of stdout (--output: old spelling)")
      ->default_str("stdout");
  cmd->add_option("--intrinsics",
                  args->intrinsics,
                  "Intrinsics preset: auto, tum, freiburg1, freiburg2, freiburg3, icl");
  add_number(cmd, "--depth-scale", args->depth_scale, NumberRule::positive(),
             "--pair only: depth units per metre");
  add_number(cmd, "--smoothing", args->options.intensity_smoothing, NumberRule::positive(),
             "Pseudo-count per grey-level bin");
  add_number(cmd, "--depth-smoothing", args->options.depth_smoothing, NumberRule::positive(),
             "Pseudo-weight per sphere bin");
  add_number(cmd, "--rings", args->options.sphere_rings, NumberRule::integer_in(2, 64),
             "Sphere rings N");
  add_number(cmd, "--alpha", args->options.influence_angle_rad, NumberRule::in(0.0, M_PI / 2),
             "Influence angle in radians (0 = pi/N)");
  add_number(cmd, "--stride", args->options.normal_stride_px, NumberRule::integer_from(1),
             "Compute normals on every K-th pixel in x and y");
  add_number(cmd, "--max-depth-jump", args->options.max_relative_depth_jump,
             NumberRule::positive(), "Relative depth jump that ends a surface");
  add_number(cmd, "--windows-x", args->options.window_cols, NumberRule::integer_from(1),
             "Windowed measure: columns");
  add_number(cmd, "--windows-y", args->options.window_rows, NumberRule::integer_from(1),
             "Windowed measure: rows");
  cmd->add_option(
         "--exposure-mode", args->exposure_mode, "Exposure normalisation: mean or mean-std")
      ->capture_default_str();
  cmd->callback([args] { run(*args); });
}

}  // namespace slamadapt::cli
