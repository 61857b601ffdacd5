#include "tools/startrack/run_cli.hpp"

#include <algorithm>
#include <cstdio>
#include <exception>
#include <string>
#include <string_view>
#include <vector>

#include "core/common/input_error.hpp"
#include "core/common/version.hpp"

namespace startrack::cli {

namespace {

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

// The first word of argv that names no subcommand where one was expected (the command path
// is walked down as far as it goes), with the nearest name at that level: "startrack: unknown
// command 'solv' (did you mean 'solve'?)". Empty when every word down the path is known.
std::string unknown_command_message(const CLI::App& app, int argc, char** argv) {
  const CLI::App* level = &app;
  std::string path = "startrack";
  for (int i = 1; i < argc; ++i) {
    const std::string_view word = argv[i];
    if (word.empty() || word[0] == '-') return "";  // options: CLI11's message says it
    const std::vector<const CLI::App*> subcommands = level->get_subcommands({});
    if (subcommands.empty()) return "";
    const CLI::App* next = nullptr;
    const CLI::App* nearest = nullptr;
    std::size_t best = std::string::npos;
    for (const CLI::App* sub : subcommands) {
      if (sub->get_name() == word) next = sub;
      const std::size_t d = edit_distance(word, sub->get_name());
      if (d < best) {
        best = d;
        nearest = sub;
      }
    }
    if (next == nullptr) {
      std::string text = path + ": unknown command '" + std::string(word) + "'";
      // Suggest only a plausible typo: 2 edits, or a third of the name's letters.
      if (nearest != nullptr && best <= std::max<std::size_t>(2, nearest->get_name().size() / 3)) {
        text += " (did you mean '" + nearest->get_name() + "'?)";
      }
      std::string names;
      for (const CLI::App* sub : subcommands)
        names += (names.empty() ? "" : ", ") + sub->get_name();
      return text + "; commands: " + names;
    }
    level = next;
    path += " " + next->get_name();
  }
  return "";
}

}  // namespace

int run_cli(int argc, char** argv, std::initializer_list<Registration> registrations) {
  CLI::App app{
      "startrack: star-sensor attitude for ships. Catalog, simulation, star extraction,\n"
      "identification, attitude and calibration against the stars.",
      "startrack"};
  app.set_version_flag("--version", std::string("startrack ") + startrack::software_version());
  app.require_subcommand(1);
  for (Registration add : registrations) add(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0, and a command's own status (CLI::RuntimeError(code):
    // monitor, calibrate --remote) is kept. CLI11's parse errors (codes 100 and above, not a
    // contract a script can use) exit 2, like bad input.
    if (e.get_exit_code() < static_cast<int>(CLI::ExitCodes::IncorrectConstruction)) {
      return app.exit(e);
    }
    if (const std::string unknown = unknown_command_message(app, argc, argv); !unknown.empty()) {
      std::fprintf(stderr, "%s\n", unknown.c_str());
      return 2;
    }
    app.exit(e);
    return 2;
  } catch (const startrack::InputError& e) {
    std::fprintf(stderr, "startrack: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "startrack: internal error: %s\n", e.what());
    return 3;
  }
  return 0;
}

}  // namespace startrack::cli
