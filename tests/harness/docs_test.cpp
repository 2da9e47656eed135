// The documentation's examples are real: every ```yaml block of every Markdown file loads as
// what it claims to be (a scenario, a sweep, a track file), and every `limo run|export|view|
// sweep FILE ...` command line in a code block names an existing file whose --set / --seed
// options load. Key names of scenario files must stay stable; this test catches a renamed or
// removed key that a document still uses.
//
// A YAML block's first line may name its file (`# scenarios/hairpin_fast.yaml`, relative to
// the repository); the block is then written there in a scratch copy of scenarios/ and
// scenes/, so its relative paths (`base:`, `track.file`, a sweep's `scenario:`) resolve as in
// the repository. Unnamed blocks go next to their document. What a block is follows from
// where it lives: under scenarios/sweeps/ a sweep, under scenes/tracks/ a track, else a
// scenario.
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "harness/compare.hpp"
#include "harness/scenario.hpp"
#include "harness/sweep.hpp"
#include "limo/sim/world/track_io.hpp"

namespace fs = std::filesystem;
namespace h = limo::sim::harness;

namespace {

const fs::path kRepo = LIMO_SOURCE_DIR;

struct Block {
  fs::path doc;          ///< relative to the repository
  int line = 0;          ///< of the opening fence
  std::string language;  ///< "yaml", "sh", "" ...
  std::vector<std::string> lines;
};

/// Every Markdown file of the repository, but for build trees, results and hidden folders.
std::vector<fs::path> markdown_files() {
  std::vector<fs::path> out;
  for (auto it = fs::recursive_directory_iterator(kRepo); it != fs::recursive_directory_iterator();
       ++it) {
    const std::string name = it->path().filename().string();
    if (it->is_directory() && (name.starts_with(".") || name.starts_with("build") ||
                               name == "results" || name == "node_modules")) {
      it.disable_recursion_pending();
      continue;
    }
    if (it->is_regular_file() && it->path().extension() == ".md") {
      out.push_back(fs::relative(it->path(), kRepo));
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  const auto e = s.find_last_not_of(" \t\r");
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

/// Fenced code blocks (``` or ```lang, possibly indented; the indentation is removed).
std::vector<Block> code_blocks(const fs::path& doc) {
  std::ifstream in(kRepo / doc);
  std::vector<Block> out;
  std::optional<Block> open;
  std::size_t indent = 0;
  int n = 0;
  for (std::string line; std::getline(in, line);) {
    ++n;
    const std::string t = trim(line);
    if (t.starts_with("```")) {
      if (open) {
        out.push_back(*open);
        open.reset();
      } else {
        open = Block{doc, n, trim(t.substr(3)), {}};
        indent = line.find("```");
      }
      continue;
    }
    if (open) open->lines.push_back(line.size() >= indent ? line.substr(indent) : trim(line));
  }
  EXPECT_FALSE(open) << doc << ":" << (open ? open->line : 0) << ": code block not closed";
  return out;
}

/// The scratch tree: scenarios/ and scenes/ copied, once per process.
const fs::path& scratch() {
  static const fs::path dir = [] {
    const fs::path d = fs::temp_directory_path() / ("limo_docs_test_" + std::to_string(::getpid()));
    fs::remove_all(d);
    for (const char* sub : {"scenarios", "scenes"}) {
      fs::create_directories(d / sub);
      fs::copy(kRepo / sub, d / sub, fs::copy_options::recursive);
    }
    return d;
  }();
  return dir;
}

/// `# path/name.yaml` on the first line: the file the block claims to be.
std::optional<fs::path> claimed_path(const Block& b) {
  if (b.lines.empty()) return std::nullopt;
  const std::string first = trim(b.lines.front());
  if (!first.starts_with("#")) return std::nullopt;
  const std::string p = trim(first.substr(1));
  if (p.find(' ') != std::string::npos || !p.ends_with(".yaml")) return std::nullopt;
  return fs::path(p);
}

bool under(const fs::path& p, const std::string& dir) {
  return p.generic_string().starts_with(dir);
}

/// Shell-like words of a command line: quotes group, a `#` word starts a comment, bracketed
/// optional parts (`[--out DIR]`) are left out.
std::vector<std::string> words(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool have = false;
  char quote = 0;
  for (char c : line) {
    if (quote) {
      if (c == quote) {
        quote = 0;
      } else {
        cur += c;
      }
    } else if (c == '\'' || c == '"') {
      quote = c;
      have = true;
    } else if (std::isspace(static_cast<unsigned char>(c))) {
      if (have) out.push_back(cur);
      cur.clear();
      have = false;
    } else if (c == '#' && !have) {
      break;
    } else {
      cur += c;
      have = true;
    }
  }
  if (have) out.push_back(cur);
  std::vector<std::string> kept;
  int depth = 0;
  for (const std::string& w : out) {
    if (w.starts_with("[")) ++depth;
    if (depth == 0) kept.push_back(w);
    if (w.ends_with("]") && depth > 0 && w.find('=') == std::string::npos) --depth;
  }
  return kept;
}

/// A placeholder rather than a file: SCENARIO.yaml, FILE, <dir> ...
bool placeholder(const std::string& arg) {
  const std::string stem = fs::path(arg).stem().string();
  return std::none_of(stem.begin(), stem.end(), [](char c) { return std::islower(c); }) ||
         arg.find('<') != std::string::npos;
}

std::string where(const Block& b, std::size_t i = 0) {
  return b.doc.string() + ":" + std::to_string(b.line + 1 + int(i));
}

TEST(Docs, EveryYamlBlockLoadsAsWhatItClaimsToBe) {
  int blocks = 0;
  for (const fs::path& doc : markdown_files()) {
    int index = 0;
    for (const Block& b : code_blocks(doc)) {
      if (b.language != "yaml" && b.language != "yml") continue;
      ++blocks;
      const fs::path rel = claimed_path(b).value_or(
          doc.parent_path() / (doc.stem().string() + "_block" + std::to_string(++index) + ".yaml"));
      const fs::path file = scratch() / rel;
      fs::create_directories(file.parent_path());
      {
        std::ofstream out(file);
        for (const std::string& l : b.lines) out << l << "\n";
      }
      SCOPED_TRACE(where(b) + " (as " + rel.string() + ")");
      try {
        if (under(rel, "scenarios/sweeps/") ||
            (!claimed_path(b) && under(doc, "scenarios/sweeps/"))) {
          limo::sim::sweep::load_sweep(file);
        } else if (under(rel, "scenarios/compare/") ||
                   (!claimed_path(b) && under(doc, "scenarios/compare/"))) {
          limo::sim::compare::load_compare(file);
        } else if (under(rel, "scenes/tracks/")) {
          limo::sim::world::load_track(file.string());
        } else {
          h::load_scenario(file);
        }
      } catch (const std::exception& e) {
        ADD_FAILURE() << where(b) << ": the yaml block does not load: " << e.what();
      }
    }
  }
  EXPECT_GE(blocks, 4) << "README.md, CONFIG.md, scenarios/README.md, scenarios/sweeps/README.md";
}

TEST(Docs, EveryLimoCommandLineNamesARealFileAndItsOptionsLoad) {
  int commands = 0;
  for (const fs::path& doc : markdown_files()) {
    for (const Block& b : code_blocks(doc)) {
      if (b.language != "" && b.language != "sh" && b.language != "bash" && b.language != "console")
        continue;
      for (std::size_t i = 0; i < b.lines.size(); ++i) {
        std::string line = trim(b.lines[i]);
        const std::size_t first = i;
        while (line.ends_with("\\") && i + 1 < b.lines.size()) {
          line = line.substr(0, line.size() - 1) + " " + trim(b.lines[++i]);
        }
        if (line.starts_with("$ ")) line = line.substr(2);
        std::vector<std::string> w = words(line);
        if (w.size() < 3) continue;
        if (w[0] == "build/bin/limo") w[0] = "limo";
        const std::string& verb = w[1];
        if (w[0] != "limo" || (verb != "run" && verb != "export" && verb != "view" &&
                               verb != "sweep" && verb != "compare"))
          continue;
        if (w[2].starts_with("-") || placeholder(w[2])) continue;
        ++commands;
        SCOPED_TRACE(where(b, first) + ": " + line);
        const fs::path file = kRepo / w[2];
        if (!fs::is_regular_file(file)) {
          ADD_FAILURE() << where(b, first) << ": " << w[2] << " does not exist";
          continue;
        }
        std::vector<std::string> sets;
        std::optional<std::uint64_t> seed;
        for (std::size_t k = 3; k < w.size(); ++k) {
          if (w[k] == "--set" && k + 1 < w.size()) sets.push_back(w[++k]);
          if (w[k].starts_with("--set=")) sets.push_back(w[k].substr(6));
          if (w[k] == "--seed" && k + 1 < w.size()) seed = std::stoull(w[++k]);
        }
        try {
          if (verb == "sweep") {
            limo::sim::sweep::load_sweep(file, sets);
          } else if (verb == "compare") {
            limo::sim::compare::load_compare(file, sets);
          } else {
            h::load_scenario(file, sets, seed);
          }
        } catch (const std::exception& e) {
          ADD_FAILURE() << where(b, first) << ": `" << line << "` does not load: " << e.what();
        }
      }
    }
  }
  EXPECT_GE(commands, 8);
}

// The comparison files shipped load: every case with every method's overrides (load_compare
// loads them all), so a renamed key or a removed scenario is caught here, not after an hour of
// runs.
TEST(Docs, EveryShippedComparisonFileLoads) {
  int files = 0;
  for (const fs::directory_entry& e : fs::directory_iterator(kRepo / "scenarios" / "compare")) {
    if (e.path().extension() != ".yaml") continue;
    ++files;
    try {
      const limo::sim::compare::CompareSpec spec = limo::sim::compare::load_compare(e.path());
      EXPECT_FALSE(limo::sim::compare::cases_of(spec).empty()) << e.path();
    } catch (const std::exception& ex) {
      ADD_FAILURE() << e.path() << " does not load: " << ex.what();
    }
  }
  EXPECT_GE(files, 3);
}

// A glob leaves out the benchmark-only scenarios (in_suite: false), as the ctest suite does: the
// suite comparison has endurance_short but not the 22 km endurance.
TEST(Docs, ComparisonGlobsLeaveOutBenchmarkOnlyScenarios) {
  const auto spec =
      limo::sim::compare::load_compare(kRepo / "scenarios/compare/suite_vs_fastlio2.yaml");
  std::set<std::string> stems;
  for (const limo::sim::compare::Case& c : limo::sim::compare::cases_of(spec))
    stems.insert(c.scenario.stem().string());
  EXPECT_TRUE(stems.count("endurance_short"));
  EXPECT_TRUE(stems.count("lap_nominal"));
  EXPECT_FALSE(stems.count("endurance"));
}

TEST(Docs, TheWordSplitterKeepsQuotesAndDropsOptionalParts) {
  EXPECT_EQ(words("limo run a.yaml --set 'x={r: 2}'  # merge"),
            (std::vector<std::string>{"limo", "run", "a.yaml", "--set", "x={r: 2}"}));
  EXPECT_EQ(words("limo run FILE [--out DIR] [--set k=v ...] --seed 3"),
            (std::vector<std::string>{"limo", "run", "FILE", "--seed", "3"}));
  EXPECT_EQ(
      words("limo run a.yaml --set faults.imu_loss=[[5,6]]"),
      (std::vector<std::string>{"limo", "run", "a.yaml", "--set", "faults.imu_loss=[[5,6]]"}));
  EXPECT_TRUE(placeholder("SCENARIO.yaml"));
  EXPECT_FALSE(placeholder("scenarios/demo.yaml"));
}

}  // namespace
