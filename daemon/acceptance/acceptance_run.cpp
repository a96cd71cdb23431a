#include "daemon/acceptance/acceptance_run.hpp"

#include <cmath>
#include <fstream>
#include <map>
#include <stdexcept>

#include "daemon/acceptance/certificate.hpp"
#include "daemon/acceptance/identified_model.hpp"
#include "daemon/acceptance/report.hpp"
#include "rt_core/core/field_error.hpp"

namespace jointrig::acceptance {

namespace json = boost::json;

namespace {

void write_text(const std::filesystem::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out << text;
  out.flush();
  if (!out) throw std::runtime_error(file.string() + ": cannot write");
}

}  // namespace

AcceptanceOutcome run_acceptance(const AcceptanceRequest& req) {
  AcceptanceOutcome out;
  std::optional<ReportWriter> writer;
  if (req.out_dir) {
    std::filesystem::create_directories(*req.out_dir);
    out.report = *req.out_dir / "report.ndjson";
    writer.emplace(out.report);
  }
  const BatteryInput in{req.recipe, req.profile,          req.executor, req.lookup,
                        req.joint,  req.software_version, req.stop};
  out.result = run_battery(in, [&](const json::object& r) {
    if (writer) writer->write(r);
    out.records.push_back(r);
    if (req.on_record) req.on_record(r);
  });
  const std::string serial =
      req.joint.contains("serial") ? std::string(req.joint.at("serial").as_string()) : "";
  try {
    out.identified_toml = identified_profile_toml(req.profile_toml, req.profile,
                                                  out.result.identified, serial, req.recipe.sha256);
  } catch (const FieldError& e) {
    out.identified_error = e.what();
  }
  if (req.out_dir) {
    out.certificate = *req.out_dir / "certificate.html";
    write_text(out.certificate, certificate_html(out.records));
    if (!out.identified_toml.empty()) {
      out.identified = *req.out_dir / "identified.toml";
      write_text(out.identified, out.identified_toml);
    }
  }
  return out;
}

Recipe golden_recipe(const Recipe& base,
                     const std::vector<std::pair<std::string, std::vector<json::object>>>& reports,
                     double sigma, const std::string& version) {
  if (!std::isfinite(sigma) || sigma <= 0.0) {
    throw FieldError("--sigma", "--sigma: must be a finite number > 0");
  }
  if (reports.size() < 2) {
    throw FieldError("--from-golden",
                     "--from-golden: give at least two golden units' reports (a spread needs two)");
  }
  // values[test][measurement] over the reports
  std::map<std::string, std::map<std::string, std::vector<double>>> values;
  for (const auto& [name, records] : reports) {
    if (records.empty() || records.front().at("record").as_string() != "header") {
      throw FieldError("--from-golden", "--from-golden: " + name + ": not a report");
    }
    const auto& hash = records.front().at("recipe").at("sha256").as_string();
    if (hash != base.sha256) {
      throw FieldError("--from-golden", "--from-golden: " + name + ": was run with recipe sha256 " +
                                            std::string(hash) + ", not the given recipe's " +
                                            base.sha256);
    }
    for (const auto& r : records) {
      if (r.at("record").as_string() != "measurement" || !r.at("value").is_number()) continue;
      values[std::string(r.at("test").as_string())][std::string(r.at("name").as_string())]
          .push_back(r.at("value").to_number<double>());
    }
  }
  Recipe r = base;
  r.version = version;
  r.sha256.clear();
  for (auto& t : r.tests) {
    for (auto& m : t.measures) {
      const auto& v = values[t.name][m.name];
      if (v.size() != reports.size()) {
        throw FieldError("--from-golden", "--from-golden: " + t.name + "." + m.name +
                                              " has a value in only " + std::to_string(v.size()) +
                                              " of the " + std::to_string(reports.size()) +
                                              " reports");
      }
      double mean = 0.0;
      for (const double x : v) mean += x;
      mean /= static_cast<double>(v.size());
      double ss = 0.0;
      for (const double x : v) ss += (x - mean) * (x - mean);
      const double sd = std::sqrt(ss / static_cast<double>(v.size() - 1));
      m.limits.min = mean - sigma * sd;
      m.limits.max = mean + sigma * sd;
      m.limits.marginal = 0.0;
    }
  }
  return r;
}

}  // namespace jointrig::acceptance
