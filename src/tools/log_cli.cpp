#include "log_cli.hpp"

#include "log_frames.hpp"
#include "mcap_writer.hpp"

#include "corvid/dataset.hpp"
#include "corvid/sim/robot.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <unistd.h>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>

namespace corvid {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

int fail(std::ostream& err, const std::string& message) {
  err << "corvid-log: " << message << "\n";
  return 1;
}

// Writes through a temporary file renamed into place when complete, so a
// failed export leaves no half file under the name asked for.
template <typename Body>
Status write_atomically(const std::string& path, Body body) {
  const std::string temp = path + ".tmp." + std::to_string(::getpid());
  Status s = body(temp);
  if (s && std::rename(temp.c_str(), path.c_str()) != 0) {
    s = Error{"cannot rename " + temp + " to " + path + ": " + std::strerror(errno)};
  }
  if (!s) std::remove(temp.c_str());
  return s;
}

double rounded(float v, double unit) {
  return std::round(static_cast<double>(v) / unit) * unit;
}

json frame_message(const FrameRow& row) {
  const ExperienceRecord& r = row.record;
  json status = json::array(), d = json::array();
  for (int i = 0; i < kSensorCount; ++i) {
    d.push_back(rounded(r.frame.distances_m(i), 1e-4));
    status.push_back(to_string(r.frame.status[static_cast<std::size_t>(i)]));
  }
  json m{{"step", row.step},
         {"timestamp_ms", r.frame.timestamp_ms},
         {"mode", to_string(r.mode)},
         {"goal", to_string(r.goal)},
         {"action", to_string(r.action)},
         {"explored", r.explored},
         {"motors", {{"forward", rounded(r.frame.motors.forward, 1e-4)}, {"turn", rounded(r.frame.motors.turn, 1e-4)}}},
         {"distances_m", d},
         {"status", status},
         {"reward", rounded(row.reward, 1e-5)}};
  m["predicted_reward"] = row.predicted ? json(rounded(row.predicted_reward, 1e-5)) : json(nullptr);
  return m;
}

// Each sonar where it sits on the robot (the simulator's mounts are the
// real robot's), so a viewer can draw the ring.
json sonar_message(const FrameRow& row) {
  const auto mounts = sim::default_mounts(sim::RobotParams{});
  const double fov_deg = sim::SonarParams{}.cone_deg;
  json ranges = json::array();
  for (int i = 0; i < kSensorCount; ++i) {
    const auto& mount = mounts[static_cast<std::size_t>(i)];
    ranges.push_back({{"position", i},
                      {"x_m", mount.offset.x},
                      {"y_m", mount.offset.y},
                      {"angle_deg", std::round(mount.angle * 180.0 / M_PI * 10.0) / 10.0},
                      {"field_of_view_deg", fov_deg},
                      {"range_m", rounded(row.record.frame.distances_m(i), 1e-4)},
                      {"status", to_string(row.record.frame.status[static_cast<std::size_t>(i)])}});
  }
  return {{"step", row.step}, {"timestamp_ms", row.record.frame.timestamp_ms}, {"sonars", ranges}};
}

json prediction_message(const FrameRow& row) {
  json p = json::array();
  for (int i = 0; i < kSensorCount; ++i) p.push_back(rounded(row.predicted_next_m(i), 1e-4));
  return {{"step", row.step},
          {"timestamp_ms", row.record.frame.timestamp_ms},
          {"action", to_string(row.record.action)},
          {"predicted_next_m", p},
          {"predicted_reward", rounded(row.predicted_reward, 1e-5)}};
}

// JSON Schemas (draft 2020-12) of the three channels.
json array_of(const json& item, int n) {
  return {{"type", "array"}, {"items", item}, {"minItems", n}, {"maxItems", n}};
}
const json kNumber{{"type", "number"}};
const json kString{{"type", "string"}};
const json kInteger{{"type", "integer"}};

json frame_schema() {
  return {{"$schema", "https://json-schema.org/draft/2020-12/schema"},
          {"title", "corvid frame: one 0.3 s step of the robot"},
          {"type", "object"},
          {"properties",
           {{"step", kInteger},
            {"timestamp_ms", kInteger},
            {"mode", kString},
            {"goal", kString},
            {"action", kString},
            {"explored", {{"type", "boolean"}}},
            {"motors", {{"type", "object"}, {"properties", {{"forward", kNumber}, {"turn", kNumber}}}}},
            {"distances_m", array_of(kNumber, kSensorCount)},
            {"status", array_of(kString, kSensorCount)},
            {"reward", kNumber},
            {"predicted_reward", {{"type", {"number", "null"}}}}}}};
}

json sonar_schema() {
  json one{{"type", "object"},
           {"properties",
            {{"position", kInteger},
             {"x_m", kNumber},
             {"y_m", kNumber},
             {"angle_deg", kNumber},
             {"field_of_view_deg", kNumber},
             {"range_m", kNumber},
             {"status", kString}}}};
  return {{"$schema", "https://json-schema.org/draft/2020-12/schema"},
          {"title", "corvid sonar ring: angles counter-clockwise from the robot's forward axis"},
          {"type", "object"},
          {"properties", {{"step", kInteger}, {"timestamp_ms", kInteger}, {"sonars", array_of(one, kSensorCount)}}}};
}

json prediction_schema() {
  return {{"$schema", "https://json-schema.org/draft/2020-12/schema"},
          {"title", "corvid prediction: next distances under the chosen action"},
          {"type", "object"},
          {"properties",
           {{"step", kInteger},
            {"timestamp_ms", kInteger},
            {"action", kString},
            {"predicted_next_m", array_of(kNumber, kSensorCount)},
            {"predicted_reward", kNumber}}}};
}

std::uint64_t time_ns(std::int64_t ms) {
  return ms < 0 ? 0 : static_cast<std::uint64_t>(ms) * 1'000'000U;
}

Status export_mcap(FrameRows& rows, const std::string& path, bool with_predictions, std::uint64_t& frames) {
  auto writer = McapWriter::create(path, "", "corvid-log");
  if (!writer) return Error{writer.error()};
  const auto frame_channel = writer->add_channel(
      writer->add_schema("corvid.Frame", "jsonschema", frame_schema().dump()), "/corvid/frame", "json");
  const auto sonar_channel = writer->add_channel(
      writer->add_schema("corvid.SonarRing", "jsonschema", sonar_schema().dump()), "/corvid/sonar", "json");
  std::uint16_t prediction_channel = 0;
  if (with_predictions) {
    prediction_channel =
        writer->add_channel(writer->add_schema("corvid.Prediction", "jsonschema", prediction_schema().dump()),
                            "/corvid/prediction", "json");
  }
  FrameRow row;
  std::uint32_t predictions = 0;
  while (rows.next(row)) {
    const std::uint64_t t = time_ns(row.record.frame.timestamp_ms);
    const auto seq = static_cast<std::uint32_t>(row.step);
    writer->add_message(frame_channel, seq, t, t, frame_message(row).dump());
    writer->add_message(sonar_channel, seq, t, t, sonar_message(row).dump());
    if (row.predicted) writer->add_message(prediction_channel, predictions++, t, t, prediction_message(row).dump());
    ++frames;
  }
  return writer->finish();
}

std::string describe_log(const std::string& dir, const LogReadReport& log) {
  std::string s = "experience log " + dir + ": " + std::to_string(log.records) + " records in " +
                  std::to_string(log.segments) + " segments";
  if (log.corrupt_records > 0) s += ", " + std::to_string(log.corrupt_records) + " corrupt records skipped";
  if (log.dropped_tail_bytes > 0) s += ", " + std::to_string(log.dropped_tail_bytes) + " bytes of torn tail ignored";
  for (const auto& bad : log.bad_segments) s += "\n  unreadable segment " + bad;
  return s;
}

int export_cmd(const std::string& dir, const std::string& csv_path, const std::string& mcap_path,
               const std::string& model_path, std::ostream& out, std::ostream& err) {
  auto model = model_for_log(dir, model_path);
  if (!model) return fail(err, model.error());
  auto rows = FrameRows::open(dir, *model);
  if (!rows) return fail(err, rows.error());
  std::uint64_t frames = 0;
  const std::string& path = csv_path.empty() ? mcap_path : csv_path;
  const Status written = write_atomically(path, [&](const std::string& temp) -> Status {
    if (!mcap_path.empty()) return export_mcap(*rows, temp, *model != nullptr, frames);
    std::ofstream csv(temp);
    if (!csv) return Error{"cannot write " + temp + ": " + std::strerror(errno)};
    auto n = write_frames_csv(*rows, csv);
    csv.flush();
    if (!csv) return Error{"writing " + temp + " failed: " + std::strerror(errno)};
    frames = *n;
    return success();
  });
  if (!written) return fail(err, written.error());
  if (frames == 0) {
    std::remove(path.c_str());
    return fail(err, "experience log " + dir + " holds no frames");
  }
  out << describe_log(dir, rows->report()) << "\n"
      << "wrote " << frames << " frames to " << path
      << (*model ? "" : " (no model: no predictions; give --model or pull the log with scripts/pull-log)") << "\n";
  return 0;
}

int summary_cmd(const std::string& dir, std::ostream& out, std::ostream& err) {
  auto reader = ExperienceLogReader::open(dir);
  if (!reader) return fail(err, reader.error());
  std::uint64_t frames = 0, explored = 0;
  std::int64_t first = 0, last = 0;
  std::map<std::string, std::uint64_t> goals, modes;
  std::array<std::map<std::string, std::uint64_t>, kSensorCount> faults;
  ExperienceRecord r;
  while (reader->next(r)) {
    if (frames == 0) first = r.frame.timestamp_ms;
    last = r.frame.timestamp_ms;
    ++frames;
    explored += r.explored ? 1 : 0;
    ++goals[to_string(r.goal)];
    ++modes[to_string(r.mode)];
    for (int i = 0; i < kSensorCount; ++i) {
      const SensorStatus s = r.frame.status[static_cast<std::size_t>(i)];
      // No echo and too close are readings of the room, not faults.
      if (s != SensorStatus::ok && s != SensorStatus::no_echo && s != SensorStatus::below_minimum) {
        ++faults[static_cast<std::size_t>(i)][to_string(s)];
      }
    }
  }
  out << describe_log(dir, reader->report()) << "\n";
  if (frames == 0) return fail(err, "experience log " + dir + " holds no frames");
  char span[96];
  std::snprintf(span, sizeof span, "%.1f s (%.2f h), timestamps %lld to %lld ms",
                static_cast<double>(last - first) / 1e3, static_cast<double>(last - first) / 3.6e6,
                static_cast<long long>(first), static_cast<long long>(last));
  out << "frames: " << frames << " (" << explored << " with a random, exploring action)\n"
      << "time span: " << span << "\n";
  auto data = load_dataset(dir, FilterParams{});
  if (!data) return fail(err, data.error());
  const FilterReport& f = data->filter;
  out << "runs after filtering: " << f.runs << " (" << f.kept_frames() << " frames kept, " << f.pairs
      << " training pairs)\n"
      << "  dropped: " << f.duplicates << " duplicate readings, " << f.invalid << " with a failed sonar, "
      << f.evaluation << " evaluation frames, " << f.short_run_frames << " in " << f.short_runs << " runs shorter than "
      << FilterParams{}.min_run_frames << " frames\n";
  auto counts = [&](const char* what, const std::map<std::string, std::uint64_t>& m) {
    out << what << ":";
    for (const auto& [name, n] : m) out << " " << name << " " << n;
    out << "\n";
  };
  counts("goals seen (frames)", goals);
  counts("modes seen (frames)", modes);
  bool any = false;
  for (int i = 0; i < kSensorCount; ++i) {
    if (faults[static_cast<std::size_t>(i)].empty()) continue;
    out << (any ? "" : "faults seen (frames):\n") << "  sonar " << i << ":";
    for (const auto& [name, n] : faults[static_cast<std::size_t>(i)]) out << " " << name << " " << n;
    out << "\n";
    any = true;
  }
  if (!any) out << "faults seen: none\n";
  return 0;
}

// For scripts/pull-log: every record of every segment checked on arrival.
int verify_cmd(const std::string& dir, std::ostream& out, std::ostream& err) {
  auto reader = ExperienceLogReader::open(dir);
  if (!reader) return fail(err, reader.error());
  ExperienceRecord r;
  while (reader->next(r)) {
  }
  const LogReadReport& log = reader->report();
  out << describe_log(dir, log) << "\n";
  if (log.corrupt_records > 0 || !log.bad_segments.empty()) {
    return fail(err, dir + ": " + std::to_string(log.corrupt_records) + " records fail their CRC, " +
                         std::to_string(log.bad_segments.size()) + " segments unreadable");
  }
  return 0;
}

// The plotting is matplotlib's (scripts/plot-log, installed as the data
// file share/corvid/plot-log): found next to this program, installed or built.
std::string plot_script() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  for (const fs::path& candidate :
       {exe.parent_path() / "../share/corvid/plot-log", exe.parent_path() / "../../../../scripts/plot-log"}) {
    if (fs::exists(candidate, ec)) return fs::weakly_canonical(candidate, ec).string();
  }
  return {};
}

