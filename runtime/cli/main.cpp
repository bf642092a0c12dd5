// The `slamadapt` program: one binary, one sub-command per job (see `slamadapt --help`).
#include <cstdio>
#include <exception>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"slamadapt: run-time adaptation middleware for embedded RGB-D SLAM"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "slamadapt 0.1.0");
  slamadapt::cli::add_divergence_command(app);
  slamadapt::cli::add_echo_command(app);
  slamadapt::cli::add_cmd_command(app);
  slamadapt::cli::add_eval_command(app);
  slamadapt::cli::add_run_command(app);
  slamadapt::cli::add_difficulty_command(app);
  slamadapt::cli::add_dse_command(app);
  slamadapt::cli::add_record_command(app);
  slamadapt::cli::add_active_sim_command(app);
  slamadapt::cli::add_gate_eval_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "slamadapt: %s\n", e.what());
    return 1;
  }
  return 0;
}
