// The `slamadapt` program: one binary, one sub-command per job (see `slamadapt --help`).
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <functional>
#include <iostream>
#include <string>
#include <utility>

#include "commands.hpp"

namespace {

/// `code`, or 1 when what the command printed did not all reach standard output (`difficulty >
/// /dev/full`, a closed pipe): a table that was lost is a failure, said on stderr.
int with_stdout_checked(int code) {
  std::cout.flush();
  if (std::fflush(stdout) != 0 || std::ferror(stdout) != 0 || std::cout.fail()) {
    std::fprintf(stderr, "slamadapt: standard output: write failed: %s\n", std::strerror(errno));
    return code == 0 ? 1 : code;
  }
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"slamadapt: run-time adaptation middleware for embedded RGB-D SLAM"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "slamadapt 0.1.0");
  // Every option shows its default in --help (options without one say what applies instead).
  app.option_defaults()->always_capture_default();
  slamadapt::cli::add_divergence_command(app);
  slamadapt::cli::add_echo_command(app);
  slamadapt::cli::add_cmd_command(app);
  slamadapt::cli::add_eval_command(app);
  slamadapt::cli::add_run_command(app);
  slamadapt::cli::add_difficulty_command(app);
  slamadapt::cli::add_dse_command(app);
  slamadapt::cli::add_make_profiles_command(app);
  slamadapt::cli::add_record_command(app);
  slamadapt::cli::add_active_sim_command(app);
  slamadapt::cli::add_gate_eval_command(app);
  // CLI11 would say "The following arguments were not expected"; name the sub-command instead.
  if (argc > 1 && argv[1][0] != '-') {
    std::string known;
    bool found = false;
    for (const CLI::App* sub : std::as_const(app).get_subcommands(std::function<bool(const CLI::App*)>{})) {
      found = found || sub->check_name(argv[1]);
      if (!sub->get_group().empty()) known.append(known.empty() ? "" : ", ").append(sub->get_name());
    }
    if (!found) {
      std::fprintf(stderr, "slamadapt: unknown sub-command '%s' (known: %s; see slamadapt --help)\n",
                   argv[1], known.c_str());
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return with_stdout_checked(app.exit(e));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "slamadapt: %s\n", e.what());
    return with_stdout_checked(1);
  }
  return with_stdout_checked(0);
}
