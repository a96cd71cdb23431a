// jointrig fetch ID --out DIR [--format csv|json|hdf5]
// Downloads an experiment that has ended into DIR: plan.json (its plan), experiment.json (the
// daemon's whole record: status, verdict, run with gains, profile, software version and timing,
// metrics, trip), metrics.json (the metrics, when it has any) and its samples, every channel of
// every tick (GET .../samples?format=...: samples.csv, samples.json or samples.h5). Each file is
// written beside its final name and renamed when all are complete, so DIR never holds half a
// download. Exits 0 when everything was written, whatever the experiment's verdict (it is in
// experiment.json; `submit --wait` exits by it). A queued or running experiment, or one that
// never ran, has nothing to fetch yet (exit 4).

#include <filesystem>
#include <fstream>
#include <iostream>

#include "daemon/cli/cli.hpp"
#include "daemon/cli/cli_client.hpp"
#include "web/json_text.hpp"

namespace jointrig::cli {

namespace json = boost::json;
namespace fs = std::filesystem;

namespace {

struct FetchArgs {
  ClientArgs client;
  std::string id;
  std::string out;
  std::string format = "csv";
};

// Files written beside their final names ("<name>.part"), renamed by commit(), removed by the
// destructor otherwise.
class PartFiles {
 public:
  explicit PartFiles(fs::path dir) : dir_(std::move(dir)) {}
  PartFiles(const PartFiles&) = delete;
  PartFiles& operator=(const PartFiles&) = delete;
  ~PartFiles() {
    std::error_code ec;
    for (const auto& name : names_) fs::remove(part(name), ec);
  }
  fs::path add(const std::string& name) {
    names_.push_back(name);
    return part(name);
  }
  void write(const std::string& name, const std::string& text) {
    const fs::path p = add(name);
    std::ofstream f(p, std::ios::binary | std::ios::trunc);
    f << text;
    f.close();
    if (!f) throw std::runtime_error(p.string() + ": write failed");
  }
  std::vector<fs::path> commit() {
    std::vector<fs::path> done;
    for (const auto& name : names_) {
      fs::rename(part(name), dir_ / name);
      done.push_back(dir_ / name);
    }
    names_.clear();
    return done;
  }

 private:
  [[nodiscard]] fs::path part(const std::string& name) const { return dir_ / (name + ".part"); }
  fs::path dir_;
  std::vector<std::string> names_;
};

}  // namespace

Verb add_fetch(CLI::App& app, const Common& common) {
  auto args = std::make_shared<FetchArgs>();
  auto* cmd = app.add_subcommand("fetch", "Download an experiment's plan, results and samples");
  cmd->add_option("id", args->id, "Experiment id")->required();
  cmd->add_option("--out", args->out, "Directory to write into (created if needed)")->required();
  cmd->add_option("--format", args->format, "Samples as csv, json or hdf5")
      ->check(CLI::IsMember({"csv", "json", "hdf5"}))
      ->capture_default_str();
  add_client_options(*cmd, args->client);
  return [args, &common]() {
    const std::int64_t id = parse_id(args->id);
    client::HttpClient http = make_client(args->client);
    const std::string base = "/api/v1/experiments/" + std::to_string(id);
    const std::string context = "fetch experiment " + std::to_string(id);
    const json::value doc = expect_json(http.get(base), context);
    if (!doc.is_object() || !doc.as_object().contains("status")) {
      throw Refused(200, "not_experiment", context + ": the answer is not an experiment", "");
    }
    const json::object& e = doc.as_object();
    const std::string status(e.at("status").is_string() ? e.at("status").as_string() : "?");
    if (status == "queued" || status == "running") {
      throw Refused(409, "not_ended",
                    context + ": it is " + status + "; fetch it once it has ended", "id");
    }
    if (!e.contains("run") || e.at("run").is_null()) {
      throw Refused(409, "not_run", context + ": it is " + status + " and never ran: no samples",
                    "id");
    }

    const fs::path dir(args->out);
    try {
      fs::create_directories(dir);
    } catch (const fs::filesystem_error& ex) {
      throw BadInput("--out", std::string("cannot create the directory: ") + ex.what());
    }
    const std::string ext = args->format == "hdf5" ? "h5" : args->format;
    const std::string samples_name = "samples." + ext;
    PartFiles files(dir);
    std::uintmax_t samples_bytes = 0;
    std::vector<fs::path> written;
    try {
      const fs::path samples_part = files.add(samples_name);
      expect_ok(http.download(base + "/samples?format=" + args->format, samples_part),
                context + " (samples)");
      samples_bytes = fs::file_size(samples_part);
      files.write("plan.json",
                  json_text_pretty(e.contains("plan") ? e.at("plan") : nullptr) + "\n");
      files.write("experiment.json", json_text_pretty(e) + "\n");
      if (e.contains("metrics") && !e.at("metrics").is_null()) {
        files.write("metrics.json", json_text_pretty(e.at("metrics")) + "\n");
      }
      written = files.commit();
    } catch (const Refused&) {
      throw;
    } catch (const client::Unreachable&) {
      throw;
    } catch (const std::runtime_error& ex) {  // the files: as `jointrig run --out` does
      std::cerr << "jointrig: " << ex.what() << "\n";
      return kExitFailed;
    }

    if (common.json) {
      json::array paths;
      for (const auto& p : written) paths.emplace_back(p.string());
      print_json({{"id", id},
                  {"status", status},
                  {"out", dir.string()},
                  {"files", std::move(paths)},
                  {"samples", (dir / samples_name).string()},
                  {"samples_bytes", samples_bytes}});
    } else {
      std::cout << "experiment " << experiment_line(e) << ": wrote";
      for (const auto& p : written) std::cout << " " << p.string();
      std::cout << " (samples " << samples_bytes << " bytes)\n";
    }
    return kExitOk;
  };
}

}  // namespace jointrig::cli
