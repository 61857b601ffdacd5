// `startrack calibration list | show ID | rollback ID`: the calibrations a startrackd keeps
// in its calibration directory (daemon/calibration/calibration_store.hpp: <id>.json,
// current.json -> the one in use, current.history).
//
// list and show read the directory (--calibration-dir, else <--state-dir>/calibrations, the
// daemon's default, with the state directory resolved as every command does:
// $STARTRACK_STATE_DIR, else the built-in one). Each file is read and checked against its
// content id (calib::read_calibration_file); one that fails is listed with the reason.
//
// rollback asks a running startrackd over DDS: a CalibrationRequest with rollback_id = ID,
// validated by the daemon like any request (the id exists in ITS directory, the content id
// matches, the stored model passes the refit's acceptance on --frames freshly collected
// frames), applied atomically and reported on CalibrationStatus (remote_request.hpp: exit
// codes 0 applied, 4 rejected, 5 failed, 6 timeout, 7 daemon lost, 130 interrupted).
//
// list/show exit codes: 0, 2 bad values (an unknown id, a directory that does not exist).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

#include <nlohmann/json.hpp>

#include "adapters/dds/bounded_string.hpp"
#include "adapters/dds/enum_names.hpp"
#include "core/calib/calibration_file.hpp"
#include "core/calib/calibration_run.hpp"
#include "core/common/input_error.hpp"
#include "daemon/calibration/calibration_store.hpp"
#include "tools/startrack/commands.hpp"
#include "tools/startrack/dds_security_options.hpp"
#include "tools/startrack/remote_request.hpp"
#include "tools/startrack/state_paths.hpp"

namespace startrack::cli {

namespace {

namespace fs = std::filesystem;

struct DirArgs {
  std::string state_dir;        // "" = state_dir()
  std::string calibration_dir;  // "" = <state_dir>/calibrations
  bool json = false;
};

fs::path calibration_dir_of(const DirArgs& a) {
  const fs::path dir =
      !a.calibration_dir.empty()
          ? fs::path(a.calibration_dir)
          : (a.state_dir.empty() ? state_dir() : fs::path(a.state_dir)) / "calibrations";
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw InputError("calibration directory " + dir.string() +
                     " does not exist (--state-dir, --calibration-dir, $STARTRACK_STATE_DIR)");
  }
  return dir;
}

// The file name current.json points at ("" when there is none).
std::string current_target(const fs::path& dir) {
  std::error_code ec;
  const fs::path link = fs::read_symlink(dir / daemon::kCurrentCalibrationName, ec);
  return ec ? std::string() : link.filename().string();
}

// The file names of current.history, oldest first.
std::vector<std::string> history(const fs::path& dir) {
  std::vector<std::string> names;
  std::ifstream in(dir / daemon::kCalibrationHistoryName);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty()) names.push_back(line);
  }
  return names;
}

struct Listed {
  std::string file;
  std::optional<calib::CalibrationRecord> record;
  std::string problem;  // why it cannot be used (record empty)
};

std::optional<double> held_out_rms_arcsec(const calib::CalibrationRecord& r) {
  if (!r.statistics.contains("out_of_sample")) return std::nullopt;
  try {
    return calib::table1_statistics_from_json(r.statistics.at("out_of_sample"), r.id)
        .total_true_rms_arcsec;
  } catch (const InputError&) {
    return std::nullopt;
  }
}

std::string provenance_text(const calib::CalibrationRecord& r, const char* key) {
  const auto it = r.provenance.find(key);
  return it != r.provenance.end() && it->is_string() ? it->get<std::string>() : std::string();
}

std::vector<Listed> read_all(const fs::path& dir) {
  std::vector<Listed> out;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind("cal-", 0) != 0 || it->path().extension() != ".json") continue;
    Listed l;
    l.file = name;
    try {
      l.record = calib::read_calibration_file(it->path());
    } catch (const InputError& e) {
      l.problem = e.what();
    } catch (const nlohmann::json::exception& e) {
      l.problem = e.what();
    }
    out.push_back(std::move(l));
  }
  if (ec) throw InputError("calibration directory " + dir.string() + ": " + ec.message());
  // Oldest first, as current.history; unreadable ones last.
  std::sort(out.begin(), out.end(), [](const Listed& a, const Listed& b) {
    if (a.record.has_value() != b.record.has_value()) return a.record.has_value();
    if (a.record && a.record->created_utc != b.record->created_utc)
      return a.record->created_utc < b.record->created_utc;
    return a.file < b.file;
  });
  return out;
}

nlohmann::json summary_json(const Listed& l, const std::string& current,
                            const std::vector<std::string>& made_current) {
  nlohmann::json j{
      {"file", l.file},
      {"current", l.file == current},
      {"times_made_current", std::count(made_current.begin(), made_current.end(), l.file)}};
  if (!l.record) {
    j["problem"] = l.problem;
    return j;
  }
  const calib::CalibrationRecord& r = *l.record;
  j["id"] = r.id;
  j["created_utc"] = r.created_utc;
  j["software_version"] = r.software_version;
  j["mode"] = r.mode;
  j["model"] = r.model.name();
  j["dry_run"] = r.provenance.value("dry_run", false);
  j["source"] = provenance_text(r, "source");
  j["requester"] = provenance_text(r, "requester");
  if (const auto rms = held_out_rms_arcsec(r)) j["held_out_rms_arcsec"] = *rms;
  return j;
}

