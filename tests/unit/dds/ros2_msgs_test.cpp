// The ROS 2 interface package (docs/dds/ros2/slamadapt_msgs, installed under
// share/slamadapt/ros2) against the IDL the bridge is compiled from: every message, field for
// field, in order, with the type rosidl maps to that IDL type. A field added to one and not the
// other, renamed, reordered or retyped fails here (rmw_cyclonedds would then read garbage).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace {

namespace fs = std::filesystem;
using Fields = std::vector<std::pair<std::string, std::string>>;  // (type, name)

const fs::path kSource = SLAMADAPT_SOURCE_DIR;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  EXPECT_TRUE(in) << "cannot read " << p;
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The fields of `struct <name>_ { ... };` in an IDL file, comments removed, types as rosidl
/// writes them in a .msg file.
Fields idl_fields(const std::string& idl, const std::string& name) {
  const std::string no_comments = std::regex_replace(idl, std::regex("//[^\n]*"), "");
  std::smatch m;
  const std::regex body("struct " + name + "_ \\{([^}]*)\\}");
  if (!std::regex_search(no_comments, m, body)) return {};
  static const std::map<std::string, std::string> to_msg = {
      {"double", "float64"}, {"float", "float32"},   {"boolean", "bool"},
      {"string", "string"},  {"int64", "int64"},     {"uint64", "uint64"},
      {"int32", "int32"},    {"uint32", "uint32"},   {"uint8", "uint8"},
      {"std_msgs::msg::dds_::Header_", "std_msgs/Header"}};
  Fields fields;
  std::stringstream lines(m[1].str());
  for (std::string line; std::getline(lines, line, ';');) {
    std::stringstream words(line);
    std::string type, field;
    if (!(words >> type >> field)) continue;
    const auto it = to_msg.find(type);
    fields.emplace_back(it != to_msg.end() ? it->second : "?" + type, field);
  }
  return fields;
}

/// The fields of a .msg file (comments and constants skipped).
Fields msg_fields(const std::string& msg) {
  Fields fields;
  std::stringstream lines(msg);
  for (std::string line; std::getline(lines, line);) {
    line = line.substr(0, line.find('#'));
    if (line.find('=') != std::string::npos) continue;  // a constant
    std::stringstream words(line);
    std::string type, field;
    if (words >> type >> field) fields.emplace_back(type, field);
  }
  return fields;
}

TEST(Ros2Msgs, EveryMessageMatchesTheIdlFieldForField) {
  const std::string idl = slurp(kSource / "idl" / "slamadapt_msgs.idl");
  const fs::path package = kSource / "docs" / "dds" / "ros2" / "slamadapt_msgs";
  const std::string cmake = slurp(package / "CMakeLists.txt");
  for (const char* name : {"State", "AdaptationEvent", "FrameDecision", "Command"}) {
    const Fields from_idl = idl_fields(idl, name);
    ASSERT_FALSE(from_idl.empty()) << name << ": no struct " << name << "_ in the IDL";
    const Fields from_msg = msg_fields(slurp(package / "msg" / (std::string(name) + ".msg")));
    ASSERT_EQ(from_msg.size(), from_idl.size()) << name << ": field count differs";
    for (std::size_t k = 0; k < from_idl.size(); ++k) {
      EXPECT_EQ(from_msg[k], from_idl[k]) << name << " field " << k;
    }
    EXPECT_NE(cmake.find("msg/" + std::string(name) + ".msg"), std::string::npos)
        << name << ".msg is not in the package's rosidl_generate_interfaces";
  }
}

TEST(Ros2Msgs, TheComparisonSeesADifference) {
  // The parser itself: a retyped and a renamed field are told apart from the IDL's.
  const std::string idl = "struct X_ {\n  double a; // c\n  uint64 b;\n};";
  EXPECT_EQ(idl_fields(idl, "X"), (Fields{{"float64", "a"}, {"uint64", "b"}}));
  EXPECT_NE(msg_fields("float32 a\nuint64 b\n"), idl_fields(idl, "X"));
  EXPECT_NE(msg_fields("float64 a\nuint64 c\n"), idl_fields(idl, "X"));
  EXPECT_EQ(msg_fields("# comment\nuint8 K=3\nfloat64 a\nuint64 b # unit\n"), idl_fields(idl, "X"));
}

}  // namespace
