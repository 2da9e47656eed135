// limo summary RESULTS_DIR [--out FILE]
// The table of every run folder under RESULTS_DIR (scenario, pass, key metrics), printed and
// written as Markdown (default RESULTS_DIR/summary.md).
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include "harness/summary.hpp"
#include "verbs.hpp"

namespace limo::sim::app {

void register_summary(CLI::App& app) {
  auto dir = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("summary", "table of the run folders in a results folder");
  cmd->add_option("results", *dir, "folder holding run folders")->required();
  cmd->add_option("--out", *out, "Markdown file (default RESULTS/summary.md)");
  cmd->callback([dir, out] {
    std::string table;
    try {
      table = limo::sim::harness::summarize_runs(*dir);
    } catch (const std::exception& e) {
      std::cerr << "limo summary: " << e.what() << "\n";
      throw CLI::RuntimeError(kExitBadInput);
    }
    const std::filesystem::path file =
        out->empty() ? std::filesystem::path(*dir) / "summary.md" : std::filesystem::path(*out);
    std::ofstream f(file);
    f << "# Scenario suite\n\n" << table;
    if (!f) {
      std::cerr << "limo summary: " << file.string() << ": cannot write\n";
      throw CLI::RuntimeError(kExitBadInput);
    }
    std::cout << table << "(written to " << file.string() << ")\n";
  });
}

}  // namespace limo::sim::app