int plot_cmd(const std::string& dir, const std::string& out_dir, const std::string& model_path, std::ostream& out,
             std::ostream& err) {
  const std::string script = plot_script();
  if (script.empty()) return fail(err, "cannot find plot-log (share/corvid/plot-log next to corvid-log)");
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) return fail(err, "cannot create " + out_dir + ": " + ec.message());
  const std::string csv = out_dir + "/frames.csv";
  if (int code = export_cmd(dir, csv, "", model_path, out, err); code != 0) return code;
  out.flush();
  const pid_t pid = ::fork();
  if (pid == 0) {
    // Debian's python3, where python3-matplotlib is (not a virtualenv's
    // that PATH may name first); the package does not need python3 itself.
    // argv[0] is the whole path: given a bare name, python finds its
    // prefix, site-packages and all, through PATH (a pyenv's, say).
    ::execl("/usr/bin/python3", "/usr/bin/python3", script.c_str(), csv.c_str(), out_dir.c_str(),
            static_cast<char*>(nullptr));
    std::fprintf(stderr, "corvid-log: cannot run %s: %s\n", script.c_str(), std::strerror(errno));
    ::_exit(127);
  }
  int status = 0;
  if (pid < 0 || ::waitpid(pid, &status, 0) != pid) return fail(err, "cannot run " + script);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) return fail(err, script + " failed");
  return 0;
}

}  // namespace

