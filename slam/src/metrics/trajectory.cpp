// TUM trajectory reading and writing (see trajectory.hpp).
#include "slamadapt/slam/trajectory.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <istream>
#include <ostream>
#include <sstream>
#include <string_view>

#include "slamadapt/base/input_file.hpp"

namespace slamadapt::slam {
namespace {

constexpr std::array<const char*, 8> kFieldNames = {"timestamp", "tx", "ty", "tz",
                                                    "qx",        "qy", "qz", "qw"};

bool is_separator(char c) { return c == ' ' || c == '\t' || c == ',' || c == '\r'; }

std::string where(const std::string& source, std::size_t line) {
  return source + ":" + std::to_string(line) + ": ";
}

}  // namespace

Eigen::Isometry3d StampedPose::T_world_cam() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  if (has_orientation()) {
    T.linear() = q_world_cam.normalized().toRotationMatrix();
  }
  T.translation() = t_world_cam;
  return T;
}

StampedPose StampedPose::from_isometry(double t_s, const Eigen::Isometry3d& T_world_cam) {
  StampedPose pose;
  pose.t_s = t_s;
  pose.t_world_cam = T_world_cam.translation();
  pose.q_world_cam = Eigen::Quaterniond(T_world_cam.linear()).normalized();
  return pose;
}

Trajectory parse_tum_trajectory(std::istream& in, const std::string& source_name) {
  Trajectory trajectory;
  std::string line;
  std::size_t line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    std::string_view rest(line);
    std::size_t first = 0;
    while (first < rest.size() && is_separator(rest[first])) ++first;
    if (first == rest.size() || rest[first] == '#') continue;

    std::array<double, 8> values{};
    std::size_t count = 0;
    std::size_t pos = first;
    while (pos < rest.size()) {
      while (pos < rest.size() && is_separator(rest[pos])) ++pos;
      if (pos == rest.size()) break;
      std::size_t end = pos;
      while (end < rest.size() && !is_separator(rest[end])) ++end;
      const std::string_view field = rest.substr(pos, end - pos);
      // from_chars rejects a leading '+', which Python's float() (TUM's reader) accepts.
      const std::string_view digits =
          field.size() > 1 && field[0] == '+' && field[1] != '-' ? field.substr(1) : field;
      if (count == values.size()) {
        throw TrajectoryError(where(source_name, line_number) +
                              "more than 8 fields; expected 'timestamp tx ty tz qx qy qz qw'");
      }
      double value = 0.0;
      const char* field_end = digits.data() + digits.size();
      const auto [ptr, ec] = std::from_chars(digits.data(), field_end, value);
      if (ec != std::errc() || ptr != field_end) {
        throw TrajectoryError(where(source_name, line_number) + "field " +
                              std::to_string(count + 1) + " (" + kFieldNames[count] + ") '" +
                              std::string(field) + "' is not a number");
      }
      if (!std::isfinite(value)) {
        throw TrajectoryError(where(source_name, line_number) + "field " +
                              std::to_string(count + 1) + " (" + kFieldNames[count] +
                              ") is not finite");
      }
      values[count++] = value;
      pos = end;
    }
    if (count != values.size()) {
      throw TrajectoryError(where(source_name, line_number) + "expected 8 fields " +
                            "'timestamp tx ty tz qx qy qz qw', got " + std::to_string(count));
    }
    StampedPose pose;
    pose.t_s = values[0];
    pose.t_world_cam = {values[1], values[2], values[3]};
    pose.q_world_cam = Eigen::Quaterniond(values[7], values[4], values[5], values[6]);
    trajectory.push_back(pose);
  }
  return trajectory;
}

Trajectory read_tum_trajectory(const std::string& path) {
  std::string text;
  if (const std::string why = read_input_file(path, kMaxTextFileBytes, text); !why.empty()) {
    throw TrajectoryError(path + ": cannot open trajectory file: it " + why);
  }
  std::istringstream in(std::move(text));
  return parse_tum_trajectory(in, path);
}

void write_tum_trajectory(std::ostream& out, const Trajectory& trajectory,
                          const std::string& comment) {
  if (!comment.empty()) {
    out << "# " << comment << '\n';
  }
  // "%.6f" of a large stamp has hundreds of digits: a line that does not fit the buffer is
  // formatted again into one that does (a truncated line would merge with the next).
  std::string line(256, '\0');
  for (const StampedPose& p : trajectory) {
    const Eigen::Quaterniond& q = p.q_world_cam;
    const auto format = [&] {
      return std::snprintf(line.data(), line.size(), "%.6f %.9g %.9g %.9g %.9g %.9g %.9g %.9g\n",
                           p.t_s, p.t_world_cam.x(), p.t_world_cam.y(), p.t_world_cam.z(), q.x(),
                           q.y(), q.z(), q.w());
    };
    int length = format();
    if (length >= int(line.size())) {
      line.resize(std::size_t(length) + 1);
      length = format();
    }
    out.write(line.data(), length);
  }
}

void write_tum_trajectory(const std::string& path, const Trajectory& trajectory,
                          const std::string& comment) {
  std::ofstream out(path);
  if (!out) {
    throw TrajectoryError(path + ": cannot open for writing");
  }
  write_tum_trajectory(out, trajectory, comment);
  out.flush();
  if (!out) {
    throw TrajectoryError(path + ": write failed");
  }
}

}  // namespace slamadapt::slam
