// Figure 7 of the paper: the 49 predicted views of one planning step with their divergence.
#include <algorithm>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "slamadapt/runtime/lab/active_sim.hpp"

namespace slamadapt::runtime {

void write_prediction_panel(const std::string& png_path, const PredictionPanel& panel) {
  namespace pol = slamadapt::policies;
  int tw = 160, th = 120;
  for (const IntensityImage& im : panel.images) {
    if (!im.empty()) {
      tw = im.width;
      th = im.height;
      break;
    }
  }
  const int src_w = tw, src_h = th;
  const int zoom = std::max(1, (160 + tw - 1) / tw);  // labels need ~160 px per tile
  tw *= zoom;
  th *= zoom;
  const int label_h = 30, margin = 4, header = 24, left = 70;
  const int cell_w = tw + 2 * margin, cell_h = th + label_h + 2 * margin;
  cv::Mat canvas(header + pol::kTranslationCount * cell_h,
                 left + pol::kRotationCount * cell_w,
                 CV_8UC3,
                 cv::Scalar(255, 255, 255));
  const auto font = cv::FONT_HERSHEY_SIMPLEX;
  char text[128];
  std::snprintf(text,
                sizeof text,
                "step %d: predictions of the 49 motions (rows translation, "
                "cols rotation)",
                panel.step);
  cv::putText(canvas, text, {4, 16}, font, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  for (int t = 0; t < pol::kTranslationCount; ++t) {
    cv::putText(canvas,
                std::string(pol::to_string(pol::Translation(t))),
                {4, header + t * cell_h + cell_h / 2},
                font,
                0.4,
                cv::Scalar(0, 0, 0),
                1,
                cv::LINE_AA);
  }
  for (int i = 0; i < pol::kCandidateCount; ++i) {
    const pol::Motion m = pol::Motion::from_index(i);
    const int x0 = left + int(m.rotation) * cell_w + margin;
    const int y0 = header + int(m.translation) * cell_h + margin;
    const IntensityImage& im = panel.images[std::size_t(i)];
    cv::Mat tile(th, tw, CV_8UC3, cv::Scalar(200, 200, 200));
    if (im.width == src_w && im.height == src_h) {
      const cv::Mat grey(src_h, src_w, CV_8UC1, const_cast<std::uint8_t*>(im.data()));
      cv::Mat big;
      cv::resize(grey, big, cv::Size(tw, th), 0, 0, cv::INTER_NEAREST);
      cv::cvtColor(big, tile, cv::COLOR_GRAY2BGR);
    }
    tile.copyTo(canvas(cv::Rect(x0, y0, tw, th)));
    const pol::CandidateState s = panel.plan.state[std::size_t(i)];
    const cv::Scalar frame_colour = s == pol::CandidateState::kChosen ? cv::Scalar(0, 200, 0)
                                    : s == pol::CandidateState::kEligible
                                        ? cv::Scalar(160, 160, 160)
                                        : cv::Scalar(0, 0, 220);
    cv::rectangle(canvas,
                  cv::Rect(x0 - 2, y0 - 2, tw + 4, th + 4),
                  frame_colour,
                  s == pol::CandidateState::kChosen ? 3 : 1);
    const pol::CandidatePrediction& p = panel.plan.prediction[std::size_t(i)];
    std::snprintf(text, sizeof text, "%s", pol::to_string(m).c_str());
    cv::putText(canvas, text, {x0, y0 + th + 11}, font, 0.33, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    std::snprintf(text,
                  sizeof text,
                  "dI %.3f dD %.3f v %.2f",
                  p.delta_intensity,
                  p.delta_depth,
                  p.valid_fraction);
    cv::putText(canvas, text, {x0, y0 + th + 24}, font, 0.3, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  if (!cv::imwrite(png_path, canvas)) {
    throw std::runtime_error("cannot write PNG '" + png_path + "'");
  }
}

}  // namespace slamadapt::runtime