int corvid_log_main(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
  CLI::App app{"corvid-log: a robot's experience log in CSV and MCAP, summarised, checked and drawn"};
  app.name("corvid-log");
  app.require_subcommand(1);
  std::string dir, csv, mcap, model, out_dir;

  CLI::App* exp = app.add_subcommand("export", "frames as CSV (pandas, PlotJuggler) or MCAP (Foxglove, ROS 2)");
  exp->add_option("LOG", dir, "experience log directory")->required()->check(CLI::ExistingDirectory);
  auto* csv_opt = exp->add_option("--csv", csv, "CSV file to write: one row per frame");
  auto* mcap_opt =
      exp->add_option("--mcap", mcap, "MCAP file to write: /corvid/frame, /corvid/sonar, /corvid/prediction");
  csv_opt->excludes(mcap_opt);
  exp->add_option("--model", model, "model for the predictions (default: LOG/model.bin when present)")
      ->check(CLI::ExistingFile);

  CLI::App* sum = app.add_subcommand("summary", "frames, time span, runs after filtering, goals, modes, faults");
  sum->add_option("LOG", dir, "experience log directory")->required()->check(CLI::ExistingDirectory);

  CLI::App* ver = app.add_subcommand("verify", "check every record's CRC; non-zero exit if any fails");
  ver->add_option("LOG", dir, "experience log directory")->required()->check(CLI::ExistingDirectory);

  CLI::App* plot = app.add_subcommand("plot", "PNGs: ranges and motors, predicted vs measured change, sonar status");
  plot->add_option("LOG", dir, "experience log directory")->required()->check(CLI::ExistingDirectory);
  plot->add_option("--out", out_dir, "directory for the PNGs (and frames.csv)")->required();
  plot->add_option("--model", model, "model for the predictions (default: LOG/model.bin when present)")
      ->check(CLI::ExistingFile);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e, out, err);
  }
  try {
    if (exp->parsed()) {
      if (csv.empty() && mcap.empty()) return fail(err, "export needs --csv FILE or --mcap FILE");
      return export_cmd(dir, csv, mcap, model, out, err);
    }
    if (sum->parsed()) return summary_cmd(dir, out, err);
    if (ver->parsed()) return verify_cmd(dir, out, err);
    return plot_cmd(dir, out_dir, model, out, err);
  } catch (const std::exception& e) {
    return fail(err, e.what());
  }
}

}  // namespace corvid
