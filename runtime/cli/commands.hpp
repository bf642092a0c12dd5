// Sub-commands of the `slamadapt` program. Each lives in its own file under runtime/cli/ and adds
// itself to the app with add_<name>_command(app); main.cpp lists them. A command reports bad input
// by throwing (std::exception); main prints "slamadapt: <reason>" on one line and exits non-zero.
#pragma once

#include <CLI/CLI.hpp>

namespace slamadapt::cli {

/// `slamadapt divergence`: per-frame divergence CSV (cmd_divergence.cpp).
void add_divergence_command(CLI::App& app);

/// `slamadapt cmd`: send a command to a running runtime over DDS (cmd_cmd.cpp).
void add_cmd_command(CLI::App& app);

/// `slamadapt echo`: subscribe to a runtime's DDS topics, print JSON lines (cmd_echo.cpp).
void add_echo_command(CLI::App& app);

/// `slamadapt eval`: ATE and RPE of a TUM trajectory against ground truth (cmd_eval.cpp).
void add_eval_command(CLI::App& app);

/// `slamadapt run`: a source through the runtime into SLAM, with outputs (cmd_run.cpp).
void add_run_command(CLI::App& app);

/// `slamadapt difficulty`: divergence statistics of a sequence, Table I (cmd_difficulty.cpp).
void add_difficulty_command(CLI::App& app);

/// `slamadapt dse`, `dse-merge`, `dse-report` (+ internal `dse-worker`) (cmd_dse.cpp).
void add_dse_command(CLI::App& app);
void add_make_profiles_command(CLI::App& app);

/// `slamadapt record`: save any source as a TUM RGB-D folder (cmd_record.cpp).
void add_record_command(CLI::App& app);

/// `slamadapt active-sim`: closed-loop active SLAM, Algorithm 1 vs random walk (cmd_active_sim.cpp).
void add_active_sim_command(CLI::App& app);

/// `slamadapt gate-eval`: the gate against every throttle phase, at budgets (cmd_gate_eval.cpp).
void add_gate_eval_command(CLI::App& app);


}  // namespace slamadapt::cli