void run_list(const DirArgs& a) {
  const fs::path dir = calibration_dir_of(a);
  const std::string current = current_target(dir);
  const std::vector<std::string> made_current = history(dir);
  const std::vector<Listed> all = read_all(dir);
  if (a.json) {
    nlohmann::json out{{"calibration_dir", dir.string()},
                       {"current", current},
                       {"calibrations", nlohmann::json::array()}};
    for (const Listed& l : all)
      out["calibrations"].push_back(summary_json(l, current, made_current));
    std::printf("%s\n", out.dump().c_str());
    return;
  }
  std::printf("calibrations in %s (* = current.json)\n", dir.string().c_str());
  std::printf("  %-20s %-24s %-8s %-9s %10s  %s\n", "ID", "CREATED (UTC)", "MODE", "MODEL",
              "HELD-OUT\"", "SOURCE");
  for (const Listed& l : all) {
    const char* mark = l.file == current ? "*" : " ";
    if (!l.record) {
      std::printf("%s %-20s unusable: %s\n", mark, l.file.c_str(), l.problem.c_str());
      continue;
    }
    const calib::CalibrationRecord& r = *l.record;
    const auto rms = held_out_rms_arcsec(r);
    char rms_text[32] = "-";
    if (rms) std::snprintf(rms_text, sizeof rms_text, "%.3f", *rms);
    std::string source = provenance_text(r, "source");
    const std::string requester = provenance_text(r, "requester");
    if (!requester.empty()) source += " (" + requester + ")";
    if (r.provenance.value("dry_run", false)) source += " [dry run]";
    std::printf("%s %-20s %-24s %-8s %-9s %10s  %s\n", mark, r.id.c_str(), r.created_utc.c_str(),
                r.mode.c_str(), r.model.name(), rms_text, source.c_str());
  }
}

void run_show(const DirArgs& a, const std::string& id) {
  const fs::path dir = calibration_dir_of(a);
  const fs::path path = dir / (id + ".json");
  std::error_code ec;
  if (id.find('/') != std::string::npos || !fs::is_regular_file(path, ec)) {
    throw InputError("calibration '" + id + "' is not in " + dir.string() +
                     " (`startrack calibration list` names those that are)");
  }
  const calib::CalibrationRecord r = calib::read_calibration_file(path);
  if (a.json) {
    std::printf("%s\n", calib::to_json(r).dump(2).c_str());
    return;
  }
  const std::string current = current_target(dir);
  const std::vector<std::string> made_current = history(dir);
  std::printf("calibration %s%s\n", r.id.c_str(), path.filename() == current ? " (current)" : "");
  std::printf("  file              %s\n", path.string().c_str());
  std::printf("  created (UTC)     %s\n", r.created_utc.c_str());
  std::printf("  software          %s\n", r.software_version.c_str());
  std::printf("  mode              %s\n", r.mode.c_str());
  std::printf("  model             %s, %d x %d px\n", r.model.name(), r.model.geometry().width_px,
              r.model.geometry().height_px);
  const std::vector<std::string> names = calib::param_names(r.model.type());
  for (std::size_t k = 0; k < names.size(); ++k) {
    std::printf("    %-14s %.9g%s\n", names[k].c_str(), r.model.params()[k],
                k < r.param_free.size() && r.param_free[k] ? "" : "  (held)");
  }
  if (const auto rms = held_out_rms_arcsec(r)) std::printf("  held-out RMS      %.3f\"\n", *rms);
  for (const char* key : {"source", "requester", "request_id", "previous_calibration_id"}) {
    const std::string v = provenance_text(r, key);
    if (!v.empty()) std::printf("  %-17s %s\n", key, v.c_str());
  }
  if (r.provenance.value("dry_run", false)) std::printf("  dry run           yes\n");
  std::printf("  made current      %ld time(s) (%s)\n",
              static_cast<long>(
                  std::count(made_current.begin(), made_current.end(), path.filename().string())),
              daemon::kCalibrationHistoryName);
  for (const std::string& w : r.warnings) std::printf("  warning           %s\n", w.c_str());
}

struct RollbackArgs {
  std::string sensor_id;
  std::string mode = "leading";
  unsigned frames = 16;
  double duration_s = 0.0;
  bool dry_run = false;
  std::string requester;
  std::string head;  // --head: that head's calibration (several heads)
  double timeout_s = 600.0;
  double match_timeout_s = 10.0;
  std::optional<dds_domainid_t> domain;
  bool json = false;
  SecurityArgs security;
};

int run_rollback(const RollbackArgs& a, const std::string& id) {
  if (a.sensor_id.empty()) throw InputError("calibration rollback: --sensor-id is required");
  // --duration replaces the default frame count.
  if (a.frames == 0 && !(a.duration_s > 0))
    throw InputError("calibration rollback: give --frames N (> 0) or --duration S (> 0)");
  dds::CalibrationRequest r{};
  fill_bounded(r.sensor_id, a.sensor_id, "--sensor-id");
  const std::string request_id = fresh_request_id();
  fill_bounded(r.request_id, request_id, "the request id");
  fill_bounded(r.requester, a.requester.empty() ? default_requester() : a.requester, "--requester");
  r.mode = dds::calibration_mode_from_string(a.mode, "--mode");
  r.frames = a.duration_s > 0 ? 0 : a.frames;
  r.duration_s = a.duration_s;
  r.dry_run = a.dry_run;
  fill_bounded(r.rollback_id, id, "ID");
  fill_bounded(r.head, a.head, "--head");
  FollowOptions follow;
  follow.timeout_s = a.timeout_s;
  follow.match_timeout_s = a.match_timeout_s;
  follow.domain = a.domain;
  follow.security = security_from(a.security);
  follow.json = a.json;
  follow.description =
      "(rollback to " + id + ", validated " + a.mode + " on " +
      (r.frames > 0 ? std::to_string(r.frames) + " frames" : std::to_string(a.duration_s) + " s") +
      (a.dry_run ? ", dry run" : "") + ")";
  return send_and_follow(r, follow);
}

void add_dir_options(CLI::App& c, DirArgs& a) {
  c.add_option("--state-dir", a.state_dir,
               "the state directory (default: $STARTRACK_STATE_DIR, else " + state_dir().string() +
                   "); its calibrations/ folder is read");
  c.add_option("--calibration-dir", a.calibration_dir,
               "the calibration directory itself (the daemon's calibration.dir)");
  c.add_flag("--json", a.json, "JSON instead of text");
}

}  // namespace

void add_calibration_command(CLI::App& app) {
  CLI::App* c = app.add_subcommand(
      "calibration",
      "The calibrations a startrackd keeps (<state_dir>/calibrations: <id>.json, current.json\n"
      "-> the one in use, current.history): list them, show one, or roll a running\n"
      "startrackd back to one over DDS.");
  c->require_subcommand(1);

  auto list_args = std::make_shared<DirArgs>();
  CLI::App* list = c->add_subcommand(
      "list", "List the calibrations of the directory, oldest first (* = current.json).");
  add_dir_options(*list, *list_args);
  list->callback([list_args] { run_list(*list_args); });

  auto show_args = std::make_shared<DirArgs>();
  auto show_id = std::make_shared<std::string>();
  CLI::App* show =
      c->add_subcommand("show", "Show one calibration: model, parameters, statistics, provenance.");
  show->add_option("ID", *show_id, "the calibration id (cal-...)")->required();
  add_dir_options(*show, *show_args);
  show->callback([show_args, show_id] { run_show(*show_args, *show_id); });

  auto rb = std::make_shared<RollbackArgs>();
  auto rb_id = std::make_shared<std::string>();
  CLI::App* rollback = c->add_subcommand(
      "rollback",
      "Ask a running startrackd (--sensor-id) to make its stored calibration ID current again:\n"
      "a CalibrationRequest, validated like a refit on freshly collected frames (held-out RMS\n"
      "bound, better than the model in use, installation bound), applied atomically,\n"
      "reported on CalibrationStatus. An ID the daemon does not keep is refused by name.\n"
      "Exit code 0 applied (or dry run done), 4 rejected, 5 failed, 6 timeout, 7 daemon\n"
      "lost, 130 interrupted.");
  rollback->add_option("ID", *rb_id, "the calibration id (cal-...)")->required();
  rollback->add_option("--sensor-id", rb->sensor_id, "the daemon's sensor id")->required();
  rollback->add_option("--mode", rb->mode,
                       "validation frames: leading (leveled, north-aligned base, the default) or "
                       "optical (any pointing)");
  rollback->add_option("--frames", rb->frames, "frames to validate on (default 16)");
  rollback->add_option("--duration", rb->duration_s, "or collect for S seconds");
  rollback->add_flag("--dry-run", rb->dry_run, "validate only, do not apply");
  rollback->add_option("--head", rb->head,
                       "with several heads: the head whose calibration ID is (its "
                       "<calibration.dir>/<head>/ folder)");
  rollback->add_option("--requester", rb->requester,
                       "who asks, for the daemon's log (default: USER@host)");
  rollback->add_option("--timeout", rb->timeout_s, "give up after S seconds in all (default 600)");
  rollback->add_option("--match-timeout", rb->match_timeout_s,
                       "wait at most S seconds for the daemon to subscribe (default 10)");
  rollback->add_option("--domain", rb->domain, "DDS domain id");
  add_security_options(*rollback, rb->security);
  rollback->add_flag("--json", rb->json, "the final status as one JSON line");
  rollback->callback([rb, rb_id] {
    const int code = run_rollback(*rb, *rb_id);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace startrack::cli
